#pragma once
// The tuning objective: a weighted cost over a set of scenarios (experiment x disturbance seed x
// plant variation), evaluated in parallel over scenarios with OpenMP and reduced in a fixed order,
// so the number never depends on the thread count. docs/TUNING.md defines every term.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/gains_space.hpp"
#include "smctune/names.hpp"
#include "smctune/simulate.hpp"

namespace smctune {

class Where;

struct SampleSpec;

/// A scenario's "experiment" as a field (fields.hpp): a shipped name or a file, resolved when read,
/// or the experiment inline; written inline once resolved.
template <class Name, class Base>
struct ExperimentField {
  Name& name;
  Base& base;
};
template <class Name, class Base>
ExperimentField<Name, Base> experiment_field(Name& name, Base& base) {
  return {name, base};
}
void read_value(const nlohmann::json& v, const Where& at, ExperimentField<std::string, std::optional<Experiment>> f);
nlohmann::json write_value(ExperimentField<const std::string, const std::optional<Experiment>> f);

/// One closed-loop run of the scenario set: a shipped or file experiment with optional overrides.
/// Overrides fix the random draws per scenario (common random numbers across candidates).
struct ScenarioSpec {
  std::string experiment;                       ///< name or file
  /// The experiment itself, once resolved (where the job file is parsed); recorded inline.
  std::optional<Experiment> base;
  std::optional<std::uint64_t> disturbance_seed;
  std::optional<std::uint64_t> noise_seed;
  std::optional<bool> disturbance;              ///< switch the disturbance on or off
  std::optional<double> duration;               ///< [s] shorter horizons for quick jobs
  std::optional<double> steady_after;           ///< [s] metrics.steady_after (must be < duration)
  std::optional<ModelSpec> plant;               ///< another plant (variation); controller model kept
  std::optional<VecN> initial_error;            ///< [rad] replaces the experiment's (sampled sets), one per joint
  std::optional<LoopProfile> loop;              ///< replaces the experiment's loop (loop.hpp)
  /// Set when the scenario is sample `sample_index` of a "sample" block (sample.hpp): the block is
  /// what a recorded job holds, and it expands to the same scenarios again.
  std::shared_ptr<const SampleSpec> sample;
  std::size_t sample_index = 0;
  /// e.g. "circle-disturbed/seed=2/plant=ur-official"; a sampled one "circle-disturbed/sample=3@7"
  /// (index 3 of the block with seed 7)
  std::string label() const;

  /// fields.hpp: one entry of a scenario list (not a "sample" block); the overrides are optional.
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("experiment", experiment_field(s.experiment, s.base));
    a("disturbance_seed", s.disturbance_seed);
    a("noise_seed", s.noise_seed);
    a("disturbance", s.disturbance);
    a("duration", s.duration);
    a("steady_after", s.steady_after);
    a("plant", s.plant);
    a("initial_error", s.initial_error);
    a("loop", s.loop);
  }
  /// duration in (0, kMaxDuration], steady_after in [0, kMaxDuration], initial_error in [-pi, pi].
  void validate(const Where& at) const;
};
/// The longest control period (reference.dt) of resolved scenarios [s]: the period the default
/// gain bounds follow (default_parameters); kBoundsPeriod for none. Unresolved ones are loaded from `c`.
double slowest_period(const std::vector<ScenarioSpec>& scenarios, const Catalogue& c = shipped_catalogue());
/// The arm of a job's scenarios: its joints (6 for a DH set, the URDF arm's otherwise) and, for a
/// URDF arm, its authority at the first scenario's start (gains_space.hpp). Scenarios on arms of
/// different joint counts are an InputError at `at` (the scenario list).
struct ScenarioArm {
  int joints = kDof;
  std::optional<ArmAuthority> authority;
};
ScenarioArm scenario_arm(const std::vector<ScenarioSpec>& scenarios, const Catalogue& c, const Where& at);
/// A scenario list as a field (fields.hpp): plain entries and {"sample": {...}} blocks, expanded in
/// place when read (each entry validated); written with each block once, where its scenarios stand.
template <class List>
struct ScenarioList {
  List& list;
};
inline ScenarioList<std::vector<ScenarioSpec>> scenario_list(std::vector<ScenarioSpec>& v) { return {v}; }
inline ScenarioList<const std::vector<ScenarioSpec>> scenario_list(const std::vector<ScenarioSpec>& v) { return {v}; }
void read_value(const nlohmann::json& v, const Where& at, ScenarioList<std::vector<ScenarioSpec>> f);
nlohmann::json write_value(ScenarioList<const std::vector<ScenarioSpec>> f);
/// The list's JSON: write_value(scenario_list(scenarios)).
nlohmann::json scenario_list_json(const std::vector<ScenarioSpec>& scenarios);

