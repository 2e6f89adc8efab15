// Pareto fronts: the multi-objective search on a problem with a known front (ZDT1), batch
// evaluation, and on the closed loop: determinism across thread counts, constraints, exact resume,
// the epsilon-constraint check, verify, and bad job files.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/pareto.hpp"
#include "smctune/verify.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

/// ZDT1 (Zitzler, Deb and Thiele 2000), 30 variables on [0,1]: f1 = x1, g = 1 + 9 mean(x2..x30),
/// f2 = g (1 - sqrt(f1 / g)). Pareto front f2 = 1 - sqrt(f1), f1 in [0, 1] (g = 1); its hypervolume
/// against (1.1, 1.1) is 0.1 + 2/3 + 0.11 = 0.876667.
std::vector<ParetoPoint> zdt1(const std::vector<Eigen::VectorXd>& us) {
  std::vector<ParetoPoint> out;
  for (const Eigen::VectorXd& u : us) {
    const double g = 1 + 9 * u.tail(u.size() - 1).mean();
    ParetoPoint p;
    p.x = u;
    p.objectives = {u[0], g * (1 - std::sqrt(u[0] / g))};
    p.feasible = true;
    out.push_back(p);
  }
  return out;
}

std::vector<Eigen::VectorXd> uniform_population(int n, int dim, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Eigen::VectorXd> us;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd u(dim);
    for (int d = 0; d < dim; ++d) u[d] = uniform01(rng);
    us.push_back(u);
  }
  return us;
}

/// A small closed-loop pareto job: two controllers, one short scenario (and a held-out one).
json small_job() {
  return json::parse(R"({
    "name": "small",
    "controllers": ["ctc", "smc-erl"],
    "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 0.5, "steady_after": 0.25}],
             "held_out": [{"experiment": "circle-nonuniform", "duration": 0.5, "steady_after": 0.25}]},
    "reference": {"tracking": 30, "chattering": 20000},
    "constraints": {"no_failure": true, "max_saturation_share": 0.2},
    "search": {"population": 16, "generations": 5, "seed": 3},
    "epsilon_check": {"levels": 1, "max_evaluations": 20},
    "threads": 1
  })");
}

json without_timings(json r) {
  r.erase("timings");
  r.erase("threads");
  r["job"].erase("threads");  // the thread count never changes a number
  return r;
}

/// Equal documents, or the first differences (JSON patch) in the failure message.
void expect_same(const json& a, const json& b, const char* what) {
  const json d = json::diff(a, b);
  std::string shown = d.dump();
  if (shown.size() > 600) shown = shown.substr(0, 600) + "...";
  EXPECT_TRUE(d.empty()) << what << ": " << shown;
}

}  // namespace

TEST(MoSearch, Nsga2ReachesNinetyNinePercentOfZdt1sHypervolume) {
  ParetoSearchOptions o;
  o.population = 100;
  o.generations = 250;
  o.seed = 1;
  bool interrupted = false;
  const MoState end = mo_search(30, 2, zdt1, o, 0, uniform_population(100, 30, 1), nullptr, {}, nullptr, interrupted);
  EXPECT_FALSE(interrupted);
  EXPECT_EQ(end.evaluations, 100 + 250 * 100);
  const double hv = hypervolume(end.archive, {1.1, 1.1});
  EXPECT_GE(hv, 0.99 * 0.876667) << hv;
  EXPECT_LE(hv, 0.876667 + 1e-9);  // cannot beat the true front
}

TEST(MoSearch, AContinuedSearchEqualsAnUninterruptedOne) {
  ParetoSearchOptions o;
  o.population = 20;
  o.generations = 12;
  bool interrupted = false;
  const std::vector<Eigen::VectorXd> first = uniform_population(20, 5, 2);
  const MoState whole = mo_search(5, 2, zdt1, o, 1, first, nullptr, {}, nullptr, interrupted);
  std::atomic<bool> stop{false};
  MoState at5;
  const MoState cut = mo_search(5, 2, zdt1, o, 1, first, nullptr,
                                [&](const MoState& s) {
                                  if (s.generation == 5) {
                                    at5 = s;
                                    stop = true;
                                  }
                                },
                                &stop, interrupted);
  ASSERT_TRUE(interrupted);
  EXPECT_EQ(cut.generation, 5);
  const MoState rest = mo_search(5, 2, zdt1, o, 1, first, &at5, {}, nullptr, interrupted);
  EXPECT_FALSE(interrupted);
  EXPECT_EQ(rest.population_u, whole.population_u);
  EXPECT_EQ(rest.population_f, whole.population_f);
  EXPECT_EQ(rest.evaluations, whole.evaluations);
  ASSERT_EQ(rest.archive.size(), whole.archive.size());
  for (std::size_t i = 0; i < whole.archive.size(); ++i) EXPECT_EQ(rest.archive[i].objectives, whole.archive[i].objectives);
}

