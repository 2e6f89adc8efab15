// Sampled scenario sets: deterministic expansion (independent of the count, of other fields and of
// the thread count), draws inside their ranges, a recorded block that expands the same again, and
// one-line errors for bad blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/json_io.hpp"
#include "smctune/fields.hpp"
#include "smctune/model.hpp"
#include "smctune/sample.hpp"
#include "smctune/robustness.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

json block() {
  return json::parse(R"({
    "count": 16, "seed": 5, "experiment": "circle-disturbed", "duration": 0.3, "steady_after": 0.1,
    "mass_scale": {"distribution": "uniform", "min": 0.8, "max": 1.2},
    "payload_mass": {"distribution": "normal", "mean": 0.5, "sd": 0.4, "min": 0, "max": 1},
    "payload_com": {"distribution": "uniform", "min": -0.05, "max": 0.05},
    "armature": {"distribution": "uniform", "min": 0, "max": 0.1},
    "viscous_friction": {"distribution": "uniform", "min": 0, "max": 0.5},
    "coulomb_friction": [0, 0, 0, 0, 0, {"distribution": "uniform", "min": 0, "max": 0.2}],
    "initial_error": {"distribution": "normal", "mean": 0, "sd": 0.03},
    "disturbance_seeds": true, "noise_seeds": true
  })");
}

/// A scenario list as a file's "scenarios" reads it.
std::vector<ScenarioSpec> read_list(const json& list, const std::string& file) {
  std::vector<ScenarioSpec> out;
  read_value(list, Where(file) / "scenarios", scenario_list(out));
  return out;
}

std::vector<ScenarioSpec> expand(const json& b) { return read_list(json::array({json{{"sample", b}}}), "set.json"); }

