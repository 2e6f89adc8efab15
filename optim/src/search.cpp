#include "smctune/search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>

#include <ceres/ceres.h>
#include <nlopt.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "stage_run.hpp"

namespace smctune {

namespace {

using detail::Halt;
using detail::StageRun;
using detail::halt_words;

bool is_pagmo(Algorithm a) {
  return a == Algorithm::pg_cmaes || a == Algorithm::pg_sade || a == Algorithm::pg_pso;
}

bool is_local(Algorithm a) { return a == Algorithm::ln_bobyqa || a == Algorithm::ln_sbplx; }

nlopt::algorithm nlopt_algorithm(Algorithm a) {
  switch (a) {
    case Algorithm::gn_esch: return nlopt::GN_ESCH;
    case Algorithm::gn_isres: return nlopt::GN_ISRES;
    case Algorithm::gn_crs2_lm: return nlopt::GN_CRS2_LM;
    case Algorithm::gn_direct_l: return nlopt::GN_DIRECT_L;
    case Algorithm::gn_mlsl_lds: return nlopt::GN_MLSL_LDS;
    case Algorithm::ln_bobyqa: return nlopt::LN_BOBYQA;
    case Algorithm::ln_sbplx: return nlopt::LN_SBPLX;
    default: break;
  }
  throw std::logic_error("nlopt_algorithm: not an NLopt algorithm");
}

const char* nlopt_result_words(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    case nlopt::ROUNDOFF_LIMITED: return "roundoff limited";
    case nlopt::FORCED_STOP: return "forced stop";
    case nlopt::FAILURE: return "failure";
    case nlopt::INVALID_ARGS: return "invalid arguments";
    case nlopt::OUT_OF_MEMORY: return "out of memory";
    default: return "unknown nlopt result";
  }
}

double nlopt_objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  double cost = 0;
  // nlopt.hpp turns any exception into a forced stop, but only forced_stop keeps its meaning (the
  // others become "nlopt failure"): the real one waits in StageRun and run_stage rethrows it.
  if (!static_cast<StageRun*>(data)->cost_at(x.data(), cost)) throw nlopt::forced_stop();
  return cost;
}

std::string run_nlopt(StageRun& run, const Objective& objective, const StageOptions& options,
                      const Eigen::VectorXd& start) {
  const unsigned n = static_cast<unsigned>(objective.dim);
  nlopt::opt opt(nlopt_algorithm(options.algorithm), n);
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  // One more call than the remaining budget: the optimiser's first look at the start is free. StageRun
  // also enforces the exact budget (and the clock) itself, MLSL's local searches included.
  opt.set_maxeval(static_cast<int>(
      std::min<long>(options.max_evaluations - run.count() + 1, std::numeric_limits<int>::max())));
  if (options.max_seconds > 0) opt.set_maxtime(options.max_seconds);
  if (options.population > 0) opt.set_population(static_cast<unsigned>(options.population));
  if (is_local(options.algorithm)) {
    opt.set_xtol_rel(options.xtol_rel);
    opt.set_ftol_rel(options.ftol_rel);
  }
  if (options.algorithm == Algorithm::gn_mlsl_lds) {
    // NLopt 2.7.1 crashes with MLSL's default local optimiser: always give one. Each local search
    // gets a tenth of the stage budget (at least 10 (n + 1)), so that several basins are explored.
    nlopt::opt local(nlopt_algorithm(*options.local), n);
    local.set_lower_bounds(0.0);
    local.set_upper_bounds(1.0);
    local.set_xtol_rel(options.xtol_rel);
    local.set_ftol_rel(options.ftol_rel);
    local.set_maxeval(static_cast<int>(std::min<long>(
        std::max<long>(options.max_evaluations / 10, 10L * (n + 1)), options.max_evaluations)));
    opt.set_local_optimizer(local);
  }
  opt.set_min_objective(nlopt_objective, &run);

  std::vector<double> x(start.data(), start.data() + start.size());
  double f = 0;
  std::string termination;
  nlopt::srand(options.seed);  // per thread: the same seed gives the same run on any thread
  try {
    termination = nlopt_result_words(opt.optimize(x, f));
  } catch (const nlopt::roundoff_limited&) {  // thrown on good results too; StageRun kept the best
    termination = "roundoff limited";
  } catch (const nlopt::forced_stop&) {
    termination = run.halt() == Halt::none ? "forced stop" : halt_words(run.halt());
  } catch (...) {
    run.rethrow_error();  // an exception of the objective wins over NLopt's own report of it
    throw;
  }
  run.rethrow_error();
  return termination;
}