TEST(Pareto, ABatchEvaluatesEachCandidateAsAloneForAnyThreadCount) {
  const ParetoJob job = pareto_job_from_json(small_job(), "small.json");
  std::vector<Gains> gains;
  for (const GainsSpace& s : job.spaces) {
    Eigen::VectorXd u = Eigen::VectorXd::Constant(s.size(), 0.3);
    gains.push_back(s.apply(s.space().from_unit(u)));
    gains.push_back(s.base());
  }
  const ScenarioSet one(job.scenarios, CostWeights{}, Aggregation::mean, "t", 1);
  const ScenarioSet two(job.scenarios, CostWeights{}, Aggregation::mean, "t", 2);
  const std::vector<CostBreakdown> a = one.evaluate(gains), b = two.evaluate(gains);
  for (std::size_t i = 0; i < gains.size(); ++i) {
    EXPECT_EQ(to_json(a[i]), to_json(b[i])) << i;
    EXPECT_EQ(to_json(a[i]), to_json(one.evaluate(gains[i]))) << i;
  }
}

class ParetoRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    job_ = new ParetoJob(pareto_job_from_json(small_job(), "small.json"));
    ParetoHooks hooks;
    result_ = new json(json::parse(to_json_fields(run_pareto(*job_, {}, hooks)).dump()));
  }
  static void TearDownTestSuite() {
    delete job_;
    delete result_;
  }
  static ParetoJob* job_;
  static json* result_;
};
ParetoJob* ParetoRun::job_ = nullptr;
json* ParetoRun::result_ = nullptr;

TEST_F(ParetoRun, FrontsHoldOnlyFeasibleMutuallyNonDominatedPoints) {
  const json& r = *result_;
  ASSERT_EQ(r.at("controllers").size(), 2u);
  for (const json& c : r.at("controllers")) {
    const json& front = c.at("front");
    ASSERT_FALSE(front.empty()) << c.at("controller");
    for (const json& p : front) {
      EXPECT_TRUE(p.at("feasible").get<bool>());
      for (const json& run : p.at("scenarios")) {
        EXPECT_EQ(run.at("status"), "completed");
        EXPECT_LE(run.at("metrics").at("saturation_time").at("any").get<double>() / 0.5, 0.2 + 1e-12);
      }
      for (const json& q : front)
        EXPECT_FALSE(dominates({q.at("objectives").at("tracking"), q.at("objectives").at("chattering")},
                               {p.at("objectives").at("tracking"), p.at("objectives").at("chattering")}));
    }
    EXPECT_TRUE(c.at("paper").contains("objectives"));
    EXPECT_GT(c.at("hypervolume").get<double>(), 0);
  }
  EXPECT_TRUE(r.at("dominance").at("ctc").contains("smc-erl"));
}

TEST_F(ParetoRun, IsBitIdenticalForTwoThreadsAndAResumedRun) {
  ParetoJob two = *job_;
  two.threads = 2;
  ParetoHooks plain;
  expect_same(without_timings(to_json_fields(run_pareto(two, {}, plain))), without_timings(*result_), "two threads");
  // stopped after generation 3 of the second controller, then resumed from its checkpoint
  std::atomic<bool> stop{false};
  std::optional<ParetoCheckpoint> last;
  ParetoHooks cut;
  cut.stop = &stop;
  cut.on_generation = [&](const ParetoProgress& p) {
    if (p.controller == 1 && p.generation == 3) stop = true;
  };
  cut.on_checkpoint = [&](const ParetoCheckpoint& c) { last = c; };
  const json partial = to_json_fields(run_pareto(*job_, {}, cut));
  EXPECT_TRUE(partial.at("interrupted").get<bool>());
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->finished.size(), 1u);
  EXPECT_EQ(last->generation, 3);
  ParetoHooks again;
  again.resume = pareto_checkpoint_from_json(to_json(*last), "checkpoint");
  expect_same(without_timings(to_json_fields(run_pareto(*job_, {}, again))), without_timings(*result_), "resumed");
}

