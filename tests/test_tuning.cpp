// Tuning on the real problem, kept short: gains spaces, the scenario cost (determinism across thread
// counts, least-squares form, penalties), a short job that must improve on the paper gains,
// interruption and resumption, and the rejection of bad job files.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <cmath>
#include <functional>
#include <optional>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/json_io.hpp"
#include "smctune/pareto.hpp"
#include "smctune/tuning.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

/// A job on 1 s horizons of two experiments (one disturbed) with a small global + Ceres pipeline.
json short_job() {
  return json::parse(R"({
    "name": "short",
    "controller": "smc-ierl",
    "space": {"tune": ["mu1", "mu2", "m_over_p", "K1", "K2", "Delta"]},
    "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 1.0, "steady_after": 0.5},
                           {"experiment": "circle-disturbed", "duration": 0.5, "steady_after": 0.25,
                            "plant": {"params": "paper", "armature": 0.1}}],
             "held_out": [{"experiment": "circle-nonuniform", "duration": 0.5, "steady_after": 0.25}]},
    "pipeline": [{"algorithm": "gn_esch", "max_evaluations": 24, "seed": 3},
                 {"algorithm": "ceres", "max_evaluations": 24, "ceres_max_iterations": 2}],
    "threads": 1,
    "checkpoint_every": 5
  })");
}

JobConfig job(const json& doc) { return job_from_json(doc, "job.json"); }

std::string job_error(const std::function<void(json&)>& edit) {
  json doc = short_job();
  edit(doc);
  try {
    job(doc);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.what();
  }
  return "";
}

}  // namespace

TEST(GainsSpace, AppliesAndExtractsTheTunedGainsOnly) {
  const GainsSpace s = default_gains_space(smc_ierl_law(), {"K1"});
  EXPECT_EQ(s.size(), 7 - 1 + 6);  // 7 gains without eps and alpha/beta (Delta carries h), K1 expanded to 6
  Eigen::VectorXd x = s.extract(paper_gains(smc_ierl_law()));
  x[s.space().index_of("K1[3]")] = 42;
  x[s.space().index_of("m_over_p")] = 1.7;
  const Gains g = s.apply(x);
  EXPECT_EQ(g.vec("K1")[3], 42);
  EXPECT_EQ(g.vec("K1")[2], 20);
  EXPECT_EQ(g.scalar("m_over_p"), 1.7);
  EXPECT_EQ(g.scalar("eps"), 1e-3);  // not tuned: the base value
  EXPECT_EQ(s.extract(g), x);
  EXPECT_LT((s.space().from_unit(s.space().to_unit(x)) - x).norm(), 1e-12);
}

TEST(GainsSpace, OddRatiosAreTheNearestInsideTheGainsDomain) {
  const double inf = INFINITY;
  EXPECT_EQ(nearest_odd_ratio(1.4, 1, inf).numerator, 7);
  EXPECT_EQ(nearest_odd_ratio(1.4, 1, inf).denominator, 5);
  EXPECT_EQ(nearest_odd_ratio(5.0 / 7.0, 0, 1).numerator, 5);
  EXPECT_EQ(nearest_odd_ratio(5.0 / 7.0, 0, 1).denominator, 7);
  EXPECT_GT(nearest_odd_ratio(1.0001, 1, inf).value(), 1.0);
  EXPECT_LT(nearest_odd_ratio(0.9999, 0, 1).value(), 1.0);
  const OddRatio r = nearest_odd_ratio(2.2, 1, inf, 7);
  EXPECT_TRUE(r.numerator % 2 == 1 && r.denominator % 2 == 1 && r.numerator <= 7);
  EXPECT_LT(nearest_odd_ratio(2.5, 1, 2).value(), 2.0);  // NFTSMC's p/q stays in (1, 2)
  EXPECT_EQ(odd_ratios(1, 2, 5).size(), 1u);             // 5/3 alone (3/1, 5/1 lie above 2)
}

TEST(Cost, IsBitIdenticalForOneAndTwoThreads) {
  const JobConfig j = job(short_job());
  const ScenarioSet one(j.cost.scenarios, j.cost.weights, j.cost.aggregation, "t", 1);
  const ScenarioSet two(j.cost.scenarios, j.cost.weights, j.cost.aggregation, "t", 2);
  const Gains g = paper_gains(smc_ierl_law());
  EXPECT_EQ(to_json(one.evaluate(g)), to_json(two.evaluate(g)));
}