std::string error_of(const std::function<void(json&)>& edit) {
  json b = block();
  edit(b);
  try {
    expand(b);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Sample, ExpandsToCountScenariosWithDrawsInTheirRanges) {
  const std::vector<ScenarioSpec> s = expand(block());
  ASSERT_EQ(s.size(), 16u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_TRUE(s[i].plant && s[i].plant->payload && s[i].plant->armature && s[i].plant->friction);
    EXPECT_EQ(s[i].sample_index, i);
    EXPECT_EQ(s[i].label(), "circle-disturbed/sample=" + std::to_string(i) + "@5");
    EXPECT_GE(s[i].plant->mass_scale, 0.8);
    EXPECT_LT(s[i].plant->mass_scale, 1.2);
    EXPECT_GE(s[i].plant->payload->mass, 0.0);
    EXPECT_LE(s[i].plant->payload->mass, 1.0);
    EXPECT_LE(s[i].plant->payload->com.cwiseAbs().maxCoeff(), 0.05);
    EXPECT_LE(s[i].plant->armature->maxCoeff(), 0.1);
    EXPECT_EQ(s[i].plant->friction->coulomb[0], 0.0);
    EXPECT_LE(s[i].plant->friction->coulomb[5], 0.2);
    ASSERT_TRUE(s[i].initial_error && s[i].disturbance_seed && s[i].noise_seed);
    EXPECT_LE(s[i].initial_error->cwiseAbs().maxCoeff(), kPi);
    EXPECT_EQ(*s[i].duration, 0.3);
  }
  // the draws differ between samples and between the components of one sample
  EXPECT_NE(s[0].plant->mass_scale, s[1].plant->mass_scale);
  EXPECT_NE((*s[0].plant->armature)[0], (*s[0].plant->armature)[1]);
  EXPECT_NE(*s[0].disturbance_seed, *s[1].disturbance_seed);
}

TEST(Sample, SampleIDrawsTheSameWhateverTheCountAndTheOtherFields) {
  const std::vector<ScenarioSpec> all = expand(block());
  json fewer = block();
  fewer["count"] = 4;
  fewer.erase("payload_mass");
  fewer.erase("armature");
  const std::vector<ScenarioSpec> some = expand(fewer);
  ASSERT_EQ(some.size(), 4u);
  for (std::size_t i = 0; i < some.size(); ++i) {
    EXPECT_EQ(some[i].plant->mass_scale, all[i].plant->mass_scale);
    EXPECT_EQ(some[i].plant->payload->com, all[i].plant->payload->com);
    EXPECT_EQ(*some[i].initial_error, *all[i].initial_error);
    EXPECT_EQ(*some[i].disturbance_seed, *all[i].disturbance_seed);
  }
  json other = block();
  other["seed"] = 6;
  EXPECT_NE(expand(other)[0].plant->mass_scale, all[0].plant->mass_scale);
}

TEST(Sample, ARecordedBlockExpandsToTheSameScenarios) {
  const std::vector<ScenarioSpec> s = expand(block());
  const json recorded = scenario_list_json(s);
  ASSERT_EQ(recorded.size(), 1u);  // the block once, not its 16 scenarios
  const std::vector<ScenarioSpec> again = read_list(recorded, "result.json");
  ASSERT_EQ(again.size(), s.size());
  EXPECT_EQ(sample_draws_json(again), sample_draws_json(s));
  EXPECT_EQ(scenario_list_json(again), recorded);
}

TEST(Sample, EnginesAreDrawnFromTheListAndOthersKeepTheBasePlant) {
  json b = block();
  b["engines"] = json::array({"smctune", "mujoco"});
  std::size_t mujoco = 0;
  const std::vector<ScenarioSpec> drawn = expand(b);
  for (const ScenarioSpec& s : drawn) mujoco += s.plant->engine == PlantEngine::mujoco;
  EXPECT_GT(mujoco, 0u);
  EXPECT_LT(mujoco, 16u);
  EXPECT_EQ(scenario_list_json(drawn).at(0).at("sample").at("engines"), b.at("engines"));  // recorded by name
  const json plain = {{"count", 2}, {"experiment", "circle-uniform"}};  // nothing drawn
  const std::vector<ScenarioSpec> s = expand(plain);
  EXPECT_EQ(s[0].plant->mass_scale, 1.0);
  EXPECT_FALSE(s[0].plant->payload || s[0].plant->armature || s[0].plant->friction || s[0].initial_error);
  EXPECT_EQ(s[0].plant->engine, PlantEngine::smctune);
}

TEST(Sample, NormalDrawsHaveTheirMeanAndSpread) {
  NormalDraw normal;
  normal.mean = 2;
  normal.sd = 0.5;
  normal.min = -100;
  normal.max = 100;
  const SampleDistribution d = normal;
  std::mt19937_64 rng(1);
  const int n = 20000;
  double sum = 0, sq = 0;
  for (int i = 0; i < n; ++i) {
    const double x = draw(d, rng);
    sum += x;
    sq += x * x;
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 2.0, 4 * 0.5 / std::sqrt(n));  // 4 standard errors
  EXPECT_NEAR(sd, 0.5, 0.02);
}

TEST(Sample, BadBlocksAreOneLineErrorsNamingTheFieldAndValue) {
  EXPECT_NE(error_of([](json& b) { b["count"] = -3; }).find("set.json: scenarios[0].sample.count: must be in [1, 100000] (got -3)"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b.erase("count"); }).find("scenarios[0].sample.count"), std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["mass_scale"]["max"] = 0.7; })
                .find("scenarios[0].sample.mass_scale.max: must be above min (0.8): the range is empty or inverted (got 0.7)"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["mass_scale"]["max"] = 0.8; }).find("mass_scale.max: must be above min"), std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["armature"]["distribution"] = "cauchy"; })
                .find("scenarios[0].sample.armature.distribution: unknown distribution (valid: uniform, normal) (got \"cauchy\")"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["payload_mass"]["sd"] = 0; }).find("payload_mass.sd: must be in (0"), std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["initial_error"] = {{"distribution", "uniform"}, {"min", -4}, {"max", 0}}; })
                .find("initial_error.min: must be in [-3.14159"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["coulomb_friction"] = json::array({1, 2}); }).find("coulomb_friction: has 2 distributions, the arm has 6 joints"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["engines"] = json::array({"bullet"}); }).find("engines[0]: unknown plant engine"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["colour"] = 1; }).find("colour"), std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["experiment"] = "no-such-experiment"; }).find("sample.experiment"), std::string::npos);
}

// The seed range docs/TUNING.md gives for a sample block is the one the reader takes: both ends
// accepted, one beyond either end rejected with the reader's own wording of the range.
TEST(Sample, TheSeedRangeIsTheOneTheDocsGive) {
  std::ifstream docs(data_dir() + "/../docs/TUNING.md");
  ASSERT_TRUE(docs) << "docs/TUNING.md not found beside " << data_dir();
  std::string line, documented;
  while (std::getline(docs, line))
    if (line.find("\"count\": 64, \"seed\": 1,") != std::string::npos) documented = line;
  ASSERT_FALSE(documented.empty()) << "no sample block with \"seed\" in docs/TUNING.md";
  EXPECT_NE(documented.find("seed in [0, 2^64-1]"), std::string::npos) << documented;
  EXPECT_EQ(error_of([](json& b) { b["seed"] = 0; }), "");
  EXPECT_EQ(error_of([](json& b) { b["seed"] = std::numeric_limits<std::uint64_t>::max(); }), "");
  EXPECT_NE(error_of([](json& b) { b["seed"] = -1; }).find("scenarios[0].sample.seed: must be a non-negative integer (at most 2^64-1) (got -1)"),
            std::string::npos);
  EXPECT_NE(error_of([](json& b) { b["seed"] = 18446744073709551616.0; }).find("sample.seed: must be"), std::string::npos);
}

