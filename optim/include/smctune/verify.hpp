#pragma once
// Re-checking a result file: every value it records is recomputed (costs and metrics, from the
// result's own job) or derived (counts, flags, improvements) and compared; nothing is taken on trust.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/where.hpp"

namespace smctune {

struct VerifyReport {
  std::vector<std::string> mismatches;  ///< "where: recorded X, now Y", in document order
  std::string summary;                  ///< what was checked, one line
};

/// The one comparison of every verify: `recorded` against `expected`, both ways (a key missing or
/// added is a mismatch, so is an array of another length), numbers within `rel_tol`, everything
/// else exactly; mismatches name their path below `at`. A value of another type than expected (a
/// string or null where a number belongs) makes the file malformed: an InputError at its field.
void compare_recorded(const nlohmann::json& recorded, const nlohmann::json& expected, const Where& at, double rel_tol,
                      std::vector<std::string>& mismatches);

/// A `.tuned.json` written by optimise: its job is validated as a job file; start, tuned and
/// snapped gains, tuned_parameters, every cost breakdown (tuning and held-out), improvements, the
/// generalisation gap, each stage's best cost (re-evaluated at its recorded best parameters), the
/// evaluation count and the interrupted flag are recomputed or derived. Timings, thread count and
/// provenance describe the run and are only checked for their form. Malformed input: InputError.
VerifyReport verify_tuned_result(const nlohmann::json& doc, const Where& at, double rel_tol,
                                 int threads);

/// A seed study's summary (`<name>.seeds.json`): each run's result file (named in the summary,
/// read from the summary's folder) is verified as above and must be the run of the study's job for
/// its seed; the summary itself is recomputed from those results and compared.
VerifyReport verify_seed_summary(const nlohmann::json& doc, const Where& at, double rel_tol,
                                 int threads);

/// A `.pareto.json`: its job is validated; every recorded point (front, paper gains, epsilon runs,
/// marks) is evaluated again from its parameters (or gains) on the job's scenarios and held-out
/// ones, objectives and feasibility recomputed; each front must be free of dominated points; the
/// hypervolumes, the epsilon improvements and the dominance table are recomputed. The search's
/// counts, timings and provenance are checked for their form only.
VerifyReport verify_pareto_result(const nlohmann::json& doc, const Where& at, double rel_tol, int threads);

/// A point picked from a front (`smctune pick`): evaluated again on its job's scenarios.
VerifyReport verify_picked_point(const nlohmann::json& doc, const Where& at, double rel_tol, int threads);

/// Any result, by its "study" key ("seeds", "pareto", "pick"; none: a tuned result), as `smctune
/// verify` reads it: one of the four above. An unknown study is an InputError at `at`.
VerifyReport verify_result(const nlohmann::json& doc, const Where& at, double rel_tol, int threads);

}  // namespace smctune