TEST(Cost, ResidualsSquareUpToTheMeanCost) {
  const JobConfig j = job(short_job());
  const ScenarioSet set(j.cost.scenarios, j.cost.weights, Aggregation::mean, "t", 1);
  const CostBreakdown c = set.evaluate(paper_gains(smc_ierl_law()));
  Eigen::VectorXd r;
  set.residuals(c, r);
  EXPECT_EQ(r.size(), set.residual_count());
  EXPECT_NEAR(r.squaredNorm(), c.total, 1e-12 * c.total);
  EXPECT_NEAR(c.total, c.tracking + c.chattering + c.effort + c.saturation + c.failure, 1e-12);
}

TEST(Cost, DivergenceIsPenalisedMoreTheEarlierItHappens) {
  // paper gains lose joint 6 under the disturbance (docs/REPRODUCTION.md): penalty in [w, 2w]
  ScenarioSpec s;
  s.experiment = "circle-disturbed";
  s.duration = 1.0;
  s.steady_after = 0.5;
  CostWeights w;
  const ScenarioSet set({s}, w, Aggregation::mean, "t", 1);
  const CostBreakdown c = set.evaluate(paper_gains(smc_ierl_law()));
  ASSERT_EQ(c.scenarios[0].status, RunStatus::failed);
  EXPECT_GT(c.failure, w.failure);
  EXPECT_LE(c.failure, 2 * w.failure);
  Gains weaker = paper_gains(smc_ierl_law());
  weaker.set("K1", 2.0);  // diverges no later
  const CostBreakdown d = set.evaluate(weaker);
  ASSERT_EQ(d.scenarios[0].status, RunStatus::failed);
  EXPECT_EQ(d.scenarios[0].t_end <= c.scenarios[0].t_end, d.failure >= c.failure);
}

TEST(Cost, AbsurdGainsEndTheRunAsDivergedInsteadOfCrashing) {
  // the torque overflows to infinity: the run is flagged and the cost stays finite; nothing may
  // escape the OpenMP loop
  const JobConfig j = job(short_job());
  const ScenarioSet set(j.cost.scenarios, j.cost.weights, j.cost.aggregation, "t", 2);
  Gains g = paper_gains(smc_ierl_law());
  g.set("K1", 1.7e308);
  g.set("K2", 1.7e308);
  const CostBreakdown c = set.evaluate(g);
  EXPECT_EQ(c.scenarios[0].status, RunStatus::failed);
  EXPECT_TRUE(std::isfinite(c.total));
  EXPECT_GE(c.failure, j.cost.weights.failure);
}

TEST(Cost, WorstCaseAggregationTakesTheLargestScenario) {
  const JobConfig j = job(short_job());
  const ScenarioSet mean(j.cost.scenarios, j.cost.weights, Aggregation::mean, "t", 1);
  const ScenarioSet worst(j.cost.scenarios, j.cost.weights, Aggregation::worst, "t", 1);
  const Gains g = paper_gains(smc_ierl_law());
  const CostBreakdown a = mean.evaluate(g), b = worst.evaluate(g);
  EXPECT_EQ(b.total, std::max(a.scenarios[0].total, a.scenarios[1].total));
  EXPECT_GE(b.total, a.total);
}

TEST(Cost, AScenarioMayReplaceTheInitialErrorAndItIsRecorded) {
  const CostSpec spec = cost_spec_from_json(json::parse(R"({"scenarios": [
      {"experiment": "circle-uniform", "duration": 0.2, "steady_after": 0.1,
       "initial_error": [0.1, 0, 0, 0, 0, -0.1]}]})"), Where("job.json", "cost"));
  ASSERT_TRUE(spec.scenarios[0].initial_error.has_value());
  EXPECT_EQ((*spec.scenarios[0].initial_error)[5], -0.1);
  const json written = to_json(spec).at("scenarios").at(0);
  EXPECT_EQ(written.at("initial_error"), json::parse("[0.1, 0, 0, 0, 0, -0.1]"));
  EXPECT_EQ(written.at("duration"), 0.2);
  EXPECT_TRUE(written.at("experiment").is_object()) << "recorded inline";
  try {
    cost_spec_from_json(json::parse(R"({"scenarios": [{"experiment": "circle-uniform",
        "initial_error": [0, 4, 0, 0, 0, 0]}]})"), Where("job.json", "cost"));
    FAIL() << "accepted an initial error beyond pi";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("job.json: cost.scenarios[0].initial_error[1]: must be in [-3.14159", 0), 0u)
        << e.what();
  }
}