/// How the scenario costs of one candidate make its cost: their mean, the worst, or the CVaR (the
/// mean of the worst ceil(cvar_alpha N) scenarios; ties ranked by scenario index).
enum class Aggregation { mean, worst, cvar };
inline constexpr EnumName<Aggregation> kAggregations[] = {
    {Aggregation::mean, "mean"}, {Aggregation::worst, "worst"}, {Aggregation::cvar, "cvar"}};
constexpr const auto& enum_names(Aggregation) { return kAggregations; }

/// Weights and normalising scales. Per scenario:
///   tracking   = tool_rms / tracking_scale
///   chattering = chattering_measure / chattering_scale (default measure: torque_variation_total)
///   effort     = effort_total / (effort_scale * duration)
///   saturation = saturation_time_any / duration
///   failure    = failed ? 1 + (duration - t_end) / duration : 0     (in [1, 2], earlier is worse)
/// Weights lie in [0, 1e6] and scales in [1e-9, 1e9], so that no term can overflow.
///   total      = sum of weight * term
inline constexpr double kMaxCostWeight = 1e6;
inline constexpr double kMinCostScale = 1e-9, kMaxCostScale = 1e9;

struct CostWeights {
  double tracking = 1.0, chattering = 0.1, effort = 0.0, saturation = 1.0, failure = 100.0;
  double tracking_scale = 1e-3;     ///< [m]
  double chattering_scale = 100.0;  ///< [N m / s]
  double effort_scale = 1e3;        ///< [N^2 m^2]
  /// Which chattering measure the chattering term takes (metrics.hpp; unset: torque_variation, of
  /// the command); chattering_scale is in its unit.
  std::optional<ChatteringMeasure> chattering_measure;
  /// The CVaR aggregation's share of worst scenarios, in (0, 1] (1: the mean); "cvar_alpha" of the
  /// cost, beside "aggregation", not of "weights".
  double cvar_alpha = 0.1;

  static constexpr bool kHasFields = true;  ///< fields.hpp: the cost's "weights" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("tracking", s.tracking);
    a("chattering", s.chattering);
    a("effort", s.effort);
    a("saturation", s.saturation);
    a("failure", s.failure);
    a("tracking_scale", s.tracking_scale);
    a("chattering_scale", s.chattering_scale);
    a("effort_scale", s.effort_scale);
    a("chattering_measure", s.chattering_measure);
  }
  /// Weights in [0, kMaxCostWeight], scales in [kMinCostScale, kMaxCostScale] (every term finite).
  void validate(const Where& at) const;
};

struct CostSpec {
  std::vector<ScenarioSpec> scenarios;
  std::vector<ScenarioSpec> held_out;  ///< not used for tuning; evaluated after it
  CostWeights weights;
  Aggregation aggregation = Aggregation::mean;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a job's "cost" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("scenarios", scenario_list(s.scenarios));
    a("held_out", scenario_list(s.held_out));
    a("weights", s.weights);
    a("aggregation", s.aggregation);
    a("cvar_alpha", only_if(s.aggregation == Aggregation::cvar, s.weights.cvar_alpha,
                            "applies to \"aggregation\": \"cvar\" only"));
  }
  /// At least one scenario, the weights, cvar_alpha in (0, 1].
  void validate(const Where& at) const;
};
inline const char* to_string(Aggregation aggregation) { return enum_name(aggregation); }
/// How many of n scenarios the CVaR at alpha averages: ceil(alpha n), at least 1.
std::size_t cvar_count(double alpha, std::size_t n);
CostSpec cost_spec_from_json(const nlohmann::json& node, const Where& at);  ///< read_config
nlohmann::json to_json(const CostSpec& spec);

/// The total and the weighted terms, as a scenario's cost and an aggregated one both list them.
template <class C, class Archive>
void cost_term_fields(C& s, Archive& a) {
  a("total", s.total);
  a("tracking", s.tracking);
  a("chattering", s.chattering);
  a("effort", s.effort);
  a("saturation", s.saturation);
  a("failure", s.failure);
}

struct ScenarioCost {
  std::string label;
  double tracking = 0, chattering = 0, effort = 0, saturation = 0, failure = 0, total = 0;
  RunStatus status = RunStatus::completed;
  std::string reason;  ///< why a failed run ended (SimResult::reason)
  double t_end = 0;
  Metrics metrics;

