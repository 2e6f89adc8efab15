#include "smctune/verify.hpp"

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/fields.hpp"
#include "smctune/pareto.hpp"
#include "smctune/study.hpp"
#include "smctune/tuning.hpp"

namespace smctune {

using nlohmann::json;

namespace {

const char* type_words(const json& v) {
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "true or false";
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array";
  return "an object";
}

bool same_type(const json& a, const json& b) {
  return (a.is_number() && b.is_number()) || a.type() == b.type();
}

std::string shown(const json& v) { return format_json(v); }

}  // namespace

void compare_recorded(const json& recorded, const json& expected, const Where& at, double rel_tol,
                      std::vector<std::string>& mismatches) {
  const std::string& where = at.path();
  if (!same_type(recorded, expected)) at.fail(std::string("must be ") + type_words(expected), shown(recorded));
  if (expected.is_object()) {
    for (const auto& item : expected.items()) {
      if (recorded.contains(item.key()))
        compare_recorded(recorded.at(item.key()), item.value(), at / item.key(), rel_tol, mismatches);
      else
        mismatches.push_back((at / item.key()).path() + ": missing (now " + shown(item.value()) + ")");
    }
    for (const auto& item : recorded.items())
      if (!expected.contains(item.key()))
        mismatches.push_back((at / item.key()).path() + ": not a value this result has (recorded " + shown(item.value()) + ")");
  } else if (expected.is_array()) {
    if (recorded.size() != expected.size()) {
      mismatches.push_back(where + ": recorded " + std::to_string(recorded.size()) + " entries, now " +
                           std::to_string(expected.size()));
      return;
    }
    for (std::size_t i = 0; i < expected.size(); ++i) compare_recorded(recorded[i], expected[i], at[i], rel_tol, mismatches);
  } else if (expected.is_number()) {
    const double a = recorded.get<double>(), b = expected.get<double>();
    if (!(std::abs(a - b) <= rel_tol * std::max(std::abs(a), std::abs(b))))
      mismatches.push_back(where + ": recorded " + format_value(a) + ", now " + format_value(b));
  } else if (recorded != expected) {
    mismatches.push_back(where + ": recorded " + shown(recorded) + ", now " + shown(expected));
  }
}

namespace {

/// verify_tuned_result of `doc`, already read as `recorded`.
VerifyReport verify_tuned(const json& doc, const TunedResult& recorded, const Where& at, double rel_tol, int threads) {
  // the recorded job, validated as a job file would be (its start is the inline start gains)
  const JobConfig job = job_from_json(recorded.job, at / "job");
  JobConfig rerun = job;  // the thread count never changes a number
  rerun.threads = threads;
  const GainsSpace& space = job.space;
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, at.file(), threads);

  // The search's record: each stage's best point, re-evaluated; the last one is the tuned gains.
  const std::vector<StageRecord>& stages = recorded.stages;
  std::vector<StageRecord> expected_stages;
  Eigen::VectorXd last_x = space.extract(space.base());
  long evaluations = 0;
  bool interrupted = false;
  VerifyReport report;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const Where st = (at / "stages")[i];
    if (i >= job.pipeline.size())
      (st / "stage").fail("is beyond the job's pipeline of " + std::to_string(job.pipeline.size()) + " stages", std::to_string(i));
    StageRecord e = stages[i];
    last_x = parameters_from_values(e.best_parameters, space, st / "best_parameters");
    e.stage = static_cast<int>(i);
    e.algorithm = job.pipeline[i].algorithm;
    e.best_cost = set.evaluate(space.apply(last_x)).total;
    // a polish stage's claim of a local minimum is checked by trying its moves again
    if (e.local_minimum && job.pipeline[i].algorithm != Algorithm::polish) e.local_minimum = false;
    if (e.local_minimum) {
      const std::string move = improving_move(rerun, set, last_x, job.pipeline[i].polish_step, rel_tol);
      if (!move.empty()) report.mismatches.push_back((st / "local_minimum").path() + ": recorded true, but " + move);
    }
    const bool last = i + 1 == stages.size();
    e.interrupted = last && stages[i].interrupted;
    expected_stages.push_back(e);
    evaluations += e.evaluations;
    interrupted = e.interrupted;
  }
  if (stages.empty()) report.mismatches.push_back("stages: none recorded");
  else if (!interrupted && stages.size() != job.pipeline.size())
    report.mismatches.push_back("stages: a complete result records " + std::to_string(stages.size()) +
                                " of the job's " + std::to_string(job.pipeline.size()) + " stages");

  JobOutcome o;
  o.start = space.base();
  o.tuned = space.apply(last_x);
  o.evaluations = evaluations;
  o.interrupted = interrupted;
  o.stages = expected_stages;
  o.search_seconds = recorded.timings.search_seconds;  // what describes the run: checked for form only
  o.total_seconds = recorded.timings.total_seconds;
  o.before = set.evaluate(o.start);
  evaluate_outcome(rerun, set, held_out_set(rerun, threads), o);

