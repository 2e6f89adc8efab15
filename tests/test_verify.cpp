// verify on a real (short) tuning result: the untouched result reproduces; every recorded value
// that is tampered with, deleted or added is a mismatch; a malformed result is bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/tuning.hpp"
#include "smctune/verify.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

class Verify : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const json doc = json::parse(R"({
      "name": "tiny",
      "space": {"tune": ["mu1", "m_over_p", "k_over_l", "K1"]},
      "cost": {"scenarios": [{"experiment": "circle-uniform", "duration": 0.5, "steady_after": 0.25},
                             {"experiment": "circle-disturbed", "duration": 0.5, "steady_after": 0.25}],
               "held_out": [{"experiment": "circle-nonuniform", "duration": 0.5, "steady_after": 0.25}]},
      "pipeline": [{"algorithm": "gn_esch", "max_evaluations": 8, "seed": 2},
                   {"algorithm": "ceres", "max_evaluations": 6, "ceres_max_iterations": 1},
                   {"algorithm": "polish", "max_evaluations": 400, "polish_step": 0.02}],
      "threads": 2
    })");
    const JobConfig job = job_from_json(doc, "tiny.json");
    JobHooks hooks;
    const JobOutcome o = run_job(job, hooks);
    result_ = new json(json::parse(result_json(job, o, 2).dump()));  // through text, as a file is
  }
  static void TearDownTestSuite() { delete result_; }

  static VerifyReport check(const json& doc) { return verify_tuned_result(doc, "r.json", 1e-9, 1); }
  static std::vector<std::string> mismatches_after(const std::function<void(json&)>& edit) {
    json doc = *result_;
    edit(doc);
    return check(doc).mismatches;
  }
  static std::string all(const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& m : v) s += m + "\n";
    return s;
  }
  static json* result_;
};
json* Verify::result_ = nullptr;

TEST_F(Verify, AnUntouchedResultReproducesOnAnyThreadCount) {
  const VerifyReport r = check(*result_);
  EXPECT_TRUE(r.mismatches.empty()) << all(r.mismatches);
  EXPECT_NE(r.summary.find("3 stages, "), std::string::npos) << r.summary;
  EXPECT_TRUE(result_->at("stages")[2].at("local_minimum").get<bool>()) << result_->at("stages")[2].dump();
  EXPECT_TRUE(verify_tuned_result(*result_, "r.json", 1e-9, 2).mismatches.empty());
}

TEST_F(Verify, EveryTamperedDeletedOrAddedValueIsAMismatch) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["cost"]["after"]["scenarios"].erase(1); }, "result.cost.after.scenarios"},
      {[](json& d) { d["cost"]["after"]["scenarios"] = json::array(); }, "result.cost.after.scenarios"},
      {[](json& d) { d["cost"]["after"]["bonus"] = 1; }, "result.cost.after.bonus: not a value"},
      {[](json& d) { d["cost"]["before"].erase("tracking"); }, "result.cost.before.tracking: missing"},
      {[](json& d) { d["cost"]["after"]["scenarios"][0]["metrics"]["tool_error"]["rms"] = 1e-9; },
       "result.cost.after.scenarios[0].metrics.tool_error.rms"},
      {[](json& d) { d["snapped"]["cost"] = d["snapped"]["cost"].get<double>() * 1.01; }, "result.snapped.cost"},
      {[](json& d) { d["snapped"]["note"] = "m/p = 3/1, k/l = 1/3"; }, "result.snapped.note"},
      {[](json& d) { d["cost"]["improvement"] = d["cost"]["improvement"].get<double>() + 0.1; },
       "result.cost.improvement"},
      {[](json& d) { d["held_out"]["generalisation_gap"] = 0.5; }, "result.held_out.generalisation_gap"},
      {[](json& d) { d["held_out"]["improvement"] = 0.5; }, "result.held_out.improvement"},
      {[](json& d) { d["tuned_parameters"]["K1"] = d["tuned_parameters"]["K1"].get<double>() * 1.5; },
       "result.tuned_parameters.K1"},
      {[](json& d) { d["tuned"]["gains"]["K1"] = 77.7; }, "result.tuned.gains.K1"},
      {[](json& d) { d["start"]["gains"]["mu1"] = 2.5; }, "result.start.gains.mu1"},
      {[](json& d) { d["stages"][0]["best_cost"] = d["stages"][0]["best_cost"].get<double>() * 0.9; },
       "result.stages[0].best_cost"},
      {[](json& d) { d["stages"][0]["algorithm"] = "ln_sbplx"; }, "result.stages[0].algorithm"},
      {[](json& d) { d["stages"][0]["interrupted"] = true; }, "result.stages[0].interrupted"},
      {[](json& d) { d["stages"].erase(2); }, "stages: a complete result records 2 of the job's 3 stages"},
      {[](json& d) { d["stages"][0]["local_minimum"] = true; }, "result.stages[0].local_minimum"},
      {[](json& d) {  // a polish claim at a point that is not a local minimum
         json& x = d["stages"][2]["best_parameters"];
         x["K1"] = x["K1"].get<double>() * 1.3;
       },
       "stages[2].local_minimum: recorded true, but "},
      {[](json& d) { d["evaluations"] = d["evaluations"].get<long>() + 1; }, "result.evaluations"},
      {[](json& d) { d["interrupted"] = true; }, "result.interrupted"},
      {[](json& d) { d["job"]["cost"]["weights"]["chattering"] = 0.2; }, "result.cost.after.chattering"},
      {[](json& d) { d["held_out"]["after"]["scenarios"][0]["status"] = "completed!"; },
       "result.held_out.after.scenarios[0].status"},
      {[](json& d) { d.erase("ranks"); }, "result.ranks: missing"},  // every result records it
  };
  for (const auto& [edit, where] : cases) {
    const std::vector<std::string> m = mismatches_after(edit);
    EXPECT_NE(all(m).find(where), std::string::npos) << where << " -> " << all(m);
  }
}

