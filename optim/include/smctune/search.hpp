#pragma once
// Optimisers over the unit box [0,1]^n: NLopt global/local algorithms and Ceres least squares, one
// stage at a time, with budgets, seeds, a best-so-far record, progress callbacks and a stop flag.
// The objective knows nothing about robots: optim/cost.hpp builds one from a scenario set.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "smctune/names.hpp"

namespace smctune {

class Where;

/// What the optimisers minimise. `cost(u)` must be finite for every u (penalties, not NaN); u may
/// lie slightly outside [0,1] when Ceres differentiates at a bound; run_stage clamps every point
/// to the box before it calls the objective.
struct Objective {
  int dim = 0;
  std::function<double(const Eigen::VectorXd& u)> cost;
  /// Least-squares form for Ceres: residuals r(u) with sum r_i^2 = cost(u). Optional.
  int residual_count = 0;
  std::function<void(const Eigen::VectorXd& u, Eigen::VectorXd& r)> residuals;
  /// Optional, exact derivatives (docs/GRADIENTS.md): the residuals and their Jacobian J
  /// (residual_count x dim) at u, for a ceres stage with "jacobian": "exact".
  std::function<void(const Eigen::VectorXd& u, Eigen::VectorXd& r, Eigen::MatrixXd& J)> residual_jacobian;
  /// Optional, for the gradient stages (ld_mma, ld_slsqp): the cost at u, returned, and its parts:
  /// the scenario costs c (parts_count of them) and their gradients G (parts_count x dim). The cost
  /// is the mean of the parts_counted largest parts (all of them: the mean; one: the worst; the
  /// worst ceil(alpha m): the CVaR), which a gradient stage minimises in epigraph form.
  int parts_count = 0, parts_counted = 0;
  std::function<double(const Eigen::VectorXd& u, Eigen::VectorXd& c, Eigen::MatrixXd& G)> parts;
  /// Optional: discrete neighbours of u worth trying (e.g. the exponents snapped to odd ratios),
  /// points of the box. The polish stage evaluates them once no small step improves.
  std::function<std::vector<Eigen::VectorXd>(const Eigen::VectorXd& u)> candidates;
};

enum class Algorithm {
  gn_esch,      ///< NLopt evolutionary strategy (global)
  gn_isres,     ///< improved stochastic ranking evolution strategy (global)
  gn_crs2_lm,   ///< controlled random search with local mutation (global)
  gn_direct_l,  ///< DIRECT-L (global, deterministic)
  gn_mlsl_lds,  ///< multi-level single linkage, low-discrepancy starts (global) + `local`
  ln_bobyqa,    ///< local, derivative-free quadratic models
  ln_sbplx,     ///< local, subplex
  ceres,        ///< Ceres bounded least squares, central differences or exact Jacobians ("jacobian")
  ld_mma,       ///< NLopt's method of moving asymptotes on exact gradients (local; epigraph form)
  ld_slsqp,     ///< NLopt's sequential quadratic programming on exact gradients (local; epigraph form)
  pg_cmaes,     ///< pagmo2 CMA-ES, covariance matrix adaptation evolution strategy (global)
  pg_sade,      ///< pagmo2 self-adaptive differential evolution, jDE variant (global)
  pg_pso,       ///< pagmo2 particle swarm optimisation (global)
  random,       ///< uniform random search in the box: a baseline for the others
  polish,       ///< coordinate pattern search down to `polish_step`, then the objective's candidates
};
inline constexpr EnumName<Algorithm> kAlgorithms[] = {
    {Algorithm::gn_esch, "gn_esch"},         {Algorithm::gn_isres, "gn_isres"},
    {Algorithm::gn_crs2_lm, "gn_crs2_lm"},   {Algorithm::gn_direct_l, "gn_direct_l"},
    {Algorithm::gn_mlsl_lds, "gn_mlsl_lds"}, {Algorithm::ln_bobyqa, "ln_bobyqa"},
    {Algorithm::ln_sbplx, "ln_sbplx"},       {Algorithm::ceres, "ceres"},
    {Algorithm::pg_cmaes, "pg_cmaes"},       {Algorithm::pg_sade, "pg_sade"},
    {Algorithm::pg_pso, "pg_pso"},           {Algorithm::random, "random"},
    {Algorithm::polish, "polish"},           {Algorithm::ld_mma, "ld_mma"},
    {Algorithm::ld_slsqp, "ld_slsqp"},
};
constexpr const auto& enum_names(Algorithm) { return kAlgorithms; }
inline const char* to_string(Algorithm a) { return enum_name(a); }
/// Throws InputError "<file>: <path>: unknown algorithm "x" (valid: gn_esch, ...)".
Algorithm algorithm_from_string(const std::string& name, const Where& at);
/// A stage's "algorithm" or "local" field (fields.hpp), with algorithm_from_string's message.
void read_value(const nlohmann::json& v, const Where& at, Algorithm& out);
std::vector<std::string> algorithm_names();

/// How a ceres stage gets its Jacobian: central differences of the cost, or the exact derivatives
/// of the closed loop (forward sensitivities, docs/GRADIENTS.md).
enum class JacobianKind { numeric, exact };
inline constexpr EnumName<JacobianKind> kJacobianKinds[] = {{JacobianKind::numeric, "numeric"},
                                                            {JacobianKind::exact, "exact"}};
constexpr const auto& enum_names(JacobianKind) { return kJacobianKinds; }
/// The stage runs on exact derivatives: a ceres stage with "jacobian": "exact", or ld_mma, ld_slsqp.
struct StageOptions;
bool uses_exact_derivatives(const StageOptions& options);

/// The largest evaluation budget of a stage, in job files and on the command line alike.
inline constexpr long kMaxEvaluations = 100000000;

/// One stage of a search. Defaults are a reasonable global stage.
struct StageOptions {
  Algorithm algorithm = Algorithm::gn_esch;
  /// The local optimiser of gn_mlsl_lds (ln_bobyqa or ln_sbplx): set for MLSL and only there; a
  /// job file must name it for MLSL and may not elsewhere.
  std::optional<Algorithm> local;
  long max_evaluations = 300;              ///< in [1, kMaxEvaluations]: cost evaluations of this stage
  double max_seconds = 0;                  ///< wall-clock budget of this stage, 0 = none, >= 0
  std::uint64_t seed = 1;                  ///< NLopt's generator is reseeded with it per stage
  int population = 0;                      ///< NLopt or pagmo2 population (0 = the algorithm's default)
  double xtol_rel = 1e-6;                  ///< local algorithms: stop on a relative step in u
  double ftol_rel = 1e-9;                  ///< local algorithms: stop on a relative cost change
  int ceres_max_iterations = 20;           ///< ceres: trust-region iterations
  double ceres_relative_step = 1e-3;       ///< ceres: central-difference step in u (relative)
  JacobianKind jacobian = JacobianKind::numeric;  ///< ceres: how the Jacobian is computed
  /// ceres: the initial trust-region radius (Ceres' initial_trust_region_radius; its default 1e4
  /// makes the first steps nearly Gauss-Newton's: docs/GRADIENTS.md measures 1 on the exact stage).
  double ceres_initial_radius = 1e4;
  /// polish: the step in unit coordinates at which it ends, in (0, 0.25]: it starts at 4x this,
  /// halves when no single-parameter step +-step improves, and stops at this step once neither
  /// such a step nor a candidate of the objective improves (docs/TUNING.md).
  double polish_step = 0.01;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a stage of a job's "pipeline"
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("algorithm", s.algorithm);
    a("local", s.local);
    a("max_evaluations", s.max_evaluations);
    a("max_seconds", s.max_seconds);
    a("seed", s.seed);
    a("population", s.population);
    a("xtol_rel", s.xtol_rel);
    a("ftol_rel", s.ftol_rel);
    a("ceres_max_iterations", s.ceres_max_iterations);
    a("ceres_relative_step", s.ceres_relative_step);
    // written only when set, so that records from before these keys stay as they were
    if (Archive::kReading || s.jacobian != JacobianKind::numeric)
      a("jacobian", only_if(s.algorithm == Algorithm::ceres, s.jacobian, "applies to ceres stages only"));
    if (Archive::kReading || s.ceres_initial_radius != 1e4)
      a("ceres_initial_radius",
        only_if(s.algorithm == Algorithm::ceres, s.ceres_initial_radius, "applies to ceres stages only"));
    a("polish_step", s.polish_step);
  }
  /// Every constraint; InputError naming `at` (the stage's path) and the field.
  void validate(const Where& at) const;
};

