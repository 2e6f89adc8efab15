// The stage optimisers on cheap synthetic objectives with known optima: every algorithm must find
// them, and the bookkeeping (budget, monitor, stop flag, exceptions, seeds, options) must hold exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/search.hpp"
#include "smctune/types.hpp"

namespace smctune {
namespace {

const double kPi = std::acos(-1.0);

/// sum_i w_i (u_i - c_i)^2, minimum 0 at c = (0.3, 0.7, 0.55); residuals r_i = sqrt(w_i) (u_i - c_i).
/// Counts its calls and records the smallest and largest coordinate it was asked about.
struct Quadratic {
  Eigen::Vector3d c{0.3, 0.7, 0.55};
  Eigen::Vector3d w{1.0, 2.0, 0.5};
  long calls = 0;
  double lowest = 1, highest = 0;

  void see(const Eigen::VectorXd& u) {
    ++calls;
    lowest = std::min(lowest, u.minCoeff());
    highest = std::max(highest, u.maxCoeff());
  }
  Objective objective() {
    Objective o;
    o.dim = 3;
    o.cost = [this](const Eigen::VectorXd& u) {
      see(u);
      return (w.array() * (u - c).array().square()).sum();
    };
    o.residual_count = 3;
    o.residuals = [this](const Eigen::VectorXd& u, Eigen::VectorXd& r) {
      see(u);
      r = w.array().sqrt() * (u - c).array();
    };
    return o;
  }
};

/// A 2-D Rastrigin bowl: z = 5 (u - c), f = sum z^2 + 10 (1 - cos 2 pi z). Global minimum 0 at
/// c = (0.62, 0.37); about 25 local minima in the box, spaced 0.2 in u, the nearest ones at f ~ 1.
struct Rastrigin {
  Eigen::Vector2d c{0.62, 0.37};
  Objective objective() const {
    Objective o;
    o.dim = 2;
    o.cost = [c = c](const Eigen::VectorXd& u) {
      double f = 0;
      for (int i = 0; i < 2; ++i) {
        const double z = 5 * (u[i] - c[i]);
        f += z * z + 10 * (1 - std::cos(2 * kPi * z));
      }
      return f;
    };
    return o;
  }
};

StageOptions options_for(Algorithm a, long budget, std::uint64_t seed = 7) {
  StageOptions o;
  o.algorithm = a;
  o.max_evaluations = budget;
  o.seed = seed;
  if (a == Algorithm::gn_mlsl_lds) o.local = Algorithm::ln_bobyqa;  // MLSL names its local optimiser
  return o;
}

StageResult run(const Objective& objective, const StageOptions& options, const Eigen::VectorXd& start) {
  SearchMonitor monitor;
  return run_stage(objective, options, start, monitor);
}

const std::vector<Algorithm> kAll = {Algorithm::gn_esch,     Algorithm::gn_isres,    Algorithm::gn_crs2_lm,
                                     Algorithm::gn_direct_l, Algorithm::gn_mlsl_lds, Algorithm::ln_bobyqa,
                                     Algorithm::ln_sbplx,    Algorithm::ceres,       Algorithm::pg_cmaes,
                                     Algorithm::pg_sade,     Algorithm::pg_pso,      Algorithm::random,
                                     Algorithm::polish};
const std::vector<Algorithm> kGlobal = {Algorithm::gn_esch, Algorithm::gn_isres, Algorithm::gn_crs2_lm,
                                        Algorithm::gn_direct_l, Algorithm::gn_mlsl_lds};

// ---------------------------------------------------------------------------------------------------
// Known optima

struct QuadraticCase {
  Algorithm algorithm;
  long budget;
  double tolerance;  ///< max |u - c| accepted
};

class EveryAlgorithm : public ::testing::TestWithParam<QuadraticCase> {};

TEST_P(EveryAlgorithm, FindsTheMinimumOfAShiftedQuadratic) {
  const QuadraticCase& k = GetParam();
  Quadratic q;
  const Eigen::Vector3d start(0.9, 0.1, 1.0);  // one coordinate on a bound: Ceres steps past it
  const StageResult r = run(q.objective(), options_for(k.algorithm, k.budget), start);
  SCOPED_TRACE(std::string(to_string(k.algorithm)) + ": " + r.termination);
  EXPECT_LE((r.best_u - q.c).cwiseAbs().maxCoeff(), k.tolerance);
  EXPECT_LE(r.best_cost, 3 * k.tolerance * k.tolerance);  // w <= 2 per coordinate
  EXPECT_GE(r.evaluations, 2);
  EXPECT_LE(r.evaluations, k.budget);
  EXPECT_EQ(r.evaluations, q.calls);  // every objective call is counted, no more
  EXPECT_FALSE(r.interrupted);
  EXPECT_FALSE(r.termination.empty());
  EXPECT_GE(q.lowest, 0.0);  // the objective never sees a point outside the box
  EXPECT_LE(q.highest, 1.0);
}

// Tolerances (margins over the worst of seeds 1-30, measured): the local methods converge to about
// xtol_rel = 1e-6 (Ceres is exact on a linear residual, BOBYQA on a quadratic, and MLSL polishes with
// BOBYQA); DIRECT-L subdivides boxes by thirds (worst 3e-8 here); CRS2 converges its population
// (worst 2e-4 at 1000 evaluations); ESCH and ISRES only sample, and reach about 1e-2 (cost ~1e-4)
// with 5000 evaluations (worst 1.1e-2 and 6.6e-3). pagmo2: CMA-ES reaches 4.6e-7 with 1000, SADE
// 1.4e-7 and PSO 7.4e-5 with 2000; random search 7.1e-2 with 5000 (the baseline); the polish's
// coordinate steps are exact on this separable quadratic (4e-16) within 500.
INSTANTIATE_TEST_SUITE_P(
    Search, EveryAlgorithm,
    ::testing::Values(QuadraticCase{Algorithm::gn_esch, 5000, 3e-2},
                      QuadraticCase{Algorithm::gn_isres, 5000, 2e-2},
                      QuadraticCase{Algorithm::gn_crs2_lm, 2000, 1e-3},
                      QuadraticCase{Algorithm::gn_direct_l, 2000, 1e-4},
                      QuadraticCase{Algorithm::gn_mlsl_lds, 2000, 1e-5},
                      QuadraticCase{Algorithm::ln_bobyqa, 500, 1e-5},
                      QuadraticCase{Algorithm::ln_sbplx, 1000, 1e-4},
                      QuadraticCase{Algorithm::ceres, 500, 1e-5},
                      QuadraticCase{Algorithm::pg_cmaes, 1000, 1e-5},
                      QuadraticCase{Algorithm::pg_sade, 2000, 1e-5},
                      QuadraticCase{Algorithm::pg_pso, 2000, 1e-3},
                      QuadraticCase{Algorithm::random, 5000, 0.1},
                      QuadraticCase{Algorithm::polish, 500, 1e-6}),
    [](const ::testing::TestParamInfo<QuadraticCase>& p) { return std::string(to_string(p.param.algorithm)); });

struct RastriginCase {
  Algorithm algorithm;
  long budget;
  int population;  ///< 0: NLopt's default
};

class GlobalAlgorithm : public ::testing::TestWithParam<RastriginCase> {};

TEST_P(GlobalAlgorithm, FindsTheGlobalMinimumOfARastriginBowl) {
  const RastriginCase& k = GetParam();
  const Rastrigin f;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {  // not one lucky seed
    StageOptions o = options_for(k.algorithm, k.budget, seed);
    o.population = k.population;
    // Start in a wrong basin (f ~ 8 there), so that a local search alone would stay in it.
    const StageResult r = run(f.objective(), o, Eigen::Vector2d(0.2, 0.77));
    SCOPED_TRACE(std::string(to_string(k.algorithm)) + " seed " + std::to_string(seed) + ": " + r.termination);
    // Basins are 0.2 wide: 0.02 is well inside the global one (next minima at f ~ 1).
    EXPECT_LE((r.best_u - f.c).cwiseAbs().maxCoeff(), 0.02);
    EXPECT_LT(r.best_cost, 0.9);
    EXPECT_LE(r.evaluations, k.budget);
  }
}

// Budgets and populations: with NLopt's default population CRS2 converged into a neighbouring basin
// for 5 of 30 seeds, with 80 points for none; ESCH and ISRES need about 5000 evaluations to be in the
// global basin for all 30 seeds (worst |u - c| 0.009 and 0.012); DIRECT-L and MLSL need far fewer.
// pagmo2's SADE needs 1000 (all 30 seeds in the basin, worst 3e-5), PSO 2000 (worst 1e-3). CMA-ES is
// not in this list: a local-ish strategy, it reached the global basin for 25 of 30 seeds with 5000
// evaluations and its restarts; nor is random search (27 of 30) or the polish (local by design).
INSTANTIATE_TEST_SUITE_P(Search, GlobalAlgorithm,
                         ::testing::Values(RastriginCase{Algorithm::gn_esch, 5000, 0},
                                           RastriginCase{Algorithm::gn_isres, 5000, 0},
                                           RastriginCase{Algorithm::gn_crs2_lm, 3000, 80},
                                           RastriginCase{Algorithm::gn_direct_l, 1000, 0},
                                           RastriginCase{Algorithm::gn_mlsl_lds, 1000, 0},
                                           RastriginCase{Algorithm::pg_sade, 1000, 0},
                                           RastriginCase{Algorithm::pg_pso, 2000, 0}),
                         [](const ::testing::TestParamInfo<RastriginCase>& p) {
                           return std::string(to_string(p.param.algorithm));
                         });

TEST(Search, ALocalAlgorithmStaysInTheBasinOfItsStart) {
  // The control experiment for the Rastrigin test: it is really multimodal.
  const Rastrigin f;
  const StageResult r = run(f.objective(), options_for(Algorithm::ln_bobyqa, 3000), Eigen::Vector2d(0.2, 0.77));
  EXPECT_GT(r.best_cost, 0.9);
}

// ---------------------------------------------------------------------------------------------------
// Budget, monitor, stop flag, start, exceptions

TEST(Search, TheEvaluationBudgetIsRespectedExactly) {
  for (Algorithm a : kAll) {
    const Rastrigin f;
    Quadratic q;
    const bool ls = a == Algorithm::ceres;
    long calls = 0;
    Objective o = ls ? q.objective() : f.objective();
    const auto cost = o.cost;
    o.cost = [&](const Eigen::VectorXd& u) { ++calls; return cost(u); };
    const long budget = 23;
    const StageResult r = run(o, options_for(a, budget), ls ? Eigen::VectorXd(Eigen::Vector3d(0.9, 0.1, 0.2))
                                                             : Eigen::VectorXd(Eigen::Vector2d(0.2, 0.77)));
    SCOPED_TRACE(std::string(to_string(a)) + ": " + r.termination);
    EXPECT_LE(r.evaluations, budget);
    EXPECT_EQ(r.evaluations, ls ? q.calls : calls);
    if (a != Algorithm::ln_bobyqa && a != Algorithm::ln_sbplx && a != Algorithm::polish && !ls) {
      // the global methods use the whole budget, and say so
      EXPECT_EQ(r.evaluations, budget);
      EXPECT_EQ(r.termination, "maxeval reached");
    }
  }
  // a budget of one is the start alone
  const Rastrigin f;
  const StageResult one = run(f.objective(), options_for(Algorithm::gn_crs2_lm, 1), Eigen::Vector2d(0.2, 0.77));
  EXPECT_EQ(one.evaluations, 1);
  EXPECT_EQ(one.best_u, Eigen::VectorXd(Eigen::Vector2d(0.2, 0.77)));
}

TEST(Search, MonitorIndicesContinueFromEarlierStages) {
  for (Algorithm a : {Algorithm::gn_isres, Algorithm::gn_mlsl_lds, Algorithm::ln_sbplx, Algorithm::ceres}) {
    Quadratic q;
    std::vector<Evaluation> seen;
    SearchMonitor m;
    m.evaluations_before = 100;
    m.seconds_before = 5.0;
    m.on_evaluation = [&](const Evaluation& e) { seen.push_back(e); };
    const StageResult r = run_stage(q.objective(), options_for(a, 200), Eigen::Vector3d(0.9, 0.1, 0.2), m);
    SCOPED_TRACE(to_string(a));
    ASSERT_EQ(static_cast<long>(seen.size()), r.evaluations);
    double best = seen.front().cost;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      EXPECT_EQ(seen[i].index, 101 + static_cast<long>(i));
      EXPECT_GE(seen[i].seconds, 5.0);
      if (i > 0) {
        EXPECT_GE(seen[i].seconds, seen[i - 1].seconds);
      }
      best = std::min(best, seen[i].cost);
      EXPECT_EQ(seen[i].best_cost, best);
      EXPECT_EQ(seen[i].u.size(), 3);
    }
    EXPECT_EQ(seen.front().u, Eigen::VectorXd(Eigen::Vector3d(0.9, 0.1, 0.2)));  // the start comes first
    EXPECT_EQ(r.best_cost, best);
  }
}

TEST(Search, TheStopFlagEndsTheStageWithTheBestPointSoFar) {
  for (Algorithm a : {Algorithm::gn_esch, Algorithm::gn_direct_l, Algorithm::gn_mlsl_lds, Algorithm::ln_bobyqa,
                      Algorithm::ceres}) {
    Quadratic q;
    std::atomic<bool> stop{false};
    const long k = 17;
    double best = 1e300;
    Eigen::VectorXd best_u;
    SearchMonitor m;
    m.stop = &stop;
    m.on_evaluation = [&](const Evaluation& e) {
      if (e.cost < best) {
        best = e.cost;
        best_u = e.u;
      }
      if (e.index == k) stop = true;
    };
    const StageResult r = run_stage(q.objective(), options_for(a, 1000), Eigen::Vector3d(0.9, 0.1, 0.2), m);
    SCOPED_TRACE(std::string(to_string(a)) + ": " + r.termination);
    EXPECT_TRUE(r.interrupted);
    EXPECT_EQ(r.evaluations, k);
    EXPECT_EQ(q.calls, k);
    EXPECT_EQ(r.best_cost, best);
    EXPECT_EQ(r.best_u, best_u);
    EXPECT_EQ(r.termination, "forced stop");
  }
}

TEST(Search, AStopRequestedBeforeTheStageEvaluatesNothing) {
  Quadratic q;
  std::atomic<bool> stop{true};
  SearchMonitor m;
  m.stop = &stop;
  const StageResult r = run_stage(q.objective(), options_for(Algorithm::ln_bobyqa, 100), Eigen::Vector3d(0.9, 0.1, 0.2), m);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.evaluations, 0);
  EXPECT_EQ(q.calls, 0);
}