TEST_F(Verify, AMalformedResultIsBadInputNamingTheField) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["cost"]["after"]["total"] = "1.0"; }, "r.json: result.cost.after.total: must be a number"},
      {[](json& d) { d["cost"]["after"]["total"] = nullptr; }, "r.json: result.cost.after.total: must be a number"},
      {[](json& d) { d["job"]["pipeline"][0]["algorithm"] = "gn_bogus"; }, "pipeline[0].algorithm: unknown algorithm"},
      {[](json& d) { d["stages"][0]["best_parameters"].erase("K1"); }, "stages[0].best_parameters.K1: is required"},
      {[](json& d) { d["stages"][0]["evaluations"] = -3; }, "stages[0].evaluations"},
      {[](json& d) { d["timings"]["total_seconds"] = -1; }, "timings.total_seconds"},
      {[](json& d) { d["threads"] = "two"; }, "threads"},
      {[](json& d) { d.erase("job"); }, "job: is required"},
  };
  for (const auto& [edit, field] : cases) {
    json doc = *result_;
    edit(doc);
    std::string msg;
    try {
      check(doc);
    } catch (const InputError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find(field), std::string::npos) << field << " -> " << (msg.empty() ? "accepted" : msg);
  }
}

/// The keys a field list names, in its order (an archive that reads and writes nothing).
struct KeyLister {
  static constexpr bool kReading = false;
  std::vector<std::string> keys;
  template <class T>
  void operator()(const char* key, const T&) { keys.push_back(key); }
  template <class T>
  void required(const char* key, const T&) { keys.push_back(key); }
  template <class F>
  void group(const char* key, F&&, bool = false) { keys.push_back(key); }
  void allow(const char*) {}
};

/// Changes the first number (depth first; an integer n -> n + 1, another x -> 1.5 x + 1), else the
/// first bool, else the first string under v, keeping its type; an empty array gets an entry.
/// False if there was nothing to change.
bool perturb(json& v) {
  if (v.is_number_integer()) {
    v = v.get<long long>() + 1;
    return true;
  }
  if (v.is_number()) {
    v = 1.5 * v.get<double>() + 1;
    return true;
  }
  if (v.is_boolean()) {
    v = !v.get<bool>();
    return true;
  }
  if (v.is_string()) {
    v = v.get<std::string>() + "x";
    return true;
  }
  if (v.is_array() && v.empty()) {
    v.push_back(0);
    return true;
  }
  for (auto& child : v) if (perturb(child)) return true;
  return false;
}

// A field added to TunedResult's field list is written and compared with no other edit: every key
// the list names (taken from the list itself, so a new one is in this loop), changed in a real
// result, is a mismatch or bad input naming it, except the job (the input, validated as a job
// file) and the values that describe the run rather than its result (checked for form only).
TEST_F(Verify, EveryFieldTheResultListsIsVerified) {
  KeyLister lister;
  const TunedResult none;
  TunedResult::fields(none, lister);
  const std::vector<std::string> described = {"job", "threads", "ranks", "timings", "provenance"};
  std::size_t tested = 0;
  for (const std::string& key : lister.keys) {
    if (!result_->contains(key) || std::find(described.begin(), described.end(), key) != described.end()) continue;
    json doc = *result_;
    ASSERT_TRUE(perturb(doc[key])) << key;
    std::string found;
    try {
      found = all(check(doc).mismatches);
    } catch (const InputError& e) {
      found = e.what();
    }
    EXPECT_NE(found.find(key), std::string::npos) << key << " changed to " << doc[key].dump().substr(0, 200) << " -> " << found;
    ++tested;
  }
  EXPECT_GE(tested, 10u);  // tuned, start, tuned_parameters, on_bounds, interrupted, cost, stages, ...
}

}  // namespace
