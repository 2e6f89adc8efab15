#pragma once
// What produced a result: toolkit version, git commit, library versions, compiler, time.
#include <nlohmann/json.hpp>

namespace smctune {

/// {"smctune", "git_commit", "libraries": {...}, "compiler", "created_utc"}. Libraries linked by
/// other parts (NLopt, Ceres) are added by those parts.
nlohmann::json provenance();

}  // namespace smctune