TEST(Search, TheResultIsNeverWorseThanTheStart) {
  // Start at the optimum itself (cost exactly 0); short stochastic stages must return it.
  for (Algorithm a : kAll) {
    Quadratic q;
    const Eigen::VectorXd c = q.c;
    const StageResult r = run(q.objective(), options_for(a, 12), c);
    SCOPED_TRACE(to_string(a));
    EXPECT_EQ(r.best_cost, 0.0);
    EXPECT_EQ(r.best_u, c);
  }
}

TEST(Search, AnExceptionOfTheObjectivePropagatesOutOfTheStage) {
  for (Algorithm a : kAll) {
    for (long fail_at : {1L, 6L}) {
      Quadratic q;
      Objective o = q.objective();
      long calls = 0;
      const auto cost = o.cost;
      const auto residuals = o.residuals;
      o.cost = [&](const Eigen::VectorXd& u) {
        if (++calls == fail_at) throw std::runtime_error("simulation diverged");
        return cost(u);
      };
      o.residuals = [&](const Eigen::VectorXd& u, Eigen::VectorXd& r) {
        if (++calls == fail_at) throw std::runtime_error("simulation diverged");
        residuals(u, r);
      };
      SCOPED_TRACE(std::string(to_string(a)) + " failing at " + std::to_string(fail_at));
      try {
        run(o, options_for(a, 200), Eigen::Vector3d(0.9, 0.1, 0.2));
        ADD_FAILURE() << "no exception";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "simulation diverged");
      }
      EXPECT_EQ(calls, fail_at);  // nothing was evaluated after the failure
    }
  }
}