  TunedResult expected = tuned_result(job, o, recorded.threads);
  // the MPI rank count, like the thread count, describes the run: checked for form, and required
  // (every result records it; one without it has been edited)
  expected.ranks = recorded.ranks.value_or(1);
  expected.provenance = recorded.provenance;
  compare_recorded(doc, to_json_fields(expected), at.at("result"), rel_tol, report.mismatches);
  char line[256];
  std::snprintf(line, sizeof line, "tuned cost %.10g, start cost %.10g on %zu scenarios%s; %zu stages, %ld evaluations",
                o.after.total, o.before.total, set.size(),
                job.cost.held_out.empty() ? "" : " (and the held-out ones)", stages.size(), evaluations);
  report.summary = line;
  return report;
}

}  // namespace

VerifyReport verify_tuned_result(const json& doc, const Where& at, double rel_tol, int threads) {
  return verify_tuned(doc, read_record<TunedResult>(doc, at), at, rel_tol, threads);
}

VerifyReport verify_seed_summary(const json& doc, const Where& at, double rel_tol, int threads) {
  const SeedSummary recorded = read_record<SeedSummary>(doc, at);
  const JobConfig job = job_from_json(recorded.job, at / "job");
  if (job.seeds.empty()) (at / "job" / "seeds").fail("must list the study's seeds", "[]");
  if (recorded.runs.size() > job.seeds.size())
    (at / "runs").fail("has more entries than the job has seeds", std::to_string(recorded.runs.size()));
  const std::filesystem::path dir = std::filesystem::path(at.file()).parent_path();
  VerifyReport report;
  std::vector<TunedResult> results;
  std::vector<std::string> files;
  for (std::size_t i = 0; i < recorded.runs.size(); ++i) {
    const std::string& file = recorded.runs[i].file;  // a name in the summary's folder, no path (validate)
    const std::string path = (dir / file).string();
    const json result = read_json_file(path);
    results.push_back(read_record<TunedResult>(result, path));
    std::vector<std::string> mismatches = verify_tuned(result, results.back(), path, rel_tol, threads).mismatches;
    // the run of this study's job for its seed (the thread count never changes a number)
    json recorded_job = results.back().job, expected_job = to_json(job_for_seed(job, job.seeds[i]));
    recorded_job.erase("threads");
    expected_job.erase("threads");
    compare_recorded(recorded_job, expected_job, Where(path, "job"), rel_tol, mismatches);
    for (const std::string& m : mismatches) report.mismatches.push_back(file + ": " + m);
    files.push_back(file);
  }
  SeedSummary expected = seed_summary(job, results, files, recorded.threads);
  expected.provenance = recorded.provenance;
  compare_recorded(doc, to_json_fields(expected), at.at("summary"), rel_tol, report.mismatches);
  report.summary = std::to_string(recorded.runs.size()) + " of " + std::to_string(job.seeds.size()) +
                   " seeds, each result reproduced and the summary recomputed";
  return report;
}

namespace {

/// The scenarios of a pareto job for a verify run with `threads`.
struct ParetoSets {
  ScenarioSet set;
  std::optional<ScenarioSet> held;
  ParetoSets(const ParetoJob& job, const Where& at, int threads)
      : set(job.scenarios, CostWeights{}, Aggregation::mean, at, threads) {
    if (!job.held_out.empty()) held.emplace(job.held_out, CostWeights{}, Aggregation::mean, at.file() + " (held out)", threads);
  }
};

ParetoPoint evaluate_point(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set,
                           const ParetoPointRecord& point, const Where& at) {
  const Eigen::VectorXd x = parameters_from_values(point.parameters, space, at / "parameters");
  return pareto_point(job, x, set.evaluate(space.apply(x)));
}

}  // namespace