/// Ceres works on v = u + 1 in [1, 2]: its central-difference step is relative to |v|, so the
/// shift makes it nearly uniform (1-2 x ceres_relative_step in u) instead of vanishing near u = 0.
/// Coordinates Ceres has not moved map back to the start's exact values (no round-off from the
/// shift), so unperturbed coordinates of a difference quotient are bit-identical to the start's.
struct CeresResiduals {
  StageRun* run;
  std::vector<double> u0, v0;
  mutable std::vector<double> u;
  /// Ceres' point v as the unit point u (held in `u`).
  const double* unit(const double* v) const {
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = v[i] == v0[i] ? u0[i] : v[i] - 1.0;
    return u.data();
  }
  bool operator()(double const* const* parameters, double* residuals) const {
    return run->residuals_at(unit(parameters[0]), residuals);
  }
};

/// The same residuals with their exact Jacobian (Objective::residual_jacobian): dr/dv = dr/du.
class ExactResiduals final : public ceres::CostFunction {
 public:
  ExactResiduals(StageRun& run, const Eigen::VectorXd& u0, const std::vector<double>& v0, int residuals)
      : map_{&run, std::vector<double>(u0.data(), u0.data() + u0.size()), v0, std::vector<double>(v0.size())} {
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(v0.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!(jacobians && jacobians[0])) return map_(parameters, residuals);
    return map_.run->residual_jacobian_at(map_.unit(parameters[0]), residuals, jacobians[0]);
  }

 private:
  CeresResiduals map_;
};

/// Ends the solve at the end of an iteration when the stage must stop (flag, budget, clock, error).
class CeresStopCallback : public ceres::IterationCallback {
 public:
  explicit CeresStopCallback(StageRun& run) : run_(run) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return run_.may_continue() ? ceres::SOLVER_CONTINUE : ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }

 private:
  StageRun& run_;
};

std::string run_ceres(StageRun& run, const Objective& objective, const StageOptions& options,
                      const Eigen::VectorXd& start) {
  const int n = objective.dim;
  std::vector<double> x(start.data(), start.data() + n);
  for (double& v : x) v += 1.0;  // see CeresResiduals

  ceres::CostFunction* cost = nullptr;
  if (options.jacobian == JacobianKind::exact) {
    cost = new ExactResiduals(run, start, x, objective.residual_count);
  } else {
    ceres::NumericDiffOptions diff;
    diff.relative_step_size = options.ceres_relative_step;
    auto* numeric = new ceres::DynamicNumericDiffCostFunction<CeresResiduals, ceres::CENTRAL>(
        new CeresResiduals{&run, std::vector<double>(start.data(), start.data() + n), x,
                           std::vector<double>(static_cast<std::size_t>(n))},
        ceres::TAKE_OWNERSHIP, diff);
    numeric->AddParameterBlock(n);
    numeric->SetNumResiduals(objective.residual_count);
    cost = numeric;
  }

  ceres::Problem problem;  // owns `cost`
  problem.AddResidualBlock(cost, nullptr, x.data());
  for (int i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(x.data(), i, 1.0);
    problem.SetParameterUpperBound(x.data(), i, 2.0);
  }

  CeresStopCallback stop(run);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.ceres_max_iterations;
  so.initial_trust_region_radius = options.ceres_initial_radius;
  so.num_threads = 1;  // one residual block; parallelism lives inside the objective
  so.function_tolerance = options.ftol_rel;
  so.parameter_tolerance = options.xtol_rel;
  if (options.max_seconds > 0) so.max_solver_time_in_seconds = options.max_seconds;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  so.callbacks.push_back(&stop);

  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  run.rethrow_error();
  if (run.halt() != Halt::none) return halt_words(run.halt());
  return summary.message.empty() ? ceres::TerminationTypeToString(summary.termination_type)
                                 : summary.message;
}

/// The gradient stages' problem (docs/GRADIENTS.md). The mean cost (every part counted) is
/// minimised over u directly; the mean of the k largest of m parts (the worst, a CVaR) in the
/// epigraph form of Rockafellar and Uryasev over x = (u, t, z_1..z_m):
///   min t + (1/k) sum z_i   s.t.   c_i(u) - t - z_i <= 0,  z_i >= 0,
/// whose minimum over (t, z) at fixed u is that mean (t the k-th largest part). Each new u costs
/// one evaluation of the parts; the objective and the constraints of one point share it.
struct GradientProblem {
  GradientProblem(StageRun& r, const Objective& o) : run(r), objective(o) {}
  StageRun& run;
  const Objective& objective;
  int n = 0, m = 0, k = 0;
  bool epigraph = false;
  std::vector<double> u_seen;  // the last u evaluated, and its parts
  Eigen::VectorXd c;
  Eigen::MatrixXd G;
  double cost = 0;