TEST(Search, AnExceptionOfTheMonitorPropagatesToo) {
  Quadratic q;
  SearchMonitor m;
  m.on_evaluation = [](const Evaluation& e) {
    if (e.index == 4) throw InputError("checkpoint.json: cannot write");
  };
  EXPECT_THROW(run_stage(q.objective(), options_for(Algorithm::gn_crs2_lm, 100), Eigen::Vector3d(0.5, 0.5, 0.5), m),
               InputError);
}

TEST(Search, CeresWithoutResidualsIsAProgrammingError) {
  const Rastrigin f;
  try {
    run(f.objective(), options_for(Algorithm::ceres, 100), Eigen::Vector2d(0.5, 0.5));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {  // a programmer's error, not bad input
    EXPECT_NE(std::string(e.what()).find("ceres stage needs a least-squares objective"), std::string::npos);
  }
}

TEST(Search, TheWallClockBudgetEndsTheStage) {
  for (Algorithm a : {Algorithm::gn_crs2_lm, Algorithm::gn_mlsl_lds, Algorithm::ceres}) {
    Quadratic q;
    Objective o = q.objective();
    const auto residuals = o.residuals;
    const auto cost = o.cost;
    const auto nap = [] { std::this_thread::sleep_for(std::chrono::milliseconds(1)); };
    o.cost = [&](const Eigen::VectorXd& u) { nap(); return cost(u); };
    o.residuals = [&](const Eigen::VectorXd& u, Eigen::VectorXd& r) { nap(); residuals(u, r); };
    StageOptions opt = options_for(a, 2000);
    opt.max_seconds = 0.05;
    opt.ceres_max_iterations = 1000000;
    opt.xtol_rel = opt.ftol_rel = 0;  // only the clock can end it
    const StageResult r = run(o, opt, Eigen::Vector3d(0.9, 0.1, 0.2));
    SCOPED_TRACE(std::string(to_string(a)) + ": " + r.termination);
    EXPECT_GE(r.seconds, 0.05);
    EXPECT_LT(r.evaluations, 2000);  // 2000 naps would take 2 s
    EXPECT_FALSE(r.interrupted);
  }
}

TEST(Search, CeresDifferentiatesWithTheConfiguredRelativeStep) {
  Quadratic q;
  std::vector<Eigen::VectorXd> points;
  SearchMonitor m;
  m.on_evaluation = [&](const Evaluation& e) { points.push_back(e.u); };
  StageOptions o = options_for(Algorithm::ceres, 100);
  o.ceres_relative_step = 0.01;
  const Eigen::Vector3d start(0.5, 0.4, 0.8);
  run_stage(q.objective(), o, start, m);
  // the start, then its central differences, coordinate by coordinate. Ceres works on v = u + 1,
  // so the step is 0.01 |1 + start_j| in u (search.cpp: a step that does not vanish near u = 0)
  ASSERT_GE(points.size(), 7u);
  for (int j = 0; j < 3; ++j) {
    for (int side = 0; side < 2; ++side) {
      const Eigen::VectorXd d = points[1 + 2 * j + side] - start;
      EXPECT_NEAR(std::abs(d[j]), 0.01 * (1 + start[j]), 1e-12) << j;
      EXPECT_EQ(d.cwiseAbs().sum(), std::abs(d[j])) << j;
    }
  }
}

TEST(Search, PolishEndsWhereNoSmallStepImprovesAndSaysSo) {
  // On the multimodal bowl the polish stays in the start's basin, at a point where no +-step of
  // one coordinate improves: exactly the property its termination states.
  const Rastrigin f;
  const Objective o = f.objective();
  StageOptions opt = options_for(Algorithm::polish, 2000);
  opt.polish_step = 0.01;
  const StageResult r = run(o, opt, Eigen::Vector2d(0.2, 0.77));
  ASSERT_TRUE(r.local_minimum) << r.termination;
  EXPECT_NE(r.termination.find("local minimum"), std::string::npos);
  EXPECT_LT(r.evaluations, 2000);
  for (int i = 0; i < 2; ++i)
    for (double d : {-0.01, 0.01}) {
      Eigen::VectorXd v = r.best_u;
      v[i] = std::clamp(v[i] + d, 0.0, 1.0);
      EXPECT_GE(o.cost(v), r.best_cost) << i << " " << d;
    }
  EXPECT_GT(r.best_cost, 0.9);  // not the global minimum: local by design
}

TEST(Search, PolishTakesABetterCandidateAndPolishesOnFromIt) {
  // the objective's candidates (e.g. snapped exponents) lead it into the global basin
  const Rastrigin f;
  Objective o = f.objective();
  long offered = 0;
  o.candidates = [&](const Eigen::VectorXd& u) {
    ++offered;
    return std::vector<Eigen::VectorXd>{u, Eigen::VectorXd(Eigen::Vector2d(0.60, 0.40))};
  };
  const StageResult r = run(o, options_for(Algorithm::polish, 2000), Eigen::Vector2d(0.2, 0.77));
  EXPECT_TRUE(r.local_minimum);
  EXPECT_GE(offered, 2);  // asked again after moving to the candidate
  EXPECT_LE((r.best_u - f.c).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT(r.best_cost, 0.1);
}

TEST(Search, PolishWithoutBudgetToFinishDoesNotClaimAMinimum) {
  const Rastrigin f;
  const StageResult r = run(f.objective(), options_for(Algorithm::polish, 5), Eigen::Vector2d(0.2, 0.77));
  EXPECT_FALSE(r.local_minimum);
  EXPECT_EQ(r.evaluations, 5);
  EXPECT_EQ(r.termination, "maxeval reached");
}

TEST(Search, MlslRunsTheConfiguredLocalOptimiser) {
  const Rastrigin f;
  std::vector<Eigen::VectorXd> by_local[2];
  for (int i = 0; i < 2; ++i) {
    StageOptions o = options_for(Algorithm::gn_mlsl_lds, 300);
    o.local = i == 0 ? Algorithm::ln_bobyqa : Algorithm::ln_sbplx;
    SearchMonitor m;
    m.on_evaluation = [&](const Evaluation& e) { by_local[i].push_back(e.u); };
    run_stage(f.objective(), o, Eigen::Vector2d(0.2, 0.77), m);
  }
  EXPECT_FALSE(by_local[0] == by_local[1]);
}

// ---------------------------------------------------------------------------------------------------
// Determinism

struct Trajectory {
  StageResult result;
  std::vector<Eigen::VectorXd> points;
};

Trajectory trajectory(Algorithm a, std::uint64_t seed) {
  Quadratic q;
  Rastrigin f;
  const bool ls = a == Algorithm::ceres;
  Trajectory t;
  SearchMonitor m;
  m.on_evaluation = [&](const Evaluation& e) { t.points.push_back(e.u); };
  StageOptions o = options_for(a, 400, seed);
  t.result = ls ? run_stage(q.objective(), o, Eigen::Vector3d(0.9, 0.1, 0.2), m)
                : run_stage(f.objective(), o, Eigen::Vector2d(0.2, 0.77), m);
  return t;
}

TEST(Search, TheSameSeedGivesABitIdenticalStage) {
  for (Algorithm a : {Algorithm::gn_esch, Algorithm::gn_isres, Algorithm::gn_crs2_lm, Algorithm::gn_mlsl_lds,
                      Algorithm::ceres, Algorithm::pg_cmaes, Algorithm::pg_sade, Algorithm::pg_pso,
                      Algorithm::random, Algorithm::polish}) {
    SCOPED_TRACE(to_string(a));
    const Trajectory x = trajectory(a, 42);
    trajectory(a, 3);  // a run in between must not leak generator state into the next
    const Trajectory y = trajectory(a, 42);
    EXPECT_EQ(x.result.best_u, y.result.best_u);
    EXPECT_EQ(x.result.best_cost, y.result.best_cost);
    EXPECT_EQ(x.result.evaluations, y.result.evaluations);
    EXPECT_EQ(x.result.termination, y.result.termination);
    EXPECT_TRUE(x.points == y.points);
  }
}

TEST(Search, ADifferentSeedGivesADifferentTrajectory) {
  for (Algorithm a : {Algorithm::gn_esch, Algorithm::gn_isres, Algorithm::gn_crs2_lm, Algorithm::pg_cmaes,
                      Algorithm::pg_sade, Algorithm::pg_pso, Algorithm::random}) {
    SCOPED_TRACE(to_string(a));
    const Trajectory x = trajectory(a, 42);
    const Trajectory y = trajectory(a, 43);
    ASSERT_GE(x.points.size(), 2u);
    ASSERT_GE(y.points.size(), 2u);
    EXPECT_EQ(x.points[0], y.points[0]);  // both start at the start
    EXPECT_FALSE(x.points == y.points);
    EXPECT_NE(x.result.best_u, y.result.best_u);
  }
}

// ---------------------------------------------------------------------------------------------------
// Names, options, JSON

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Search, AlgorithmNamesConvertBothWays) {
  const std::vector<std::string> expected = {"gn_esch",  "gn_isres", "gn_crs2_lm", "gn_direct_l", "gn_mlsl_lds",
                                             "ln_bobyqa", "ln_sbplx", "ceres",      "pg_cmaes",    "pg_sade",
                                             "pg_pso",    "random",   "polish",     "ld_mma",      "ld_slsqp"};
  EXPECT_EQ(algorithm_names(), expected);
  for (const std::string& name : expected)
    EXPECT_EQ(to_string(algorithm_from_string(name, Where("f.json", "algorithm"))), name);
}

TEST(Search, AnUnknownAlgorithmMessageListsTheValidNames) {
  const std::string msg = message_of([] { algorithm_from_string("gn_cmaes", Where("f.json", "stages[1].algorithm")); });
  EXPECT_EQ(msg.rfind("f.json: stages[1].algorithm: unknown algorithm (valid: gn_esch, ", 0), 0u) << msg;
  EXPECT_NE(msg.find("(got \"gn_cmaes\")"), std::string::npos) << msg;
  for (const std::string& name : algorithm_names()) EXPECT_NE(msg.find(name), std::string::npos) << name;
}

TEST(Search, DefaultStageOptionsAreValid) { EXPECT_NO_THROW(StageOptions{}.validate(Where("f.json", "stage"))); }

TEST(Search, ValidationMessagesNameTheFieldAndValue) {
  struct Bad {
    std::function<void(StageOptions&)> spoil;
    std::string field;
  };
  const std::vector<Bad> cases = {
      {[](StageOptions& o) { o.max_evaluations = 0; }, "max_evaluations"},
      {[](StageOptions& o) { o.max_seconds = -1; }, "max_seconds"},
      {[](StageOptions& o) { o.population = -3; }, "population"},
      {[](StageOptions& o) { o.xtol_rel = -1e-3; }, "xtol_rel"},
      {[](StageOptions& o) { o.ftol_rel = std::nan(""); }, "ftol_rel"},
      {[](StageOptions& o) { o.ceres_max_iterations = 0; }, "ceres_max_iterations"},
      {[](StageOptions& o) { o.ceres_relative_step = 0.5; }, "ceres_relative_step"},
      {[](StageOptions& o) { o.polish_step = 0.3; }, "polish_step"},
      {[](StageOptions& o) { o.ceres_relative_step = 0; }, "ceres_relative_step"},
      {[](StageOptions& o) { o.local = Algorithm::gn_esch; }, "local"},
  };
  for (const Bad& b : cases) {
    StageOptions o;
    b.spoil(o);
    const std::string msg = message_of([&] { o.validate(Where("f.json", "stages[2]")); });
    EXPECT_EQ(msg.rfind("f.json: stages[2]." + b.field + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find("(got "), std::string::npos) << msg;
  }
}

TEST(Search, BadOptionsReachingRunStageAreADefectNotBadInput) {
  // job files and the CLI validate every stage, so run_stage's own check fails only on a caller's
  // bug: std::invalid_argument (a logic_error, exit code 3), never an InputError (exit code 2)
  const Rastrigin f;
  SearchMonitor m;
  StageOptions o = options_for(Algorithm::gn_esch, 0);
  EXPECT_THROW(run_stage(f.objective(), o, Eigen::Vector2d(0.2, 0.77), m), std::invalid_argument);
  o = options_for(Algorithm::gn_mlsl_lds, 10);
  o.local.reset();
  EXPECT_THROW(run_stage(f.objective(), o, Eigen::Vector2d(0.2, 0.77), m), std::invalid_argument);
}

TEST(Search, StageOptionsSurviveAJsonRoundTrip) {
  StageOptions o;
  o.algorithm = Algorithm::gn_mlsl_lds;
  o.local = Algorithm::ln_sbplx;
  o.max_evaluations = 1234;
  o.max_seconds = 2.5;
  o.seed = 18446744073709551557ULL;  // above 2^63: the whole unsigned range
  o.population = 17;
  o.xtol_rel = 3e-7;
  o.ftol_rel = 4e-11;
  o.ceres_max_iterations = 9;
  o.ceres_relative_step = 0.01;
  const nlohmann::json j = nlohmann::json::parse(to_json_fields(o).dump());  // through text, as in a file
  EXPECT_EQ(j.size(), 11u);
  const StageOptions b = read_config(j, Where("f.json", "stage"), StageOptions{});
  EXPECT_EQ(b.algorithm, o.algorithm);
  EXPECT_EQ(b.local, o.local);
  EXPECT_EQ(b.max_evaluations, o.max_evaluations);
  EXPECT_EQ(b.max_seconds, o.max_seconds);
  EXPECT_EQ(b.seed, o.seed);
  EXPECT_EQ(b.population, o.population);
  EXPECT_EQ(b.xtol_rel, o.xtol_rel);
  EXPECT_EQ(b.ftol_rel, o.ftol_rel);
  EXPECT_EQ(b.ceres_max_iterations, o.ceres_max_iterations);
  EXPECT_EQ(b.ceres_relative_step, o.ceres_relative_step);
  EXPECT_EQ(to_json_fields(b), j);
}

TEST(Search, StageOptionsFromJsonUseDefaultsAndRejectBadInput) {
  const StageOptions d = read_config(nlohmann::json{{"algorithm", "ceres"}}, Where("f.json", "s"), StageOptions{});
  EXPECT_EQ(d.algorithm, Algorithm::ceres);
  EXPECT_EQ(d.max_evaluations, StageOptions{}.max_evaluations);
  EXPECT_EQ(d.seed, StageOptions{}.seed);

  const auto msg = [](const char* text) {
    return message_of([&] { read_config(nlohmann::json::parse(text), Where("f.json", "stages[0]"), StageOptions{}); });
  };
  EXPECT_NE(msg(R"({"max_evaluations": 10})").find("stages[0].algorithm: is required"), std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "ln_bobyqa", "max_evals": 10})").find("stages[0].max_evals: unknown key"),
            std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "ln_bobyqa", "seed": -1})").find("stages[0].seed: must be a non-negative"),
            std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "ln_bobyqa", "seed": 1.5})").find("stages[0].seed"), std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "ln_bobyqa", "max_evaluations": 0})").find("stages[0].max_evaluations"),
            std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "ln_bobyqa", "population": 1e10})").find("stages[0].population"),
            std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "gn_mlsl_lds", "local": "ceres"})").find("stages[0].local"), std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "bobyqa"})").find("unknown algorithm (valid: "), std::string::npos);
  // MLSL always names its local optimiser (docs/TUNING.md); other stages may not name one
  EXPECT_NE(msg(R"({"algorithm": "gn_mlsl_lds"})").find("stages[0].local: is required"), std::string::npos);
  EXPECT_NE(msg(R"({"algorithm": "gn_esch", "local": "ln_bobyqa"})").find("stages[0].local: is only for gn_mlsl_lds"),
            std::string::npos);
  // the command line's bound on a budget holds in files too
  EXPECT_NE(msg(R"({"algorithm": "gn_esch", "max_evaluations": 1000000000000})")
                .find("stages[0].max_evaluations: must be in [1, 100000000]"),
            std::string::npos);
  EXPECT_NE(msg(R"([1, 2])").find("stages[0]"), std::string::npos);
}

}  // namespace
}  // namespace smctune

