#include "smctune/verify.hpp"

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"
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

/// Physical parameter values recorded as {"name": value} in the space's order; exactly its names.
Eigen::VectorXd parameters_from_json(const JsonReader& r, const GainsSpace& space) {
  std::vector<const char*> names;
  for (const Parameter& p : space.space().parameters()) names.push_back(p.name.c_str());
  for (const auto& item : r.node().items()) {
    bool known = false;
    for (const char* n : names) known = known || item.key() == n;
    if (!known) fail(r.source(), r.field(item.key()), "is not a parameter of the job's space", shown(item.value()));
  }
  Eigen::VectorXd x(space.size());
  for (int i = 0; i < space.size(); ++i) x[i] = r.get_number(names[static_cast<std::size_t>(i)]);
  return x;
}

}  // namespace

void compare_recorded(const json& recorded, const json& expected, const std::string& where, double rel_tol,
                      const std::string& source, std::vector<std::string>& mismatches) {
  if (!same_type(recorded, expected))
    fail(source, where, std::string("must be ") + type_words(expected), shown(recorded));
  if (expected.is_object()) {
    for (const auto& item : expected.items()) {
      const std::string w = where + "." + item.key();
      if (recorded.contains(item.key()))
        compare_recorded(recorded.at(item.key()), item.value(), w, rel_tol, source, mismatches);
      else
        mismatches.push_back(w + ": missing (now " + shown(item.value()) + ")");
    }
    for (const auto& item : recorded.items())
      if (!expected.contains(item.key()))
        mismatches.push_back(where + "." + item.key() + ": not a value this result has (recorded " +
                             shown(item.value()) + ")");
  } else if (expected.is_array()) {
    if (recorded.size() != expected.size()) {
      mismatches.push_back(where + ": recorded " + std::to_string(recorded.size()) + " entries, now " +
                           std::to_string(expected.size()));
      return;
    }
    for (std::size_t i = 0; i < expected.size(); ++i)
      compare_recorded(recorded[i], expected[i], where + "[" + std::to_string(i) + "]", rel_tol, source,
                       mismatches);
  } else if (expected.is_number()) {
    const double a = recorded.get<double>(), b = expected.get<double>();
    if (!(std::abs(a - b) <= rel_tol * std::max(std::abs(a), std::abs(b))))
      mismatches.push_back(where + ": recorded " + format_value(a) + ", now " + format_value(b));
  } else if (recorded != expected) {
    mismatches.push_back(where + ": recorded " + shown(recorded) + ", now " + shown(expected));
  }
}

