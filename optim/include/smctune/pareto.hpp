#pragma once
// Weight-free comparisons: Pareto fronts of tracking against chattering (and effort) per controller,
// found by pagmo2's NSGA-II (or MOEA/D) over the closed-loop scenarios, every generation evaluated
// as one batch of (candidate, scenario) runs; constraints are explicit (an infeasible candidate is
// never on a front); fronts are compared by hypervolume against a fixed reference point and by
// mutual dominance, and checked by NLopt epsilon-constraint runs (docs/PARETO.md).
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/cost.hpp"
#include "smctune/gains_space.hpp"
#include "smctune/names.hpp"

namespace smctune {

class Where;

/// What a front trades off, each a mean over the job's scenarios:
/// tracking   = tool_rms [mm],
/// chattering = torque_variation_total [N m/s],
/// effort     = effort_total / duration [N^2 m^2].
enum class Criterion { tracking, chattering, effort };
inline constexpr EnumName<Criterion> kCriteria[] = {
    {Criterion::tracking, "tracking"}, {Criterion::chattering, "chattering"}, {Criterion::effort, "effort"}};
constexpr const auto& enum_names(Criterion) { return kCriteria; }
inline const char* to_string(Criterion c) { return enum_name(c); }

/// A candidate is feasible iff every scenario satisfies these.
struct ParetoConstraints {
  bool no_failure = true;             ///< every run completes (docs/SIMULATION.md, "Failed runs")
  double max_saturation_share = 1.0;  ///< saturation_time_any / duration of every run, in [0, 1]

  static constexpr bool kHasFields = true;  ///< fields.hpp: a Pareto job's "constraints" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("no_failure", s.no_failure);
    a("max_saturation_share", s.max_saturation_share);
  }
  void validate(const Where& at) const;
};

enum class MoAlgorithm { nsga2, moead };
inline constexpr EnumName<MoAlgorithm> kMoAlgorithms[] = {{MoAlgorithm::nsga2, "nsga2"}, {MoAlgorithm::moead, "moead"}};
constexpr const auto& enum_names(MoAlgorithm) { return kMoAlgorithms; }
inline const char* to_string(MoAlgorithm a) { return enum_name(a); }

struct ParetoSearchOptions {
  MoAlgorithm algorithm = MoAlgorithm::nsga2;
  int population = 40;   ///< nsga2: a multiple of 4 in [8, 10000]; moead: [8, 10000]
  int generations = 50;  ///< in [1, 100000]
  std::uint64_t seed = 1;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a Pareto job's "search" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("algorithm", s.algorithm);
    a("population", s.population);
    a("generations", s.generations);
    a("seed", s.seed);
  }
  void validate(const Where& at) const;
};

/// Epsilon-constraint check of a front with NLopt's COBYLA: minimise tracking subject to
/// chattering <= eps and feasibility, from the front point nearest below eps, at `levels`
/// chattering values spread geometrically over the front's chattering range.
struct EpsilonCheck {
  int levels = 0;              ///< 0: no check; else in [1, 20]
  long max_evaluations = 150;  ///< per level, in [1, 1e8]

  static constexpr bool kHasFields = true;  ///< fields.hpp: a Pareto job's "epsilon_check" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("levels", s.levels);
    a("max_evaluations", s.max_evaluations);
  }
  void validate(const Where& at) const;
};

struct ParetoJob {
  std::string source = "pareto job";
  std::string name = "pareto";
  std::vector<GainsSpace> spaces;  ///< one per controller, in the job's order; base gains = the start
  std::vector<ScenarioSpec> scenarios, held_out;
  std::vector<Criterion> objectives = {Criterion::tracking, Criterion::chattering};
  /// What the "chattering" objective measures (metrics.hpp; unset: the command's total torque
  /// variation); its reference point is in that measure's unit.
  std::optional<ChatteringMeasure> chattering_measure;
  /// The fixed reference point of the hypervolume, per objective (defaults: tracking 5 mm,
  /// chattering 2000 N m/s, effort 1e4 N^2 m^2), the same for every controller.
  std::vector<double> reference;
  ParetoConstraints constraints;
  ParetoSearchOptions search;
  EpsilonCheck epsilon;
  int threads = 0;              ///< <= 0: all cores
  long checkpoint_every = 1;    ///< generations between checkpoints, >= 1
  std::string out_dir = "results/pareto";
};
/// Strict, like job_from_json (docs/PARETO.md documents every key).
ParetoJob pareto_job_from_json(const nlohmann::json& doc, const std::string& source);
nlohmann::json to_json(const ParetoJob& job);

