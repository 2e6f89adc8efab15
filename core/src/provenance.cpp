#include "smctune/provenance.hpp"

#include <ctime>

#include <sundials/sundials_config.h>

#include "smctune/version.hpp"

namespace smctune {

nlohmann::json provenance() {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"smctune", kVersion},
          {"git_commit", git_commit()},
          {"libraries",
           {{"eigen", kEigenVersion},
            {"sundials", SUNDIALS_VERSION},
            {"nlohmann_json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                  std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                                  std::to_string(NLOHMANN_JSON_VERSION_PATCH)}}},
          {"compiler", __VERSION__},
          {"created_utc", stamp}};
}

}  // namespace smctune