VerifyReport verify_tuned_result(const json& doc, const std::string& source, double rel_tol, int threads) {
  const JsonReader r(doc, source);
  // the recorded job, validated as a job file would be (its start is the inline start gains)
  const JobConfig job = job_from_json(r.object("job").node(), source + " (job)");
  JobConfig rerun = job;  // the thread count never changes a number
  rerun.threads = threads;
  const GainsSpace& space = job.space;
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, source, threads);

  // The search's record: each stage's best point, re-evaluated; the last one is the tuned gains.
  const json& stages = r.array("stages");
  json expected_stages = json::array();
  Eigen::VectorXd last_x = space.extract(space.base());
  long evaluations = 0;
  bool interrupted = false;
  VerifyReport report;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const JsonReader st(stages[i], source, "stages[" + std::to_string(i) + "]");
    st.allow_keys({"stage", "algorithm", "evaluations", "seconds", "best_cost", "best_parameters",
                   "termination", "local_minimum", "interrupted"});
    if (i >= job.pipeline.size())
      fail(source, st.field("stage"), "is beyond the job's pipeline of " + std::to_string(job.pipeline.size()) +
                                          " stages", std::to_string(i));
    const long n = static_cast<long>(st.get_integer_in("evaluations", 0, 0, kMaxEvaluations));
    const double seconds = st.get_number("seconds");
    if (seconds < 0) fail(source, st.field("seconds"), "must be >= 0", seconds);
    const bool stopped = st.get_bool("interrupted");
    last_x = parameters_from_json(st.object("best_parameters"), space);
    const double cost = set.evaluate(space.apply(last_x)).total;
    // a polish stage's claim of a local minimum is checked by trying its moves again
    bool local_minimum = st.get_bool("local_minimum");
    if (local_minimum && job.pipeline[i].algorithm != Algorithm::polish) local_minimum = false;
    if (local_minimum) {
      const std::string move = improving_move(rerun, set, last_x, job.pipeline[i].polish_step, rel_tol);
      if (!move.empty()) report.mismatches.push_back(st.field("local_minimum") + ": recorded true, but " + move);
    }
    const bool last = i + 1 == stages.size();
    expected_stages.push_back({{"stage", static_cast<long>(i)},
                               {"algorithm", to_string(job.pipeline[i].algorithm)},
                               {"evaluations", n},
                               {"seconds", seconds},
                               {"best_cost", cost},
                               {"best_parameters", parameters_json(space, last_x)},
                               {"termination", st.get_string("termination")},
                               {"local_minimum", local_minimum},
                               {"interrupted", last && stopped}});
    evaluations += n;
    interrupted = last && stopped;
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
  o.before = set.evaluate(o.start);
  evaluate_outcome(rerun, set, o);

  // what describes the run rather than its result: checked for form only
  const int recorded_threads = static_cast<int>(r.get_integer_in("threads", 1, 1, 1024));
  const JsonReader timings = r.object("timings");
  timings.allow_keys({"search_seconds", "total_seconds"});
  for (const char* key : {"search_seconds", "total_seconds"})
    if (timings.get_number(key) < 0) fail(source, timings.field(key), "must be >= 0", timings.get_number(key));
  r.object("provenance");

  json expected = result_json(job, o, recorded_threads);
  // the MPI rank count, like the thread count, describes the run: checked for form, and required
  // (every result records it; one without it has been edited)
  expected["ranks"] = r.get_integer_in("ranks", 1, 1, 1 << 20);
  expected["stages"] = expected_stages;
  expected["timings"] = timings.node();
  expected["provenance"] = r.object("provenance").node();
  compare_recorded(doc, expected, "result", rel_tol, source, report.mismatches);
  char line[256];
  std::snprintf(line, sizeof line, "tuned cost %.10g, start cost %.10g on %zu scenarios%s; %zu stages, %ld evaluations",
                o.after.total, o.before.total, set.size(),
                job.cost.held_out.empty() ? "" : " (and the held-out ones)", stages.size(), evaluations);
  report.summary = line;
  return report;
}

VerifyReport verify_seed_summary(const json& doc, const std::string& source, double rel_tol, int threads) {
  const JsonReader r(doc, source);
  const JobConfig job = job_from_json(r.object("job").node(), source + " (job)");
  if (job.seeds.empty()) fail(source, "job.seeds", "must list the study's seeds", "[]");
  const json& runs = r.array("runs");
  if (runs.size() > job.seeds.size())
    fail(source, "runs", "has more entries than the job has seeds", std::to_string(runs.size()));
  const std::filesystem::path dir = std::filesystem::path(source).parent_path();
  VerifyReport report;
  std::vector<json> results;
  std::vector<std::string> files;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const JsonReader run(runs[i], source, "runs[" + std::to_string(i) + "]");
    const std::string file = run.get_string("file");
    check_file_name(file, run.where("file"));  // a name in the summary's folder, no path
    const std::string path = (dir / file).string();
    const json result = read_json_file(path);
    const VerifyReport one = verify_tuned_result(result, path, rel_tol, threads);
    for (const std::string& m : one.mismatches) report.mismatches.push_back(file + ": " + m);
    // the run of this study's job for its seed (the thread count never changes a number)
    json recorded_job = JsonReader(result, path).object("job").node(), expected_job = to_json(job_for_seed(job, job.seeds[i]));
    recorded_job.erase("threads");
    expected_job.erase("threads");
    compare_recorded(recorded_job, expected_job, file + ": job", rel_tol, path, report.mismatches);
    results.push_back(result);
    files.push_back(file);
  }
  json expected = seed_summary_json(job, results, files, static_cast<int>(r.get_integer_in("threads", 1, 1, 1024)));
  expected["provenance"] = r.object("provenance").node();
  compare_recorded(doc, expected, "summary", rel_tol, source, report.mismatches);
  report.summary = std::to_string(runs.size()) + " of " + std::to_string(job.seeds.size()) +
                   " seeds, each result reproduced and the summary recomputed";
  return report;
}