  bool evaluate(const double* x) {
    if (!u_seen.empty() && std::equal(x, x + n, u_seen.begin())) return true;
    if (!run.parts_at(x, c, G)) return false;
    u_seen.assign(x, x + n);
    return true;
  }
};

double gradient_objective(unsigned, const double* x, double* grad, void* data) {
  auto& p = *static_cast<GradientProblem*>(data);
  if (p.epigraph) {  // t + (1/k) sum z
    if (grad) {
      std::fill(grad, grad + p.n, 0.0);
      grad[p.n] = 1;
      std::fill(grad + p.n + 1, grad + p.n + 1 + p.m, 1.0 / p.k);
    }
    double f = x[p.n];
    for (int i = 0; i < p.m; ++i) f += x[p.n + 1 + i] / p.k;
    return f;
  }
  if (!p.evaluate(x)) throw nlopt::forced_stop();
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, p.n) = p.G.colwise().sum().transpose() / p.m;
  return p.c.sum() / p.m;
}

void gradient_constraints(unsigned, double* result, unsigned, const double* x, double* grad, void* data) {
  auto& p = *static_cast<GradientProblem*>(data);
  if (!p.evaluate(x)) throw nlopt::forced_stop();
  const int dim = p.n + 1 + p.m;
  for (int i = 0; i < p.m; ++i) {
    result[i] = p.c[i] - x[p.n] - x[p.n + 1 + i];
    if (!grad) continue;
    double* row = grad + static_cast<std::ptrdiff_t>(i) * dim;
    std::fill(row, row + dim, 0.0);
    for (int j = 0; j < p.n; ++j) row[j] = p.G(i, j);
    row[p.n] = -1;
    row[p.n + 1 + i] = -1;
  }
}

std::string run_gradient(StageRun& run, const Objective& objective, const StageOptions& options,
                         const Eigen::VectorXd& start) {
  GradientProblem p{run, objective};
  p.n = objective.dim;
  p.m = objective.parts_count;
  p.k = objective.parts_counted;
  p.epigraph = p.k < p.m;
  if (!p.evaluate(start.data())) return halt_words(run.halt());
  const int dim = p.epigraph ? p.n + 1 + p.m : p.n;
  std::vector<double> x(start.data(), start.data() + p.n), lower(static_cast<std::size_t>(dim), 0.0),
      upper(static_cast<std::size_t>(dim), 1.0);
  if (p.epigraph) {  // t at the k-th largest part, z the excess over it; bounds far above the start's parts
    std::vector<double> sorted(p.c.data(), p.c.data() + p.m);
    std::sort(sorted.begin(), sorted.end(), std::greater<>());
    const double t = sorted[static_cast<std::size_t>(p.k - 1)];
    x.push_back(t);
    for (int i = 0; i < p.m; ++i) x.push_back(std::max(0.0, p.c[i] - t));
    std::fill(upper.begin() + p.n, upper.end(), 10 * (sorted.front() + 1));
  }
  nlopt::opt opt(options.algorithm == Algorithm::ld_mma ? nlopt::LD_MMA : nlopt::LD_SLSQP, static_cast<unsigned>(dim));
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_min_objective(gradient_objective, &p);
  if (p.epigraph) opt.add_inequality_mconstraint(gradient_constraints, &p, std::vector<double>(static_cast<std::size_t>(p.m), 1e-9));
  opt.set_xtol_rel(options.xtol_rel);
  opt.set_ftol_rel(options.ftol_rel);
  if (options.max_seconds > 0) opt.set_maxtime(options.max_seconds);
  double f = 0;
  std::string termination;
  try {
    termination = nlopt_result_words(opt.optimize(x, f));
  } catch (const nlopt::roundoff_limited&) {
    termination = "roundoff limited";
  } catch (const nlopt::forced_stop&) {
    termination = run.halt() == Halt::none ? "forced stop" : halt_words(run.halt());
  } catch (...) {
    run.rethrow_error();
    throw;
  }
  run.rethrow_error();
  return termination;
}