/// One cost evaluation, as seen by a monitor.
struct Evaluation {
  long index = 0;       ///< 1-based over the whole search (continues across stages)
  int stage = 0;        ///< 0-based stage index
  double seconds = 0;   ///< since the search started
  double cost = 0;
  double best_cost = 0; ///< best so far, this one included
  Eigen::VectorXd u;
};

/// Observes a search and can stop it. `stop` is polled before every evaluation; when it is set the
/// stage ends cleanly with `interrupted` and the best point so far.
struct SearchMonitor {
  std::function<void(const Evaluation&)> on_evaluation;  ///< may be empty
  const std::atomic<bool>* stop = nullptr;
  long evaluations_before = 0;  ///< evaluations of earlier stages (for indices and resumes)
  int stage = 0;                ///< copied into Evaluation::stage
  double seconds_before = 0;
};

struct StageResult {
  Eigen::VectorXd best_u;
  double best_cost = 0;
  long evaluations = 0;
  double seconds = 0;
  bool interrupted = false;
  std::string termination;  ///< NLopt result code or Ceres termination, in words
  /// polish only: it ended because no +-polish_step step and no candidate improved the best point
  bool local_minimum = false;
};

/// Runs one stage from `start` (in [0,1]^n; the start is evaluated first and counts), returning the
/// best point seen. Never throws for a normal stop (budget, tolerance, interruption, NLopt's
/// roundoff-limited); throws InputError for an impossible request (ceres without residuals).
StageResult run_stage(const Objective& objective, const StageOptions& options,
                      const Eigen::VectorXd& start, SearchMonitor& monitor);

}  // namespace smctune