namespace {

/// The scenarios of a pareto job for a verify run with `threads`.
struct ParetoSets {
  ScenarioSet set;
  std::optional<ScenarioSet> held;
  ParetoSets(const ParetoJob& job, const std::string& source, int threads)
      : set(job.scenarios, CostWeights{}, Aggregation::mean, source, threads) {
    if (!job.held_out.empty()) held.emplace(job.held_out, CostWeights{}, Aggregation::mean, source + " (held out)", threads);
  }
};

ParetoPoint evaluate_point(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set,
                           const JsonReader& point) {
  const Eigen::VectorXd x = parameters_from_json(point.object("parameters"), space);
  return pareto_point(job, x, set.evaluate(space.apply(x)));
}

}  // namespace

VerifyReport verify_pareto_result(const json& doc, const std::string& source, double rel_tol, int threads) {
  const JsonReader r(doc, source);
  const ParetoJob job = pareto_job_from_json(r.object("job").node(), source + " (job)");
  const ParetoSets sets(job, source, threads);
  const json& controllers = r.array("controllers");
  if (controllers.size() > job.spaces.size())
    fail(source, "controllers", "has more entries than the job has controllers", std::to_string(controllers.size()));
  const bool interrupted = r.get_bool("interrupted");
  VerifyReport report;
  std::vector<ControllerFront> fronts;
  std::size_t points = 0;
  for (std::size_t k = 0; k < controllers.size(); ++k) {
    const JsonReader c(controllers[k], source, "controllers[" + std::to_string(k) + "]");
    const GainsSpace& space = job.spaces[k];
    ControllerFront cf;
    cf.generations = static_cast<int>(c.get_integer_in("generations", 0, 0, job.search.generations));
    cf.evaluations = static_cast<long>(c.get_integer_in("evaluations", 0, 0, 1000000000000LL));
    const json& front = c.array("front");
    std::vector<Gains> gains;
    for (std::size_t i = 0; i < front.size(); ++i) {
      const JsonReader p(front[i], source, c.field("front") + "[" + std::to_string(i) + "]");
      cf.front.push_back(evaluate_point(job, space, sets.set, p));
      gains.push_back(space.apply(cf.front.back().x));
    }
    if (sets.held && !gains.empty()) cf.held_out = sets.held->evaluate(gains);
    // a front holds no dominated point (judged on the objectives as they are now)
    for (std::size_t i = 0; i < cf.front.size(); ++i)
      for (std::size_t j = 0; j < cf.front.size(); ++j)
        if (i != j && cf.front[j].feasible && dominates(cf.front[j].objectives, cf.front[i].objectives))
          report.mismatches.push_back(c.field("front") + "[" + std::to_string(i) + "]: dominated by point " +
                                      std::to_string(j) + " of the same front");
    cf.paper = pareto_point(job, space.extract(space.base()), sets.set.evaluate(space.base()));
    // the levels are derived from the front again (a run at other levels checks another claim);
    // an unfinished front has none
    const json& eps = c.array("epsilon");
    const std::vector<double> levels = epsilon_levels(job, cf.front);
    if ((!eps.empty() || !interrupted) && eps.size() != levels.size())
      report.mismatches.push_back(c.field("epsilon") + ": recorded " + std::to_string(eps.size()) +
                                  " levels, the job and the front give " + std::to_string(levels.size()));
    for (std::size_t i = 0; i < eps.size(); ++i) {
      const JsonReader e(eps[i], source, c.field("epsilon") + "[" + std::to_string(i) + "]");
      EpsilonResult er;
      er.eps = i < levels.size() ? levels[i] : e.get_number("eps");
      er.found = e.get_bool("found");
      er.evaluations = static_cast<long>(e.get_integer_in("evaluations", 0, 0, 100000000));
      if (er.found) er.point = evaluate_point(job, space, sets.set, e.object("point"));
      cf.epsilon.push_back(er);
    }
    points += cf.front.size();
    fronts.push_back(std::move(cf));
  }
  std::vector<ParetoMark> marks;
  std::vector<ParetoPoint> mark_points;
  const json& jm = r.array("marks");
  for (std::size_t i = 0; i < jm.size(); ++i) {
    const JsonReader m(jm[i], source, "marks[" + std::to_string(i) + "]");
    marks.push_back({m.get_string("label"), gains_from_json(m.object("gains").node(), source + " (" + m.field("gains") + ")")});
    mark_points.push_back(pareto_point(job, Eigen::VectorXd(), sets.set.evaluate(marks.back().gains)));
  }
  json expected = pareto_result_json(job, fronts, marks, mark_points);
  if (!interrupted && controllers.size() != job.spaces.size())
    report.mismatches.push_back("controllers: a complete result has " + std::to_string(controllers.size()) +
                                " of the job's " + std::to_string(job.spaces.size()) + " controllers");
  expected["interrupted"] = interrupted;
  expected["threads"] = r.get_integer_in("threads", 1, 1, 1024);
  const JsonReader timings = r.object("timings");
  timings.allow_keys({"seconds"});
  if (timings.get_number("seconds") < 0) fail(source, timings.field("seconds"), "must be >= 0", timings.get_number("seconds"));
  expected["timings"] = timings.node();
  expected["provenance"] = r.object("provenance").node();
  compare_recorded(doc, expected, "result", rel_tol, source, report.mismatches);
  report.summary = std::to_string(controllers.size()) + " fronts, " + std::to_string(points) +
                   " points evaluated again, hypervolumes and dominance recomputed";
  return report;
}