/// Uniform random points of the box from the stage's seed (portable draws, types.hpp).
std::string run_random(StageRun& run, const Objective& objective, const StageOptions& options) {
  std::mt19937_64 rng(options.seed);
  Eigen::VectorXd u(objective.dim);
  double cost = 0;
  while (true) {
    for (int i = 0; i < objective.dim; ++i) u[i] = uniform01(rng);
    if (!run.cost_at(u.data(), cost)) break;
  }
  run.rethrow_error();
  return halt_words(run.halt());
}

/// Coordinate pattern search: from the best point, try +-step on one parameter at a time (taking
/// the first improvement); when a whole sweep improves nothing, halve the step down to
/// polish_step; at the smallest step, evaluate the objective's candidates and move to the best
/// one if it improves. Ends at a point where neither improves: a local minimum for those moves.
std::string run_polish(StageRun& run, const Objective& objective, const StageOptions& options,
                       const Eigen::VectorXd& start, bool& local_minimum) {
  std::map<std::vector<double>, double> seen;  // points revisited by the pattern cost nothing
  const auto cost_of = [&](const Eigen::VectorXd& v, double& c) {
    const std::vector<double> key(v.data(), v.data() + v.size());
    if (const auto it = seen.find(key); it != seen.end()) {
      c = it->second;
      return true;
    }
    if (!run.cost_at(v.data(), c)) return false;
    seen.emplace(key, c);
    return true;
  };
  Eigen::VectorXd u = start;
  double f = 0;
  if (!cost_of(u, f)) return halt_words(run.halt());  // the start: evaluated already, free
  const double smallest = options.polish_step;
  double step = std::min(4 * smallest, 0.25);
  while (true) {
    bool improved = false;
    for (int i = 0; i < objective.dim; ++i) {
      for (const double sign : {1.0, -1.0}) {
        Eigen::VectorXd v = u;
        v[i] = std::clamp(u[i] + sign * step, 0.0, 1.0);
        if (v[i] == u[i]) continue;
        double fv = 0;
        if (!cost_of(v, fv)) return halt_words(run.halt());
        if (fv < f) {
          u = v;
          f = fv;
          improved = true;
          break;
        }
      }
    }
    if (improved) continue;
    if (step > smallest) {
      step = std::max(step / 2, smallest);
      continue;
    }
    bool moved = false;
    if (objective.candidates) {
      Eigen::VectorXd best = u;
      double best_f = f;
      for (const Eigen::VectorXd& c : objective.candidates(u)) {
        if (c.size() != u.size()) throw std::logic_error("objective.candidates: wrong dimension");
        double fc = 0;
        if (!cost_of(c, fc)) return halt_words(run.halt());
        if (fc < best_f) {
          best = c;
          best_f = fc;
        }
      }
      if (best_f < f) {
        u = best;
        f = best_f;
        moved = true;
        step = std::min(4 * smallest, 0.25);
      }
    }
    if (!moved) {
      local_minimum = true;
      char words[160];
      std::snprintf(words, sizeof words,
                    "local minimum: no single-parameter step of +-%g in unit coordinates%s improves",
                    smallest, objective.candidates ? " and no candidate" : "");
      return words;
    }
  }
}

}  // namespace

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const EnumName<Algorithm>& e : kAlgorithms) names.emplace_back(e.name);
  return names;
}

Algorithm algorithm_from_string(const std::string& name, const Where& at) {
  std::string valid;
  for (const EnumName<Algorithm>& e : kAlgorithms) {
    if (name == e.name) return e.value;
    valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  }
  at.fail("unknown algorithm (valid: " + valid + ")", "\"" + name + "\"");
}

void read_value(const nlohmann::json& v, const Where& at, Algorithm& out) {
  if (!v.is_string()) at.fail("must be a string naming an algorithm", format_json(v));
  out = algorithm_from_string(v.get<std::string>(), at);
}

bool uses_exact_derivatives(const StageOptions& options) {
  return (options.algorithm == Algorithm::ceres && options.jacobian == JacobianKind::exact) ||
         options.algorithm == Algorithm::ld_mma || options.algorithm == Algorithm::ld_slsqp;
}