namespace smctune {
namespace {

/// Parts c_i(u) = w_i (u - a_i)^2 on [0, 1], their gradients, and the mean of the k largest.
Objective quadratic_parts(std::vector<double> a, std::vector<double> w, int k) {
  Objective o;
  o.dim = 1;
  o.parts_count = static_cast<int>(a.size());
  o.parts_counted = k;
  o.parts = [a, w, k](const Eigen::VectorXd& u, Eigen::VectorXd& c, Eigen::MatrixXd& G) {
    c.resize(static_cast<Eigen::Index>(a.size()));
    G.resize(static_cast<Eigen::Index>(a.size()), 1);
    for (std::size_t i = 0; i < a.size(); ++i) {
      c[static_cast<Eigen::Index>(i)] = w[i] * (u[0] - a[i]) * (u[0] - a[i]);
      G(static_cast<Eigen::Index>(i), 0) = 2 * w[i] * (u[0] - a[i]);
    }
    std::vector<double> sorted(c.data(), c.data() + c.size());
    std::sort(sorted.begin(), sorted.end(), std::greater<>());
    double sum = 0;
    for (int i = 0; i < k; ++i) sum += sorted[static_cast<std::size_t>(i)];
    return sum / k;
  };
  o.cost = [o](const Eigen::VectorXd& u) {
    Eigen::VectorXd c;
    Eigen::MatrixXd G;
    return o.parts(u, c, G);
  };
  return o;
}

}  // namespace

TEST(Search, GradientStagesFindTheMinimaxTheMeanAndTheCvarOfParts) {
  // c1 = (u - 0.2)^2, c2 = 2 (u - 0.8)^2, c3 = 0.5 (u - 0.9)^2, by hand:
  //   worst (k = 1): c1 = c2 at u = (0.2 + 0.8 sqrt2) / (1 + sqrt2), where c3 is below them;
  //   mean (k = 3): u = (0.2 + 1.6 + 0.45) / 3.5 = 0.642857...;
  //   CVaR of the 2 largest: c1 + c2 (c3 stays the smallest) at u = (0.2 + 1.6) / 3 = 0.6.
  const double r2 = std::sqrt(2.0);
  const double minimax = (0.2 + 0.8 * r2) / (1 + r2);
  for (const Algorithm a : {Algorithm::ld_mma, Algorithm::ld_slsqp})
    for (const auto& [k, u_star] : {std::pair{1, minimax}, std::pair{3, 2.25 / 3.5}, std::pair{2, 0.6}}) {
      const Objective o = quadratic_parts({0.2, 0.8, 0.9}, {1, 2, 0.5}, k);
      StageOptions opt;
      opt.algorithm = a;
      opt.max_evaluations = 200;
      opt.xtol_rel = 1e-10;
      opt.ftol_rel = 1e-14;
      SearchMonitor mon;
      const StageResult r = run_stage(o, opt, Eigen::VectorXd::Constant(1, 0.05), mon);
      EXPECT_NEAR(r.best_u[0], u_star, 1e-5) << to_string(a) << " k = " << k << ": " << r.termination;
      EXPECT_NEAR(r.best_cost, o.cost(Eigen::VectorXd::Constant(1, u_star)), 1e-9) << to_string(a) << " k = " << k;
    }
}

}  // namespace smctune