// ---- CVaR aggregation and the robustness statistics ----------------------------------------------


TEST(Cvar, IsTheMeanOfTheWorstShareInIndexOrderAndThreadCountFree) {
  json b = block();
  b["count"] = 8;
  b["duration"] = 0.2;
  const std::vector<ScenarioSpec> specs = expand(b);
  CostWeights w;
  w.cvar_alpha = 0.25;  // the worst 2 of 8
  const ScenarioSet mean(specs, w, Aggregation::mean, "t", 1);
  const ScenarioSet cvar1(specs, w, Aggregation::cvar, "t", 1), cvar2(specs, w, Aggregation::cvar, "t", 2);
  const ScenarioSet worst(specs, w, Aggregation::worst, "t", 2);
  const Gains g = paper_gains(smc_ierl_law());
  const CostBreakdown m = mean.evaluate(g), c1 = cvar1.evaluate(g), c2 = cvar2.evaluate(g), wo = worst.evaluate(g);
  std::vector<std::size_t> order(8);
  for (std::size_t i = 0; i < 8; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return m.scenarios[x].total > m.scenarios[y].total; });
  const std::size_t a = std::min(order[0], order[1]), z = std::max(order[0], order[1]);
  EXPECT_EQ(c1.total, m.scenarios[a].total / 2 + m.scenarios[z].total / 2);
  EXPECT_EQ(c1.tracking, m.scenarios[a].tracking / 2 + m.scenarios[z].tracking / 2);
  EXPECT_EQ(wo.total, m.scenarios[order[0]].total);
  EXPECT_EQ(c1.total, c2.total);  // bit for bit for 1 and 2 threads
  EXPECT_GE(c1.total, m.total);
  EXPECT_LE(c1.total, wo.total);
  EXPECT_EQ(cvar_count(0.25, 64), 16u);
  EXPECT_EQ(cvar_count(0.01, 64), 1u);
  EXPECT_EQ(cvar_count(1.0, 64), 64u);
}