VerifyReport verify_picked_point(const json& doc, const std::string& source, double rel_tol, int threads) {
  const JsonReader r(doc, source);
  const JsonReader from = r.object("pareto");
  const ParetoJob job = pareto_job_from_json(from.object("job").node(), source + " (pareto.job)");
  const std::string controller = r.get_string("controller");
  const GainsSpace* space = nullptr;
  for (const GainsSpace& s : job.spaces)
    if (controller == s.law().name) space = &s;
  if (!space) fail(source, "controller", "is not one of the pareto job's controllers", "\"" + controller + "\"");
  const ParetoSets sets(job, source, threads);
  const JsonReader point = r.object("point");
  const ParetoPoint p = evaluate_point(job, *space, sets.set, point);
  std::optional<CostBreakdown> held;
  if (sets.held) held = sets.held->evaluate(space->apply(p.x));
  json expected_point = pareto_point_json(job, *space, p, held ? &*held : nullptr);
  expected_point["index"] = point.get_integer_in("index", 0, 0, 100000000);
  json expected = doc;  // the rest is where it came from: checked for form above
  expected["tuned"] = expected_point.at("gains");
  expected["point"] = expected_point;
  expected["index"] = expected_point.at("index");
  VerifyReport report;
  compare_recorded(doc, expected, "pick", rel_tol, source, report.mismatches);
  report.summary = controller + " point " + std::to_string(expected_point.at("index").get<long>()) +
                   " evaluated again on " + std::to_string(sets.set.size()) + " scenarios";
  return report;
}

VerifyReport verify_result(const json& doc, const std::string& source, double rel_tol, int threads) {
  const std::string study = doc.is_object() && doc.contains("study") && doc.at("study").is_string()
                                ? doc.at("study").get<std::string>() : "";
  if (study.empty()) return verify_tuned_result(doc, source, rel_tol, threads);
  if (study == "seeds") return verify_seed_summary(doc, source, rel_tol, threads);
  if (study == "pareto") return verify_pareto_result(doc, source, rel_tol, threads);
  if (study == "pick") return verify_picked_point(doc, source, rel_tol, threads);
  fail(source, "study", "is an unknown kind of result (seeds, pareto, pick or none)", format_json(doc.at("study")));
}

}  // namespace smctune