VerifyReport verify_pareto_result(const json& doc, const Where& at, double rel_tol, int threads) {
  const ParetoResult recorded = read_record<ParetoResult>(doc, at);
  const ParetoJob job = pareto_job_from_json(recorded.job, at / "job");
  const ParetoSets sets(job, at.file(), threads);
  if (recorded.controllers.size() > job.spaces.size())
    (at / "controllers").fail("has more entries than the job has controllers", std::to_string(recorded.controllers.size()));
  VerifyReport report;
  std::vector<ControllerFront> fronts;
  std::size_t points = 0;
  for (std::size_t k = 0; k < recorded.controllers.size(); ++k) {
    const ParetoResult::Controller& c = recorded.controllers[k];
    const Where ck = (at / "controllers")[k];
    const GainsSpace& space = job.spaces[k];
    ControllerFront cf;
    if (c.generations > job.search.generations)
      (ck / "generations").fail("must be in [0, " + std::to_string(job.search.generations) + "]", std::to_string(c.generations));
    cf.generations = c.generations;
    cf.evaluations = c.evaluations;
    std::vector<Gains> gains;
    for (std::size_t i = 0; i < c.front.size(); ++i) {
      cf.front.push_back(evaluate_point(job, space, sets.set, c.front[i], (ck / "front")[i]));
      gains.push_back(space.apply(cf.front.back().x));
    }
    if (sets.held && !gains.empty()) cf.held_out = sets.held->evaluate(gains);
    // a front holds no dominated point (judged on the objectives as they are now)
    for (std::size_t i = 0; i < cf.front.size(); ++i)
      for (std::size_t j = 0; j < cf.front.size(); ++j)
        if (i != j && cf.front[j].feasible && dominates(cf.front[j].objectives, cf.front[i].objectives))
          report.mismatches.push_back((ck / "front")[i].path() + ": dominated by point " + std::to_string(j) +
                                      " of the same front");
    cf.paper = pareto_point(job, space.extract(space.base()), sets.set.evaluate(space.base()));
    // the levels are derived from the front again (a run at other levels checks another claim);
    // an unfinished front has none
    const std::vector<double> levels = epsilon_levels(job, cf.front);
    if ((!c.epsilon.empty() || !recorded.interrupted) && c.epsilon.size() != levels.size())
      report.mismatches.push_back((ck / "epsilon").path() + ": recorded " + std::to_string(c.epsilon.size()) +
                                  " levels, the job and the front give " + std::to_string(levels.size()));
    for (std::size_t i = 0; i < c.epsilon.size(); ++i) {
      const EpsilonRecord& e = c.epsilon[i];
      EpsilonResult er;
      er.eps = i < levels.size() ? levels[i] : e.eps;
      er.found = e.found;
      er.evaluations = e.evaluations;
      if (er.found) er.point = evaluate_point(job, space, sets.set, *e.point, (ck / "epsilon")[i] / "point");
      cf.epsilon.push_back(er);
    }
    points += cf.front.size();
    fronts.push_back(std::move(cf));
  }
  std::vector<ParetoMark> marks;
  std::vector<ParetoPoint> mark_points;
  for (std::size_t i = 0; i < recorded.marks.size(); ++i) {
    const MarkRecord& m = recorded.marks[i];
    m.gains.validate((at / "marks")[i] / "gains");
    marks.push_back({m.label, m.gains});
    mark_points.push_back(pareto_point(job, Eigen::VectorXd(), sets.set.evaluate(m.gains)));
  }
  ParetoResult expected = pareto_result(job, fronts, marks, mark_points);
  if (!recorded.interrupted && recorded.controllers.size() != job.spaces.size())
    report.mismatches.push_back("controllers: a complete result has " + std::to_string(recorded.controllers.size()) +
                                " of the job's " + std::to_string(job.spaces.size()) + " controllers");
  // what describes the run: checked for form only
  expected.interrupted = recorded.interrupted;
  expected.threads = recorded.threads;
  expected.timings = recorded.timings;
  expected.provenance = recorded.provenance;
  compare_recorded(doc, to_json_fields(expected), at.at("result"), rel_tol, report.mismatches);
  report.summary = std::to_string(recorded.controllers.size()) + " fronts, " + std::to_string(points) +
                   " points evaluated again, hypervolumes and dominance recomputed";
  return report;
}

VerifyReport verify_picked_point(const json& doc, const Where& at, double rel_tol, int threads) {
  const PickedPoint recorded = read_record<PickedPoint>(doc, at);
  const ParetoJob job = pareto_job_from_json(recorded.pareto.job, at / "pareto" / "job");
  const GainsSpace* space = nullptr;
  for (const GainsSpace& s : job.spaces)
    if (recorded.controller == s.law().name) space = &s;
  if (!space) (at / "controller").fail("is not one of the pareto job's controllers", "\"" + recorded.controller + "\"");
  const ParetoSets sets(job, at.file(), threads);
  const ParetoPoint p = evaluate_point(job, *space, sets.set, recorded.point, at / "point");
  std::optional<CostBreakdown> held;
  if (sets.held) held = sets.held->evaluate(space->apply(p.x));
  PickedPoint expected = recorded;  // the rest is where it came from: checked for form above
  expected.point = pareto_point_record(job, *space, p, held ? &*held : nullptr);
  expected.point.index = recorded.point.index ? *recorded.point.index : 0;
  expected.tuned = expected.point.gains;
  expected.index = *expected.point.index;
  VerifyReport report;
  compare_recorded(doc, to_json_fields(expected), at.at("pick"), rel_tol, report.mismatches);
  report.summary = recorded.controller + " point " + std::to_string(expected.index) + " evaluated again on " +
                   std::to_string(sets.set.size()) + " scenarios";
  return report;
}

VerifyReport verify_result(const json& doc, const Where& at, double rel_tol, int threads) {
  const std::string study = doc.is_object() && doc.contains("study") && doc.at("study").is_string()
                                ? doc.at("study").get<std::string>() : "";
  if (study.empty()) return verify_tuned_result(doc, at, rel_tol, threads);
  if (study == "seeds") return verify_seed_summary(doc, at, rel_tol, threads);
  if (study == "pareto") return verify_pareto_result(doc, at, rel_tol, threads);
  if (study == "pick") return verify_picked_point(doc, at, rel_tol, threads);
  (at / "study").fail("is an unknown kind of result (seeds, pareto, pick or none)", format_json(doc.at("study")));
}

}  // namespace smctune