TEST(Cost, ScenarioPlantOverridesTakeAnyShippedParameterSetByName) {
  // a job's scenario names a plant by its file name in data/robots/, like --params and experiment
  // files: the UR10 controller's circle run on a UR10e plant (same reach, other masses)
  const CostSpec spec = cost_spec_from_json(json::parse(R"({"scenarios": [
      {"experiment": "circle-uniform-ur10", "duration": 0.5, "steady_after": 0.25,
       "plant": {"params": "ur10e"}}]})"), Where("job.json", "cost"));
  ASSERT_EQ(spec.scenarios.size(), 1u);
  ASSERT_TRUE(spec.scenarios[0].plant.has_value());
  EXPECT_EQ(spec.scenarios[0].plant->params, "ur10e");
  const ScenarioSet set(spec.scenarios, spec.weights, spec.aggregation, "job.json", 1);
  const CostBreakdown c = set.evaluate(paper_gains(smc_ierl_law()));
  EXPECT_EQ(c.scenarios[0].label, "circle-uniform-ur10/T=0.5s/plant=ur10e");
  EXPECT_EQ(c.scenarios[0].status, RunStatus::completed) << c.scenarios[0].reason;
  EXPECT_TRUE(std::isfinite(c.total));
  // an unknown name is one line naming the job, the scenario's field and the shipped sets, when
  // the job file is read (files are resolved where they are parsed)
  try {
    cost_spec_from_json(json::parse(R"({"scenarios": [{"experiment": "circle-uniform-ur10",
        "duration": 0.5, "steady_after": 0.25, "plant": {"params": "ur11"}}]})"), Where("job.json", "cost"));
    FAIL() << "accepted an unknown parameter set";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("job.json"), std::string::npos) << m;
    EXPECT_NE(m.find("cost.scenarios[0].plant.params"), std::string::npos) << m;
    EXPECT_NE(m.find("unknown parameter set \"ur11\""), std::string::npos) << m;
    EXPECT_NE(m.find("ur10e"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(Tuning, ShortJobStrictlyLowersTheCostOfThePaperGainsAndGeneralises) {
  JobConfig j = job(short_job());
  JobHooks hooks;
  const JobOutcome o = run_job(j, hooks);
  EXPECT_FALSE(o.interrupted);
  EXPECT_LT(o.after.total, o.before.total);
  EXPECT_EQ(o.evaluations, 48);
  ASSERT_FALSE(o.held_out_after.scenarios.empty());
  EXPECT_TRUE(std::isfinite(o.held_out_after.total));
  const json r = result_json(j, o, 1);
  // the result file's gains load back as the tuned gains
  EXPECT_EQ(to_json(gains_from_json(r.at("tuned"), "result")), to_json(o.tuned));
  EXPECT_TRUE(r.at("provenance").at("libraries").contains("nlopt"));
  EXPECT_TRUE(r.contains("snapped"));
}

// Found by the Panda's real-loop jobs: a held-out scenario whose plant override was a DH set under
// a URDF arm's experiment failed after the whole tuning, and its message named the controller's
// model. The held-out set is now built first, and the message names the plant.
TEST(Tuning, ABadHeldOutScenarioFailsBeforeAnyEvaluationNamingThePlant) {
  json doc = short_job();
  doc["cost"]["held_out"] = json::parse(R"([{"experiment": "panda-circle-uniform", "duration": 0.5,
                                               "steady_after": 0.25, "plant": {"params": "paper"}}])");
  const JobConfig j = job(doc);
  int evaluations = 0;
  JobHooks hooks;
  hooks.on_evaluation = [&](const Evaluation&, const Eigen::VectorXd&) { ++evaluations; };
  std::string msg;
  try {
    run_job(j, hooks);
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_EQ(evaluations, 0);
  EXPECT_NE(msg.find("job.json (held out): scenario 0 (panda-circle-uniform/T=0.5s/plant=paper): plant.params: must be a "
                     "URDF arm, as the experiment's controller model is (got \"paper\")"),
            std::string::npos)
      << msg;
}

TEST(Tuning, WholeJobIsBitIdenticalForOneAndTwoThreads) {
  json doc = short_job();
  doc["pipeline"][0]["max_evaluations"] = 12;
  doc["pipeline"][1]["max_evaluations"] = 12;
  JobConfig a = job(doc), b = job(doc);
  a.threads = 1;
  b.threads = 2;
  JobHooks ha, hb;
  const JobOutcome oa = run_job(a, ha), ob = run_job(b, hb);
  EXPECT_EQ(oa.best_x, ob.best_x);
  EXPECT_EQ(to_json(oa.after), to_json(ob.after));
  ASSERT_EQ(oa.stages.size(), ob.stages.size());
  for (std::size_t i = 0; i < oa.stages.size(); ++i) {
    json x = to_json_fields(oa.stages[i]), y = to_json_fields(ob.stages[i]);
    x.erase("seconds");  // wall time is the one thing allowed to differ
    y.erase("seconds");
    EXPECT_EQ(x, y);
  }
}

TEST(Tuning, StopFlagEndsTheJobWithTheBestSoFarAndAResumeContinues) {
  json doc = short_job();
  const JobConfig j = job(doc);
  std::atomic<bool> stop{false};
  std::optional<Checkpoint> last;
  JobHooks hooks;
  hooks.stop = &stop;
  hooks.on_evaluation = [&](const Evaluation& e, const Eigen::VectorXd&) {
    if (e.index == 11) stop = true;  // like SIGINT after 11 evaluations
  };
  hooks.on_checkpoint = [&](const Checkpoint& c) { last = c; };
  const JobOutcome cut = run_job(j, hooks);
  EXPECT_TRUE(cut.interrupted);
  EXPECT_EQ(cut.evaluations, 11);
  EXPECT_LE(cut.after.total, cut.before.total);  // best so far, never worse than the start
  const json r = result_json(j, cut, 1);
  EXPECT_TRUE(r.at("interrupted").get<bool>());
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->evaluations, 11);  // written at the interruption, not only every 5

  JobHooks again;
  again.resume = checkpoint_from_json(to_json(*last), "checkpoint");
  long first_index = 0;
  again.on_evaluation = [&](const Evaluation& e, const Eigen::VectorXd&) {
    if (!first_index) first_index = e.index;
  };
  const JobOutcome resumed = run_job(j, again);
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_EQ(first_index, 12) << "evaluation numbering continues";
  EXPECT_EQ(resumed.evaluations, 48);
  EXPECT_LE(resumed.after.total, last->best_cost);
  // the stages count every session's evaluations, so they add up to the job's
  long staged = 0;
  for (const StageRecord& s : resumed.stages) staged += s.evaluations;
  EXPECT_EQ(staged, resumed.evaluations);
  EXPECT_EQ(resumed.stages.size(), 2u);
}