  static constexpr bool kHasFields = true;  ///< fields.hpp: an entry of a breakdown's "scenarios"
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("scenario", s.label);
    cost_term_fields(s, a);
    a("status", s.status);
    a("reason", s.reason);
    a("t_end", s.t_end);
    a("metrics", s.metrics);
  }
};

/// A cost as results record it. Results keep their breakdowns as the JSON they wrote, which
/// `smctune verify` compares key by key (a key added to, missing from or changed in a recorded
/// breakdown is a mismatch, not bad input); this list writes them and reads them for reports.
struct CostBreakdown {
  double total = 0;  ///< aggregated over scenarios
  // weighted terms aggregated the same way (mean: means; worst: of the worst scenario; cvar: means
  // over the worst share)
  double tracking = 0, chattering = 0, effort = 0, saturation = 0, failure = 0;
  std::vector<ScenarioCost> scenarios;  ///< in spec order

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    cost_term_fields(s, a);
    a("scenarios", s.scenarios);
  }
  void validate(const Where&) const {}  ///< a recorded breakdown has no constraint beyond its types
};
nlohmann::json to_json(const CostBreakdown& cost);
/// Its "scenarios": per scenario the label, the terms, status, reason, t_end and metrics.
nlohmann::json scenario_costs_json(const CostBreakdown& cost);

/// The exact derivatives of a cost along P directions (ScenarioSet::tangent).
struct CostTangent {
  Eigen::MatrixXd residuals;        ///< residual_count() x P: of ScenarioSet::residuals' entries
  Eigen::MatrixXd scenario_totals;  ///< scenarios x P: of each scenario's total
  Eigen::VectorXd total;            ///< P: of the aggregated total (the mean, worst or CVaR)
};
/// Exact derivatives need a chattering measure they cover (torque_variation or
/// applied_torque_variation): an InputError at `at` (the weights) otherwise.
void check_tangent(const CostWeights& weights, const Where& at);
/// The same for a cost: its weights, and every tuning scenario runs on our engine with rk4
/// (simulate_tangent); `at` is the cost. Unresolved scenarios are loaded from `c`.
void check_tangent(const CostSpec& cost, const Catalogue& c, const Where& at);

/// Prepared scenarios (references built once) and the evaluation of gains on them.
class ScenarioSet {
 public:
  /// `threads` <= 0 means all cores (omp_get_max_threads()).
  ScenarioSet(const std::vector<ScenarioSpec>& specs, const CostWeights& weights,
              Aggregation aggregation, const Where& at, int threads);  ///< `at`: the job, for messages
  ~ScenarioSet();
  ScenarioSet(ScenarioSet&&) noexcept;

  std::size_t size() const;
  int threads() const { return threads_; }
  int joints() const;  ///< the scenarios' arm's joints (one arm per set: scenario_arm)
  CostBreakdown evaluate(const Gains& gains) const;
  /// Several candidates at once: every (candidate, scenario) run is one task of one parallel loop,
  /// so a batch keeps every core busy whatever the number of scenarios; the results, reduced in
  /// index order, are those of evaluate() for each candidate, for any thread count.
  std::vector<CostBreakdown> evaluate(const std::vector<Gains>& candidates) const;
  /// Residuals r with sum r^2 = the mean-aggregated cost: sqrt(weight * term / N) per scenario and
  /// term (5 per scenario).
  int residual_count() const { return 5 * static_cast<int>(size()); }
  void residuals(const CostBreakdown& cost, Eigen::VectorXd& r) const;
  /// The cost of `gains` (as evaluate) and its exact derivatives along the gains' tangent `dg`
  /// (control.hpp; P directions), by forward sensitivities of every run (docs/GRADIENTS.md); the
  /// weights' chattering measure must be one check_tangent accepts, and every scenario one
  /// simulate_tangent runs. Parallel over scenarios, reduced in index order.
  CostBreakdown tangent(const Gains& gains, const GainsTangent& dg, CostTangent& out) const;
  /// How many scenarios the aggregation counts: all (mean), 1 (worst), ceil(alpha m) (cvar).
  std::size_t counted_scenarios() const;

 private:
  void aggregate(CostBreakdown& b) const;  ///< b.total and the terms from b.scenarios
  /// The scenarios the aggregation counts, ascending: all (mean), the worst one, or the worst
  /// ceil(alpha m) (ties by index).
  std::vector<std::size_t> counted(const CostBreakdown& b) const;
  struct Prepared;
  std::vector<std::unique_ptr<Prepared>> scenarios_;
  CostWeights weights_;
  Aggregation aggregation_;
  int threads_;
};

}  // namespace smctune
