#pragma once
// A tuning job: a gains space, a scenario cost and a pipeline of optimiser stages (e.g. a global
// NLopt stage, then Ceres from its best point), with checkpoints, resumption and held-out scenarios.
#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/cost.hpp"
#include "smctune/fields.hpp"
#include "smctune/gains_space.hpp"
#include "smctune/search.hpp"

namespace smctune {

/// A seed study runs 1 to kMaxSeeds seeds (a job's "seeds", `optimise --seeds`; docs/TUNING.md).
inline constexpr std::size_t kMaxSeeds = 100;

/// The run options every job has (tuning and Pareto jobs), at the job's top level: threads (0: all
/// cores; at most 1024), checkpoint_every (at least 1, at most kMaxEvaluations; evaluations of a
/// tuning job, generations of a Pareto job), out_dir (a relative folder without "..").
template <class Self, class Archive>
void run_option_fields(Self& s, Archive& a) {
  a("threads", s.threads);
  a("checkpoint_every", s.checkpoint_every);
  a("out_dir", s.out_dir);
}
void check_run_options(int threads, long checkpoint_every, const std::string& out_dir, const Where& at);

/// A job's start gains as a file gives them: "paper" (the law's defaults), a gains file or tuned
/// result (its name), or a gains object written inline.
struct StartGains {
  std::string file = "paper";
  std::optional<Gains> gains;  ///< set: inline (then `file` means nothing)
};
void read_value(const nlohmann::json& v, const Where& at, StartGains& out);
nlohmann::json write_value(const StartGains& s);

/// A job file as written (read types only; resolve_job checks and builds the job). A recorded job
/// (to_json) has its start inline and its space in full, and no out_dir or note.
struct JobSpec {
  std::string name = "job";
  std::string controller = "smc-ierl";
  StartGains start;
  SpaceSpec space;
  CostSpec cost;
  std::vector<StageOptions> pipeline;
  std::optional<std::vector<std::uint64_t>> seeds;
  int threads = 0;
  long checkpoint_every = 20;
  std::optional<std::string> out_dir;
  int snap_max_odd = 15;
  std::optional<std::string> note;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("name", s.name);
    a("controller", s.controller);
    a("start", s.start);
    a("space", s.space);
    a("cost", s.cost);
    a.required("pipeline", s.pipeline);
    a("seeds", s.seeds);
    run_option_fields(s, a);
    a("snap_max_odd", s.snap_max_odd);
    a("note", s.note);
  }
};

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
/// The job a spec describes, every check naming its field below `at`: the start gains (a named
/// file is read here), the space against them, the cost, each stage, the seeds.
JobConfig resolve_job(const JobSpec& spec, const Where& at);
/// read_fields then resolve_job. Strict: unknown keys, bad algorithms, inverted bounds and
/// non-positive budgets are InputErrors naming the field. docs/TUNING.md documents every key.
JobConfig job_from_json(const nlohmann::json& doc, const Where& at);
nlohmann::json to_json(const JobConfig& job);

/// One stage as results and checkpoints record it (the best so far after the stage; evaluations of
/// every session, seconds of this one).
struct StageRecord {
  int stage = 0;
  Algorithm algorithm = Algorithm::polish;
  long evaluations = 0;
  double seconds = 0;
  double best_cost = 0;
  std::map<std::string, double> best_parameters;  ///< physical values by parameter name
  std::string termination;
  bool local_minimum = false;  ///< a polish stage that ended where no move improves
  bool interrupted = false;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("stage", s.stage);
    a("algorithm", s.algorithm);
    a("evaluations", s.evaluations);
    a("seconds", s.seconds);
    a("best_cost", s.best_cost);
    a("best_parameters", s.best_parameters);
    a("termination", s.termination);
    a("local_minimum", s.local_minimum);
    a("interrupted", s.interrupted);
  }
  void validate(const Where& at) const;  ///< stage, evaluations and seconds >= 0
};

/// Where a job stands: enough to resume it after a kill.
struct Checkpoint {
  int stage = 0;               ///< the stage running (or next to run)
  long stage_evaluations = 0;  ///< evaluations already spent in that stage
  long evaluations = 0;        ///< in all
  double seconds = 0;
  Eigen::VectorXd best_u;      ///< best point so far (unit coordinates)
  double best_cost = 0;
  std::vector<StageRecord> stages_done;  ///< the finished stages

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
Checkpoint checkpoint_from_json(const nlohmann::json& node, const Where& at);

/// A tuning job's checkpoint file: the job that wrote it (as to_json records it), where it stands,
/// and its convergence log so far.
struct CheckpointFile {
  nlohmann::json job;
  Checkpoint checkpoint;
  std::string log;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("job", s.job);
    a("checkpoint", s.checkpoint);
    a("log", s.log);
  }
  void validate(const Where& at) const { checkpoint.validate(at / "checkpoint"); }
};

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
  std::vector<StageRecord> stages;
  long evaluations = 0;
  double search_seconds = 0, total_seconds = 0;
  bool interrupted = false;
};

/// The job's held-out scenarios as a set (none: nullopt), built where the job starts, so that a bad
/// held-out scenario is an InputError before any tuning, not after it.
std::optional<ScenarioSet> held_out_set(const JobConfig& job, int threads);
/// Fills the parts of an outcome that follow from `out.start` and `out.tuned`: best_x, the tuned
/// cost on `set` (the job's tuning scenarios), the snapped exponents and their cost, the held-out
/// costs on `held` (held_out_set). run_job and verify_result both use it, so a result is re-derived
/// exactly as it was made.
void evaluate_outcome(const JobConfig& job, const ScenarioSet& set, const std::optional<ScenarioSet>& held,
                      JobOutcome& out);