TEST(Tuning, APolishedJobEndsWhereNoStepAndNoSnappedExponentPairImproves) {
  // docs/TUNING.md: the default pipelines end with a polish; its end is a local minimum for single
  // steps of polish_step in unit coordinates and for the snapped exponent pairs, checked here by
  // evaluating those moves again (improving_move), not by trusting the stage.
  json doc = short_job();
  doc["space"] = {{"tune", {"mu1", "mu2", "m_over_p", "k_over_l", "K1", "Delta"}}};
  doc["pipeline"] = json::array({{{"algorithm", "gn_esch"}, {"max_evaluations", 20}, {"seed", 5}},
                                 {{"algorithm", "polish"}, {"max_evaluations", 600}}});
  const JobConfig j = job(doc);
  JobHooks hooks;
  const JobOutcome o = run_job(j, hooks);
  ASSERT_TRUE(o.stages.back().local_minimum) << to_json_fields(o.stages.back()).dump();
  const ScenarioSet set(j.cost.scenarios, j.cost.weights, j.cost.aggregation, "t", 2);
  EXPECT_EQ(improving_move(j, set, o.best_x, 0.01, 0.0), "");
  ASSERT_TRUE(o.snapped_cost.has_value());
  EXPECT_GE(o.snapped_cost->total, o.after.total);  // the nearest odd ratios are no better
}