void StageOptions::validate(const Where& at) const {
  // MLSL's local optimiser is always explicit (NLopt's default crashes); other stages have none
  if (algorithm == Algorithm::gn_mlsl_lds && !local) (at / "local").fail("is required", "nothing");
  if (algorithm != Algorithm::gn_mlsl_lds && local)
    (at / "local").fail("is only for gn_mlsl_lds stages", std::string("\"") + to_string(*local) + "\"");
  if (local && !is_local(*local))
    (at / "local").fail("must be ln_bobyqa or ln_sbplx", std::string("\"") + to_string(*local) + "\"");
  if (!(max_evaluations > 0 && max_evaluations <= kMaxEvaluations))
    (at / "max_evaluations").fail("must be in [1, " + std::to_string(kMaxEvaluations) + "]", std::to_string(max_evaluations));
  if (!(max_seconds >= 0) || !std::isfinite(max_seconds))
    (at / "max_seconds").fail("must be finite and >= 0 (0 = no limit)", max_seconds);
  if (!(population >= 0)) (at / "population").fail("must be >= 0 (0 = the algorithm's default)", population);
  if (!(xtol_rel >= 0) || !std::isfinite(xtol_rel)) (at / "xtol_rel").fail("must be finite and >= 0", xtol_rel);
  if (!(ftol_rel >= 0) || !std::isfinite(ftol_rel)) (at / "ftol_rel").fail("must be finite and >= 0", ftol_rel);
  if (!(ceres_max_iterations > 0)) (at / "ceres_max_iterations").fail("must be > 0", ceres_max_iterations);
  (at / "ceres_initial_radius").check_range(ceres_initial_radius, 1e-6, 1e16);
  if (!(ceres_relative_step > 0 && ceres_relative_step < 0.5))
    (at / "ceres_relative_step").fail("must be in (0, 0.5)", ceres_relative_step);
  (at / "polish_step").check_range(polish_step, 0, 0.25, true);
}

StageResult run_stage(const Objective& objective, const StageOptions& options,
                      const Eigen::VectorXd& start, SearchMonitor& monitor) {
  try {  // options reach here validated (job files, the CLI): a bad one is the program's defect
    options.validate(Where("run_stage", "options"));
  } catch (const InputError& e) {
    throw std::invalid_argument(e.what());
  }
  const int n = objective.dim;
  if (n <= 0) throw std::invalid_argument("run_stage: objective.dim must be > 0, got " + std::to_string(n));
  if (!objective.cost) throw std::invalid_argument("run_stage: objective.cost must be set");
  if (start.size() != n)
    throw std::invalid_argument("run_stage: start: expected " + std::to_string(n) + " values, got " +
                     std::to_string(start.size()));
  if (!start.allFinite()) throw std::invalid_argument("run_stage: start must be finite");
  const bool least_squares = options.algorithm == Algorithm::ceres;
  if (least_squares && (!objective.residuals || objective.residual_count <= 0))
    throw std::invalid_argument("run_stage: a ceres stage needs a least-squares objective");
  if (least_squares && options.jacobian == JacobianKind::exact && !objective.residual_jacobian)
    throw std::invalid_argument("run_stage: an exact ceres stage needs the residuals' Jacobian");
  const bool gradient = options.algorithm == Algorithm::ld_mma || options.algorithm == Algorithm::ld_slsqp;
  if (gradient && (!objective.parts || objective.parts_counted < 1 || objective.parts_counted > objective.parts_count))
    throw std::invalid_argument("run_stage: a gradient stage needs the cost's parts and their gradients");

  // A start a rounding error outside the box (e.g. converted from a resumed file) is clamped.
  const Eigen::VectorXd u0 = start.cwiseMax(0.0).cwiseMin(1.0);
  StageRun run(objective, options, monitor);
  run.evaluate_start(u0, least_squares);

  StageResult result;
  if (!run.has_best()) {  // stopped before the start: nothing was evaluated
    result.best_u = u0;
    result.best_cost = std::numeric_limits<double>::infinity();
    result.interrupted = true;
    result.termination = "forced stop before the start was evaluated";
    result.seconds = run.elapsed();
    return result;
  }
  if (!run.may_continue())
    result.termination = halt_words(run.halt());
  else if (least_squares)
    result.termination = run_ceres(run, objective, options, u0);
  else if (is_pagmo(options.algorithm))
    result.termination = detail::run_pagmo(run, objective, options, u0);
  else if (options.algorithm == Algorithm::random)
    result.termination = run_random(run, objective, options);
  else if (options.algorithm == Algorithm::polish)
    result.termination = run_polish(run, objective, options, u0, result.local_minimum);
  else if (gradient)
    result.termination = run_gradient(run, objective, options, u0);
  else
    result.termination = run_nlopt(run, objective, options, u0);
  run.rethrow_error();
  result.best_u = run.best_u();
  result.best_cost = run.best_cost();
  result.evaluations = run.count();
  result.seconds = run.elapsed();
  result.interrupted = run.halt() == Halt::stop_requested;
  return result;
}

}  // namespace smctune
