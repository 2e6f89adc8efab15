#pragma once
// A tuning job: a gains space, a scenario cost and a pipeline of optimiser stages (e.g. a global
// NLopt stage, then Ceres from its best point), with checkpoints, resumption and held-out scenarios.
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/cost.hpp"
#include "smctune/gains_space.hpp"
#include "smctune/search.hpp"

namespace smctune {

/// A seed study runs 1 to kMaxSeeds seeds (a job's "seeds", `optimise --seeds`; docs/TUNING.md).
inline constexpr std::size_t kMaxSeeds = 100;

struct JobConfig {
  std::string source = "job";  ///< the job file, named in messages
  std::string name = "job";
  GainsSpace space;           ///< controller, tuned gains and bounds; its base gains = the start
  CostSpec cost;
  std::vector<StageOptions> pipeline;
  /// Empty: one run with the stages' own seeds. Otherwise a seed study: the job runs once per seed
  /// s, stage i seeded with s + i (job_for_seed), and a summary compares the runs (study.hpp).
  std::vector<std::uint64_t> seeds;
  int threads = 0;            ///< <= 0: all cores
  long checkpoint_every = 20; ///< evaluations between checkpoints, > 0
  int snap_max_odd = 15;      ///< largest odd numerator/denominator of the snapped exponents
  /// Where the outputs go; from a file a relative folder without "..". Not part of the job's
  /// identity: to_json leaves it out (a recorded job reruns anywhere).
  std::string out_dir = "results/optimise";
};
/// Strict: unknown keys, bad algorithms, inverted bounds and non-positive budgets are InputErrors
/// naming the field. docs/TUNING.md documents every key.
JobConfig job_from_json(const nlohmann::json& doc, const std::string& source);
nlohmann::json to_json(const JobConfig& job);

/// Where a job stands: enough to resume it after a kill.
struct Checkpoint {
  int stage = 0;               ///< the stage running (or next to run)
  long stage_evaluations = 0;  ///< evaluations already spent in that stage
  long evaluations = 0;        ///< in all
  double seconds = 0;
  Eigen::VectorXd best_u;      ///< best point so far (unit coordinates)
  double best_cost = 0;
  std::vector<nlohmann::json> stages_done;  ///< summaries of the finished stages

  static constexpr bool kHasFields = true;  ///< fields.hpp: a checkpoint file's "checkpoint"
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("stage", s.stage);
    a("stage_evaluations", s.stage_evaluations);
    a("evaluations", s.evaluations);
    a("seconds", s.seconds);
    a("best_u", s.best_u);
    a("best_cost", s.best_cost);
    a("stages_done", s.stages_done);
  }
  void validate(const Where& at) const;  ///< stage >= 0, 0 <= stage_evaluations <= evaluations, best_u in [0, 1]
};
nlohmann::json to_json(const Checkpoint& c);
/// Every key required (a file the toolkit wrote), then validated.
Checkpoint checkpoint_from_json(const nlohmann::json& node, const std::string& source);

struct JobHooks {
  std::function<void(const Evaluation&, const Eigen::VectorXd& x)> on_evaluation;  ///< x physical
  std::function<void(const Checkpoint&)> on_checkpoint;
  const std::atomic<bool>* stop = nullptr;
  std::optional<Checkpoint> resume;
};

struct JobOutcome {
  Gains start, tuned;
  Eigen::VectorXd best_x;
  CostBreakdown before, after;                    ///< tuning scenarios: start gains, tuned gains
  CostBreakdown held_out_before, held_out_after;  ///< empty when there are none
  std::optional<Gains> snapped;                   ///< exponents snapped to odd ratios (SMC-IERL)
  std::optional<CostBreakdown> snapped_cost;
  std::string snapped_note;                       ///< e.g. "m/p = 9/7, k/l = 5/7"
  /// per stage: stage, algorithm, evaluations (all sessions), seconds (this session), best_cost and
  /// best_parameters (the best so far after the stage), termination, interrupted
  std::vector<nlohmann::json> stages;
  long evaluations = 0;
  double search_seconds = 0, total_seconds = 0;
  bool interrupted = false;
};

/// Fills the parts of an outcome that follow from `out.start` and `out.tuned`: best_x, the tuned
/// cost on `set` (the job's tuning scenarios), the snapped exponents and their cost, the held-out
/// costs. run_job and verify_result both use it, so a result is re-derived exactly as it was made.
void evaluate_outcome(const JobConfig& job, const ScenarioSet& set, JobOutcome& out);
/// {"<parameter name>": value, ...} in the space's order (tuned_parameters, stage best points).
nlohmann::json parameters_json(const GainsSpace& space, const Eigen::VectorXd& x);
/// A tuned value within this share of its range (in unit coordinates) counts as on its bound.
inline constexpr double kOnBound = 1e-3;
/// The parameters of x on a bound: [{"parameter", "bound": "lower" | "upper", "value", "limit",
/// "reason"}], reason being the bound's stated limit (docs/TUNING.md) or "set by the job".
nlohmann::json on_bounds_json(const GainsSpace& space, const Eigen::VectorXd& x);

/// The polish stage's claim checked from outside: "" if no single-parameter step of +-step (unit
/// coordinates, clamped to the box) and no snapped-exponent candidate lowers the cost of `set` at the
/// physical point x by more than the relative `tolerance`, else the first move that does, in words.
/// (x comes back from a file: its unit coordinates, and so the moves, differ from the polish's by
/// round-off, which on a flat cost changes it in the last bits; verify passes its --rel-tol.)
std::string improving_move(const JobConfig& job, const ScenarioSet& set, const Eigen::VectorXd& x, double step,
                           double tolerance);

/// Runs the whole job. Stops cleanly (interrupted = true, best so far kept) when *hooks.stop is set.
JobOutcome run_job(const JobConfig& job, JobHooks& hooks);

/// The tuned-gains result file: gains, space, cost breakdowns, per-scenario metrics before/after,
/// held-out results, optimiser settings, seeds, threads, versions, commit and timings.
nlohmann::json result_json(const JobConfig& job, const JobOutcome& outcome, int threads);

/// Library versions of the optimisers (NLopt, Ceres), added to provenance records.
nlohmann::json optimiser_versions();

}  // namespace smctune