/// One evaluated candidate.
struct ParetoPoint {
  Eigen::VectorXd u;              ///< where the search evaluated it, unit coordinates (empty for a mark)
  Eigen::VectorXd x;              ///< physical parameters of its controller's space (empty for a mark)
  std::vector<double> objectives; ///< in the job's order
  bool feasible = false;
  double violation = 0;           ///< > 0 iff infeasible: failures (1 + unrun share) + saturation excess
  CostBreakdown scenarios;        ///< the runs it was judged on
};

/// Objectives and feasibility of a breakdown (the job's scenarios, in order).
ParetoPoint pareto_point(const ParetoJob& job, const Eigen::VectorXd& x, CostBreakdown breakdown);

/// True if objectives `a` are no worse than `b` in every one and better in one (pagmo2).
bool dominates(const std::vector<double>& a, const std::vector<double>& b);

/// The non-dominated feasible points of `points` (pagmo's Pareto dominance), in the order given,
/// a point repeated with identical objectives kept once.
std::vector<ParetoPoint> non_dominated(const std::vector<ParetoPoint>& points);

/// Hypervolume (pagmo2) of the points' objectives against `reference`, counting only points that
/// are better than the reference in every objective.
double hypervolume(const std::vector<ParetoPoint>& front, const std::vector<double>& reference);

/// Share of front `a` dominated by at least one point of front `b`, in [0, 1].
double dominated_share(const std::vector<ParetoPoint>& a, const std::vector<ParetoPoint>& b);

/// The multi-objective search alone, on any problem over the unit box [0,1]^dim evaluated in
/// batches (the closed-loop objectives are one; the tests use ZDT1): `batch` returns one point per
/// candidate (objectives, feasibility, violation). NSGA-II evaluates each generation as one batch.
using MoBatch = std::function<std::vector<ParetoPoint>(const std::vector<Eigen::VectorXd>& u)>;

/// A search as it stands after a generation: enough to continue it exactly.
struct MoState {
  int generation = 0;  ///< generations done (0: the initial population evaluated)
  long evaluations = 0;
  std::vector<std::vector<double>> population_u, population_f;
  std::vector<ParetoPoint> archive;  ///< the non-dominated feasible points evaluated so far
};

/// Runs `options.generations` generations from `first` (the initial population, evaluated as one
/// batch), or continues `resume`. Each generation is a fresh pagmo algorithm seeded from
/// (options.seed, stream, generation), the population carrying all state: a continued search
/// equals an uninterrupted one bit for bit. `after_generation` sees the state after the initial
/// population and after every generation; `stop` is polled between generations (interrupted set).
MoState mo_search(int dim, int nobj, const MoBatch& batch, const ParetoSearchOptions& options, std::size_t stream,
                  const std::vector<Eigen::VectorXd>& first, const MoState* resume,
                  const std::function<void(const MoState&)>& after_generation, const std::atomic<bool>* stop,
                  bool& interrupted);

/// What a running search reports after each generation.
struct ParetoProgress {
  std::size_t controller = 0;
  int generation = 0;  ///< finished generations of this controller (0: the initial population)
  long evaluations = 0;
  std::size_t front_size = 0;
  double hypervolume = 0;
  double seconds = 0;
};