/// {"<parameter name>": value, ...} (tuned_parameters, stage best points).
std::map<std::string, double> parameter_values(const GainsSpace& space, const Eigen::VectorXd& x);
/// The inverse: the values of exactly the space's parameters (another name, or one missing, is an
/// InputError at `at`).
Eigen::VectorXd parameters_from_values(const std::map<std::string, double>& values, const GainsSpace& space,
                                       const Where& at);
/// A tuned value within this share of its range (in unit coordinates) counts as on its bound.
inline constexpr double kOnBound = 1e-3;
/// A tuned parameter on a bound: the bound's stated limit (docs/TUNING.md) or "set by the job".
struct OnBound {
  std::string parameter;
  std::string bound;  ///< "lower" or "upper"
  double value = 0, limit = 0;
  std::string reason;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("parameter", s.parameter);
    a("bound", s.bound);
    a("value", s.value);
    a("limit", s.limit);
    a("reason", s.reason);
  }
};
/// The parameters of x on a bound, in the space's order.
std::vector<OnBound> on_bounds(const GainsSpace& space, const Eigen::VectorXd& x);

/// The polish stage's claim checked from outside: "" if no single-parameter step of +-step (unit
/// coordinates, clamped to the box) and no snapped-exponent candidate lowers the cost of `set` at the
/// physical point x by more than the relative `tolerance`, else the first move that does, in words.
/// (x comes back from a file: its unit coordinates, and so the moves, differ from the polish's by
/// round-off, which on a flat cost changes it in the last bits; verify passes its --rel-tol.)
std::string improving_move(const JobConfig& job, const ScenarioSet& set, const Eigen::VectorXd& x, double step,
                           double tolerance);

/// Runs the whole job. Stops cleanly (interrupted = true, best so far kept) when *hooks.stop is set.
JobOutcome run_job(const JobConfig& job, JobHooks& hooks);

/// The tuned-gains result file (`<name>.tuned.json`): gains, space, cost breakdowns with the
/// per-scenario metrics before and after, held-out results, the job, stages, threads, versions,
/// commit and timings. Cost breakdowns are kept as their JSON (to_json(CostBreakdown)).
struct TunedResult {
  struct Costs {
    nlohmann::json before, after;
    double improvement = 0;  ///< 1 - after / before (0 when before is 0)
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("before", s.before);
      a("after", s.after);
      a("improvement", s.improvement);
    }
  };
  struct Snapped {
    Gains gains;
    std::string note;
    double cost = 0;
    nlohmann::json breakdown;
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("gains", s.gains);
      a("note", s.note);
      a("cost", s.cost);
      a("breakdown", s.breakdown);
    }
  };
  struct HeldOut {
    nlohmann::json before, after;
    double generalisation_gap = 0;  ///< held-out minus tuning cost of the tuned gains
    double improvement = 0;
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("before", s.before);
      a("after", s.after);
      a("generalisation_gap", s.generalisation_gap);
      a("improvement", s.improvement);
    }
  };
  struct Timings {
    double search_seconds = 0, total_seconds = 0;
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("search_seconds", s.search_seconds);
      a("total_seconds", s.total_seconds);
    }
  };

  Gains tuned, start;
  std::map<std::string, double> tuned_parameters;
  std::vector<OnBound> on_bounds;
  bool interrupted = false;
  Costs cost;
  nlohmann::json job;  ///< to_json(JobConfig)
  std::vector<StageRecord> stages;
  long evaluations = 0;
  int threads = 1;
  std::optional<int> ranks;  ///< MPI ranks; every result records it (verify: a mismatch if missing)
  Timings timings;
  nlohmann::json provenance;
  std::optional<nlohmann::json> samples;  ///< what each sampled scenario drew
  std::optional<Snapped> snapped;
  std::optional<HeldOut> held_out;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("tuned", s.tuned);
    a("tuned_parameters", s.tuned_parameters);
    a("on_bounds", s.on_bounds);
    a("start", s.start);
    a("interrupted", s.interrupted);
    a("cost", s.cost);
    a("job", s.job);
    a("stages", s.stages);
    a("evaluations", s.evaluations);
    a("threads", s.threads);
    a("ranks", s.ranks);
    a("timings", s.timings);
    a("provenance", s.provenance);
    a("samples", s.samples);
    a("snapped", s.snapped);
    a("held_out", s.held_out);
  }
  /// The values that describe the run, for their form: threads in [1, 1024], ranks >= 1, timings
  /// and each stage's counts >= 0.
  void validate(const Where& at) const;
  /// cost.after's total and held_out.after's (if any); a value not a number is an InputError at `at`
  /// (the result's file: the breakdowns are kept as JSON, which verify compares as they are).
  double cost_after(const Where& at) const;
  std::optional<double> held_out_after(const Where& at) const;
  /// One line and a page of plain text for a person (report.hpp; `smctune show`). The recorded
  /// breakdowns are read for it: one that is not a breakdown is an InputError at `at` (the file).
  std::string brief_report(const Where& at = Where("result")) const;
  std::string full_report(const Where& at = Where("result")) const;
};
/// The result of `outcome` (provenance: this build's).
TunedResult tuned_result(const JobConfig& job, const JobOutcome& outcome, int threads);
nlohmann::json result_json(const JobConfig& job, const JobOutcome& outcome, int threads);  ///< of tuned_result

/// Library versions of the optimisers (NLopt, Ceres), added to provenance records.
nlohmann::json optimiser_versions();
/// The provenance a tuning, seed-study or Pareto result records: provenance() with the optimisers'
/// versions among its libraries.
nlohmann::json result_provenance();

}  // namespace smctune