TEST(JobFile, RejectionsNameTheField) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["pipeline"][0]["algorithm"] = "gn_magic"; }, "gn_esch, gn_isres"},
      {[](json& d) { d["pipeline"][0]["algorithm"] = "gn_magic"; }, "pipeline[0].algorithm"},
      {[](json& d) { d["pipeline"][1]["max_evaluations"] = 0; }, "pipeline[1].max_evaluations"},
      {[](json& d) { d["space"]["bounds"] = {{"K1", {{"lower", 50}, {"upper", 5}}}}; }, "lower"},
      {[](json& d) { d["space"]["bounds"] = {{"K1", {{"lower", 0}}}}; }, "lower"},
      {[](json& d) { d["space"]["tune"] = {"mu3"}; }, "space.tune[0]"},
      {[](json& d) { d["pipline"] = json::array(); }, "pipline"},
      {[](json& d) { d["cost"]["weights"]["tracking"] = -1; }, "cost.weights.tracking"},
      {[](json& d) { d["cost"]["scenarios"] = json::array(); }, "cost.scenarios"},
      {[](json& d) { d["cost"]["scenarios"][0]["experiment"] = "helix"; }, "helix"},
      {[](json& d) { d["cost"]["aggregation"] = "median"; }, "cost.aggregation"},
      {[](json& d) { d["threads"] = -2; }, "threads"},
      {[](json& d) { d["snap_max_odd"] = 2147483647; }, "snap_max_odd"},
      {[](json& d) { d["space"]["bounds"] = {{"K1", {{"lower", 1}, {"upper", 1.5}}}}; }, "start value of K1"},
      {[](json& d) { d["cost"]["aggregation"] = "worst"; }, "pipeline[1].algorithm"},
      {[](json& d) { d["controller"] = "pid"; }, "controller"},
      // bounds are checked whether or not the gain is tuned (k_over_l is not)
      {[](json& d) { d["space"]["bounds"] = {{"k_over_l", {{"lower", 5}, {"upper", 1}}}}; },
       "job.json: space.bounds.k_over_l.lower: must be below upper (1) (got 5)"},
      {[](json& d) { d["space"]["bounds"] = {{"k_over_l", {{"lower", 0}, {"scale", "log"}}}}; },
       "space.bounds.k_over_l.lower: must be > 0 on a log scale"},
      // a seed study has 1 to 100 seeds (docs/TUNING.md)
      {[](json& d) {
         d["seeds"] = json::array();
         for (int s = 1; s <= 101; ++s) d["seeds"].push_back(s);
       },
       "job.json: seeds: must list 1 to 100 seeds (got [1,2,3"},
  };
  for (const auto& [edit, field] : cases) {
    std::string msg = job_error(edit);
    if (msg.empty()) {  // some errors surface when the scenarios are prepared
      json doc = short_job();
      edit(doc);
      try {
        const JobConfig j = job(doc);
        ScenarioSet(j.cost.scenarios, j.cost.weights, j.cost.aggregation, "job.json", 1);
      } catch (const InputError& e) {
        msg = e.what();
      }
    }
    EXPECT_NE(msg.find(field), std::string::npos) << field << " -> " << msg;
    EXPECT_NE(msg.find("job.json"), std::string::npos) << field << " -> " << msg;
  }
}

TEST(JobFile, EveryShippedJobLoadsAndTheComparisonJobsDifferOnlyInTheLaw) {
  // every file of data/jobs/ is a valid optimise or pareto job
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(data_dir() + "/jobs")) {
    const std::string path = e.path().string();
    SCOPED_TRACE(path);
    const json doc = read_json_file(path);
    if (doc.contains("controllers"))
      EXPECT_NO_THROW(pareto_job_from_json(doc, path));
    else
      EXPECT_NO_THROW(job_from_json(doc, path));
    ++count;
  }
  EXPECT_GE(count, 8);
  // docs/TUNING.md compares the laws under one budget: the same scenarios, held-out set, weights,
  // pipeline and seeds (>= 5) for each, the paper's (or the law's default) gains as the start
  const JobConfig base = job_from_json(read_json_file(data_dir() + "/jobs/default.json"), "default");
  EXPECT_GE(base.seeds.size(), 5u);
  const auto common = [](const JobConfig& j) {
    json d = to_json(j);
    for (const char* k : {"name", "controller", "space", "start"}) d.erase(k);
    return d;
  };
  for (const char* name : {"ctc", "smc-erl", "stsmc", "nftsmc"}) {
    SCOPED_TRACE(name);
    const JobConfig j = job_from_json(read_json_file(data_dir() + "/jobs/" + name + ".json"), name);
    EXPECT_EQ(common(j), common(base));
    EXPECT_NE(to_json(j).at("controller"), to_json(base).at("controller"));
  }
}