TEST_F(ParetoRun, VerifyReproducesItAndCatchesTampering) {
  json r = *result_;
  r["provenance"] = json::object();
  EXPECT_TRUE(verify_pareto_result(r, "p.json", 1e-9, 2).mismatches.empty());
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["controllers"][0]["front"][0]["objectives"]["tracking"] = 0.1; }, "front[0].objectives.tracking"},
      {[](json& d) { d["controllers"][1]["hypervolume"] = 1.0; }, "controllers[1].hypervolume"},
      {[](json& d) { d["dominance"]["ctc"]["smc-erl"] = 0.5; }, "dominance.ctc.smc-erl"},
      {[](json& d) { d["controllers"][0]["front"].push_back(d["controllers"][0]["paper"]); }, "controllers[0].front"},
      {[](json& d) { d["controllers"][0]["front"].erase(0); }, "hypervolume"},
      // the epsilon levels are derived from the front again, not taken from the file
      {[](json& d) {
         json& e = d["controllers"][0]["epsilon"][0];
         e["eps"] = e["eps"].get<double>() * 1.5;
       },
       "controllers[0].epsilon[0].eps: recorded"},
      {[](json& d) { d["controllers"][0]["epsilon"] = json::array(); },
       "controllers[0].epsilon: recorded 0 levels, the job and the front give 1"},
  };
  for (const auto& [edit, where] : cases) {
    json t = r;
    edit(t);
    std::string all;
    for (const std::string& m : verify_pareto_result(t, "p.json", 1e-9, 2).mismatches) all += m + "\n";
    EXPECT_NE(all.find(where), std::string::npos) << where << " -> " << all;
  }
}

TEST(Pareto, TheEpsilonConstraintOptimaLieOnTheEvolutionaryFrontWithinTheStatedMargin) {
  // docs/PARETO.md: on a small job the COBYLA optimum under chattering <= eps tracks at most 5 %
  // better than the front does at the same chattering
  json doc = small_job();
  doc["controllers"] = {"ctc"};
  doc["search"] = {{"population", 40}, {"generations", 30}, {"seed", 1}};
  doc["epsilon_check"] = {{"levels", 3}, {"max_evaluations", 60}};
  ParetoHooks hooks;
  const json r = to_json_fields(run_pareto(pareto_job_from_json(doc, "eps.json"), {}, hooks));
  const json& eps = r.at("controllers")[0].at("epsilon");
  ASSERT_EQ(eps.size(), 3u);
  for (const json& e : eps) {
    ASSERT_TRUE(e.at("found").get<bool>()) << e.dump();
    EXPECT_LE(e.at("point").at("objectives").at("chattering").get<double>(), e.at("eps").get<double>());
    EXPECT_LE(e.at("improvement").get<double>(), 0.05) << e.dump();
  }
}

TEST(ParetoJobFile, RejectionsNameTheField) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["controllers"] = json::array(); }, "controllers: must list 1 to 3"},
      {[](json& d) { d["controllers"] = {"ctc", "ctc"}; }, "controllers[1]: is listed twice"},
      {[](json& d) { d["controllers"] = {"pid"}; }, "controllers[0]: unknown controller"},
      {[](json& d) { d["spaces"] = {{"smc-ierl", json::object()}}; }, "spaces.smc-ierl: is not one of the job's controllers"},
      {[](json& d) { d["objectives"] = {"tracking"}; }, "objectives: must list 2 or 3"},
      {[](json& d) { d["objectives"] = {"tracking", "speed"}; }, "objectives[1]: must be \"tracking\", \"chattering\" or \"effort\""},
      {[](json& d) { d["reference"]["effort"] = 3; }, "reference.effort: is not one of the job's objectives"},
      {[](json& d) { d["reference"]["tracking"] = -1; }, "reference.tracking: must be in"},
      {[](json& d) { d["constraints"]["max_saturation_share"] = 2; }, "constraints.max_saturation_share"},
      {[](json& d) { d["search"]["population"] = 18; }, "search.population: must be a multiple of 4"},
      {[](json& d) { d["search"]["algorithm"] = "nspso"; }, "search.algorithm"},
      {[](json& d) { d["cost"]["weights"] = json::object(); }, "cost.weights: unknown key"},
      {[](json& d) { d["name"] = "../x"; }, "name: must be 1-100 characters"},
      {[](json& d) { d["epsilon_check"]["levels"] = 50; }, "epsilon_check.levels"},
  };
  for (const auto& [edit, field] : cases) {
    json doc = small_job();
    edit(doc);
    std::string msg;
    try {
      pareto_job_from_json(doc, "job.json");
    } catch (const InputError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find("job.json: " + std::string(field)), std::string::npos) << field << " -> " << msg;
  }
}