/// Everything a search needs to continue after a kill: the controllers done (their fronts and
/// epsilon points, re-evaluated on resume: evaluation is deterministic) and, for the running one,
/// the generation, the population (unit coordinates and fitness, restored as they were) and the
/// archive's points. A resumed search continues exactly as an uninterrupted one would.
struct ParetoCheckpoint {
  using Rows = std::vector<std::vector<double>>;
  struct Finished {
    Rows front_u;                  ///< the front, unit coordinates, in front order
    int generations = 0;
    long evaluations = 0;
    std::vector<double> eps;       ///< the epsilon levels run
    std::vector<long> eps_evaluations;
    Rows eps_u;                    ///< each level's best point (empty: none found)
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("front_u", s.front_u);
      a("generations", s.generations);
      a("evaluations", s.evaluations);
      a("eps", s.eps);
      a("eps_evaluations", s.eps_evaluations);
      a("eps_u", s.eps_u);
    }
  };
  std::vector<Finished> finished;  ///< controllers done, in the job's order
  int generation = 0;              ///< of the running controller, index finished.size()
  long evaluations = 0;
  double seconds = 0;
  Rows population_u, population_f, archive_u;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a Pareto checkpoint file's "checkpoint"
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("finished", s.finished);
    a("generation", s.generation);
    a("evaluations", s.evaluations);
    a("seconds", s.seconds);
    a("population_u", s.population_u);
    a("population_f", s.population_f);
    a("archive_u", s.archive_u);
  }
  /// Counts >= 0, unit coordinates in [0, 1], one objective row per individual, one entry per level.
  void validate(const Where& at) const;
};
nlohmann::json to_json(const ParetoCheckpoint& c);
/// Every key required (a file the toolkit wrote), then validated.
ParetoCheckpoint pareto_checkpoint_from_json(const nlohmann::json& node, const std::string& source);
struct ParetoHooks {
  std::function<void(const ParetoProgress&)> on_generation;
  std::function<void(const ParetoCheckpoint&)> on_checkpoint;
  const std::atomic<bool>* stop = nullptr;
  std::optional<ParetoCheckpoint> resume;
};

/// Extra gains to place on the figure and in the result (single-objective tuned gains, say).
struct ParetoMark {
  std::string label;
  Gains gains;
};

/// An epsilon-constraint run (EpsilonCheck) and the best feasible point it found under eps.
struct EpsilonResult {
  double eps = 0;
  bool found = false;
  ParetoPoint point;
  long evaluations = 0;
};

/// The chattering levels of a front's epsilon runs: job.epsilon.levels values spread
/// geometrically over the front's chattering range (none without levels, a chattering objective
/// and a tracking one, or points). run_pareto runs at these; verify derives them again.
std::vector<double> epsilon_levels(const ParetoJob& job, const std::vector<ParetoPoint>& front);

/// What a controller's search leaves: the front (sorted by the first objective), the held-out runs
/// of each front point, its paper-gains point, the epsilon runs, and the search's counts.
struct ControllerFront {
  std::vector<ParetoPoint> front;
  std::vector<CostBreakdown> held_out;  ///< per front point; empty when the job has none
  ParetoPoint paper;
  std::vector<EpsilonResult> epsilon;
  long evaluations = 0;
  int generations = 0;
};

/// Runs the search for every controller of the job, then the held-out runs of every front point,
/// the epsilon checks, hypervolumes and the dominance table; returns the result document
/// (docs/PARETO.md). Stops cleanly between generations when *hooks.stop is set ("interrupted":
/// true, the fronts found so far kept; the result then has no epsilon runs for unfinished ones).
nlohmann::json run_pareto(const ParetoJob& job, const std::vector<ParetoMark>& marks, ParetoHooks& hooks);

/// The result document of fronts whose points are evaluated (run_pareto writes it, verify
/// recomputes it): per controller its front points (gains, parameters, objectives, feasibility,
/// per-scenario and held-out metrics), hypervolume and its share of the reference box, paper point,
/// epsilon runs (with how much each improves on the front at its chattering), search counts; the
/// dominance table; the marks.
nlohmann::json pareto_result_json(const ParetoJob& job, const std::vector<ControllerFront>& fronts,
                                  const std::vector<ParetoMark>& marks, const std::vector<ParetoPoint>& mark_points);

/// One point as a result records it: parameters, gains, objectives, feasibility, violation, the
/// per-scenario metrics, and the held-out ones when given.
nlohmann::json pareto_point_json(const ParetoJob& job, const GainsSpace& space, const ParetoPoint& p,
                                 const CostBreakdown* held);

}  // namespace smctune