TEST(Cvar, JobFilesTakeItWithAnAlphaInZeroToOne) {
  const auto cost = [](const json& extra) {
    json c = {{"scenarios", json::array({{{"experiment", "circle-uniform"}}})}};
    c.update(extra);
    return c;
  };
  const CostSpec c = cost_spec_from_json(cost({{"aggregation", "cvar"}, {"cvar_alpha", 0.2}}), Where("job.json", "cost"));
  EXPECT_EQ(c.aggregation, Aggregation::cvar);
  EXPECT_EQ(c.weights.cvar_alpha, 0.2);
  EXPECT_EQ(to_json(c).at("cvar_alpha"), 0.2);
  const auto error = [&](const json& extra) {
    try {
      cost_spec_from_json(cost(extra), Where("job.json", "cost"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({{"aggregation", "cvar"}, {"cvar_alpha", 0}}).find("job.json: cost.cvar_alpha: must be in (0, 1] (got 0)"),
            std::string::npos);
  EXPECT_NE(error({{"cvar_alpha", 0.5}}).find("cost.cvar_alpha: applies to \"aggregation\": \"cvar\" only"), std::string::npos);
  EXPECT_NE(error({{"aggregation", "median"}}).find("must be \"mean\", \"worst\" or \"cvar\""), std::string::npos);
}

TEST(RobustnessStatistics, PercentilesWilsonAndBootstrapHaveTheirTextbookValues) {
  const std::vector<double> v = {1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 3);
  EXPECT_DOUBLE_EQ(percentile(v, 0.05), 1.2);  // type 7: 1 + 0.2 (2 - 1)
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 5);
  // Wilson at 95 %: 0 of 64 gives [0, z^2 / (n + z^2)]; 5 of 20 gives [0.1119, 0.4687] (Newcombe 1998)
  const auto [lo0, hi0] = wilson_interval(0, 64);
  const double z2 = 1.959963984540054 * 1.959963984540054;
  EXPECT_EQ(lo0, 0.0);
  EXPECT_NEAR(hi0, z2 / (64 + z2), 1e-15);
  const auto [lo, hi] = wilson_interval(5, 20);
  EXPECT_NEAR(lo, 0.1119, 5e-5);
  EXPECT_NEAR(hi, 0.4687, 5e-5);
  EXPECT_EQ(wilson_interval(3, 3).second, 1.0);
  // the bootstrap interval is seeded, brackets the mean, and shrinks like 1/sqrt(n)
  std::vector<double> x;
  std::mt19937_64 rng(3);
  for (int i = 0; i < 400; ++i) x.push_back(static_cast<double>(rng() % 1000) / 1000.0);
  double mean = 0;
  for (double e : x) mean += e / 400;
  const auto a = bootstrap_mean_interval(x, 7, 2000), b = bootstrap_mean_interval(x, 7, 2000);
  EXPECT_EQ(a, b);
  EXPECT_LT(a.first, mean);
  EXPECT_GT(a.second, mean);
  const double half = (a.second - a.first) / 2, expected = 1.96 * std::sqrt(1.0 / 12 / 400);  // U(0,1) sd / sqrt(n)
  EXPECT_NEAR(half, expected, 0.15 * expected);
}

TEST(RobustnessStatistics, TheCostComesFirstThenTheMetricColumnsARobustnessStudySummarises) {
  // the keys of every robustness result and the columns of its runs CSV (older results verify with them)
  const std::vector<std::string> names = {"cost", "tool_rms_mm", "tool_max_mm", "tool_steady_rms_mm",
                                          "convergence_time_s", "torque_variation_Nm_per_s", "hf_power_share",
                                          "effort_N2m2s", "saturation_time_s"};
  EXPECT_EQ(robustness_metric_names(), names);
  ScenarioCost run;
  run.total = 7;
  run.metrics.tool_rms = 0.002;
  run.metrics.saturation_time_any = 0.125;
  EXPECT_EQ(robustness_value(run, 0), 7);
  EXPECT_EQ(robustness_value(run, 1), 2);
  EXPECT_EQ(robustness_value(run, 8), 0.125);
}

TEST(Sample, AUrdfArmTakesPayloadAndPerJointFrictionDraws) {
  json b = block();
  b["experiment"] = "panda-circle-disturbed";
  b["coulomb_friction"] = json::array({0, 0, 0, 0, 0, 0, {{"distribution", "uniform"}, {"min", 0}, {"max", 0.2}}});
  const std::vector<ScenarioSpec> s = expand(b);
  ASSERT_EQ(s.size(), 16u);
  for (const ScenarioSpec& sc : s) {
    ASSERT_TRUE(sc.plant && sc.plant->payload && sc.plant->friction);
    ASSERT_EQ(sc.plant->friction->viscous.size(), 7);
    EXPECT_EQ(sc.plant->friction->coulomb[0], 0.0);
    EXPECT_LE(sc.plant->friction->coulomb[6], 0.2);
    EXPECT_LE(sc.plant->payload->mass, 1.0);
    // the arm resolves with the draws (payload on its tool, seven friction values)
    const UrdfRobot arm = sc.plant->resolve_urdf(Where("set.json", "plant"));
    EXPECT_EQ(arm.friction.viscous, sc.plant->friction->viscous);
  }
  // the first six joints draw what the UR5's do from the same stream
  const std::vector<ScenarioSpec> ur = expand(block());
  EXPECT_EQ(ur[3].plant->friction->viscous, s[3].plant->friction->viscous.head(6));
  b["coulomb_friction"] = json::array({0, 0, 0, 0, 0, 0});
  const std::string m = error_of([&](json& d) { d = b; });
  EXPECT_NE(m.find("set.json: scenarios[0].sample.coulomb_friction: has 6 distributions, the arm has 7 joints"),
            std::string::npos)
      << m;
}

TEST(Sample, ABlockTakesALoopProfileThatEveryScenarioRunsAndTheRecordKeeps) {
  json b = block();
  b["count"] = 3;
  b["duration"] = 0.2;
  b["steady_after"] = 0.1;
  b["loop"] = {{"latency", 2e-3}, {"encoder_bits", 16}};
  const std::vector<ScenarioSpec> s = expand(b);
  ASSERT_EQ(s.size(), 3u);
  for (const ScenarioSpec& sc : s) {
    ASSERT_TRUE(sc.loop);
    EXPECT_EQ(sc.loop->latency, 2e-3);
  }
  const std::vector<ScenarioSpec> again = read_list(scenario_list_json(s), "result.json");
  ASSERT_TRUE(again[2].loop);
  EXPECT_EQ(again[2].loop->encoder_bits, 16);
  // the runs use it: measured columns, and a latency the ideal loop does not have
  const ScenarioSet set(s, CostWeights{}, Aggregation::mean, "set.json", 1);
  const CostBreakdown c = set.evaluate(paper_gains("ctc"));
  for (const ScenarioCost& sc : c.scenarios) EXPECT_TRUE(sc.metrics.applied) << sc.label;
  // and a bad profile in a block names its field
  b["loop"] = {{"latency", -1}};
  const std::string msg = [&] {
    try {
      expand(b);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(msg.find("loop.latency: must be in [0, 0.1]"), std::string::npos) << msg;
}
