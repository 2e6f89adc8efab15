#include "smctune/tuning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <ceres/version.h>
#include <nlopt.hpp>

#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"
#include "smctune/provenance.hpp"
#include "smctune/fields.hpp"
#include "smctune/ranks.hpp"
#include "smctune/sample.hpp"

namespace smctune {

using nlohmann::json;

JobConfig job_from_json(const json& doc, const std::string& source) {
  const JsonReader r(doc, source);
  r.allow_keys({"name", "controller", "start", "space", "cost", "pipeline", "seeds", "threads",
                "checkpoint_every", "snap_max_odd", "out_dir", "note"});
  JobConfig j;
  j.source = source;
  j.name = r.get_string("name", j.name);
  check_file_name(j.name, r.where("name"));
  const LawDescriptor& law = find_law(r.get_string("controller", "smc-ierl"), r.where("controller"));
  // start: "paper", a gains file or tuned result, or a gains object written inline
  Gains start = paper_gains(law);
  if (r.has("start") && r.node().at("start").is_object()) {
    start = gains_from_json(r.node().at("start"), source + " (start)");
  } else if (const std::string name = r.get_string("start", "paper"); name != "paper") {
    try {
      const json g = read_json_file(name);
      start = gains_from_json(g.is_object() && g.contains("tuned") ? g.at("tuned") : g, name);
    } catch (const InputError& e) {
      fail(source, "start", std::string("cannot use this gains file: ") + e.what(), "\"" + name + "\"");
    }
  }
  if (&start.law() != &law) fail(source, "start", "gains are for another controller", start.name());
  j.cost = cost_spec_from_json(r.node().contains("cost") ? r.node().at("cost") : json(), r.where("cost"));
  j.space = gains_space_from_json(r.has("space") ? r.node().at("space") : json::object(), start, r.where("space"),
                                  slowest_period(j.cost.scenarios));
  const json& stages = r.array("pipeline");
  if (stages.empty()) fail(source, "pipeline", "must list at least one stage", "[]");
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const Where at = r.where("pipeline")[i];
    j.pipeline.push_back(read_config(stages[i], at, StageOptions{}));
    if (j.pipeline.back().algorithm == Algorithm::ceres && j.cost.aggregation != Aggregation::mean)
      (at / "algorithm")
          .fail("ceres minimises a sum of squares (the mean cost); use an NLopt stage with \"aggregation\": \"" +
                    std::string(to_string(j.cost.aggregation)) + "\"",
                "\"ceres\"");
  }
  if (r.has("seeds")) {
    const json& a = r.array("seeds");
    if (a.empty() || a.size() > kMaxSeeds)
      fail(source, "seeds", "must list 1 to " + std::to_string(kMaxSeeds) + " seeds", format_json(a));
    for (std::size_t i = 0; i < a.size(); ++i) {
      const Where at = r.where("seeds")[i];
      const std::uint64_t seed = read_unsigned(a[i], at);
      if (std::find(j.seeds.begin(), j.seeds.end(), seed) != j.seeds.end()) at.fail("is listed twice", std::to_string(seed));
      j.seeds.push_back(seed);
    }
  }
  j.threads = static_cast<int>(r.get_integer_in("threads", j.threads, 0, 1024));  // 0: all cores
  j.checkpoint_every = static_cast<long>(
      r.get_integer_in("checkpoint_every", j.checkpoint_every, 1, std::numeric_limits<long>::max()));
  j.snap_max_odd = static_cast<int>(r.get_integer_in("snap_max_odd", j.snap_max_odd, 3, 199));
  j.out_dir = r.get_string("out_dir", j.out_dir);
  check_relative_folder(j.out_dir, r.where("out_dir"));
  return j;
}

json to_json(const JobConfig& j) {
  json stages = json::array();
  for (const StageOptions& s : j.pipeline) stages.push_back(to_json_fields(s));
  json out = {{"name", j.name},
          {"controller", j.space.law().name},
          {"start", to_json(j.space.base())},
          {"space", to_json(j.space)},
          {"cost", to_json(j.cost)},
          {"pipeline", stages},
          {"threads", j.threads},
          {"checkpoint_every", j.checkpoint_every},
          {"snap_max_odd", j.snap_max_odd}};
  if (!j.seeds.empty()) out["seeds"] = j.seeds;
  return out;
}

json to_json(const Checkpoint& c) { return to_json_fields(c); }

Checkpoint checkpoint_from_json(const json& node, const std::string& source) {
  Checkpoint c;
  const Where at(source, "checkpoint");
  read_fields(node, at, c, Presence::required);
  c.validate(at);
  return c;
}

void Checkpoint::validate(const Where& at) const {
  if (stage < 0) (at / "stage").fail("must be >= 0", stage);
  if (stage_evaluations < 0 || evaluations < stage_evaluations)
    (at / "stage_evaluations").fail("must be in [0, evaluations]", static_cast<double>(stage_evaluations));
  for (Eigen::Index i = 0; i < best_u.size(); ++i)
    if (!(best_u[i] >= 0 && best_u[i] <= 1)) (at / "best_u")[static_cast<std::size_t>(i)].fail("must be in [0, 1]", best_u[i]);
}

json parameters_json(const GainsSpace& space, const Eigen::VectorXd& x) {
  json j = json::object();
  for (int i = 0; i < space.size(); ++i) j[space.space().parameters()[i].name] = x[i];
  return j;
}

json on_bounds_json(const GainsSpace& space, const Eigen::VectorXd& x) {
  json list = json::array();
  const Eigen::VectorXd u = space.space().to_unit(x);
  for (int i = 0; i < space.size(); ++i) {
    const Parameter& p = space.space().parameters()[static_cast<std::size_t>(i)];
    if (u[i] > kOnBound && u[i] < 1 - kOnBound) continue;
    const bool lower = u[i] <= kOnBound;
    list.push_back({{"parameter", p.name},
                    {"bound", lower ? "lower" : "upper"},
                    {"value", x[i]},
                    {"limit", lower ? p.lower : p.upper},
                    {"reason", lower ? p.lower_reason : p.upper_reason}});
  }
  return list;
}

std::string improving_move(const JobConfig& job, const ScenarioSet& set, const Eigen::VectorXd& x, double step,
                           double tolerance) {
  const GainsSpace& space = job.space;
  const Eigen::VectorXd u = space.space().to_unit(x);
  const double cost = set.evaluate(space.apply(x)).total;
  const double below = cost - tolerance * std::abs(cost);  // an improvement beyond round-off
  const auto cost_at = [&](const Eigen::VectorXd& v) {
    return set.evaluate(space.apply(space.space().from_unit(v))).total;
  };
  for (int i = 0; i < space.size(); ++i)
    for (const double sign : {1.0, -1.0}) {
      Eigen::VectorXd v = u;
      v[i] = std::clamp(u[i] + sign * step, 0.0, 1.0);
      if (v[i] == u[i]) continue;
      if (const double c = cost_at(v); c < below)
        return "a step of " + format_value(sign * step) + " in " + space.space().parameters()[static_cast<std::size_t>(i)].name +
               " lowers the cost from " + format_value(cost) + " to " + format_value(c);
    }
  for (const Eigen::VectorXd& v : snapped_exponent_candidates(space, u, job.snap_max_odd))
    if (const double c = cost_at(v); c < below)
      return "snapped exponents lower the cost from " + format_value(cost) + " to " + format_value(c);
  return "";
}

void evaluate_outcome(const JobConfig& job, const ScenarioSet& set, JobOutcome& out) {
  const GainsSpace& space = job.space;
  out.best_x = space.extract(out.tuned);
  out.after = set.evaluate(out.tuned);
  if (auto [snapped, note] = snap_odd_ratios(space, out.tuned, job.snap_max_odd); !note.empty()) {
    out.snapped = snapped;
    out.snapped_cost = set.evaluate(snapped);
    out.snapped_note = note;
  }
  if (!job.cost.held_out.empty()) {
    const ScenarioSet held(job.cost.held_out, job.cost.weights, job.cost.aggregation,
                           job.source + " (held out)", job.threads);
    out.held_out_before = held.evaluate(out.start);
    out.held_out_after = held.evaluate(out.tuned);
  }
}

JobOutcome run_job(const JobConfig& job, JobHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const GainsSpace& space = job.space;
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, job.source, job.threads);

  // run_stage hands the objective points inside the unit box (it clamps Ceres' steps)
  const auto evaluate_at = [&](const Eigen::VectorXd& u) {
    return set.evaluate(space.apply(space.space().from_unit(u)));
  };
  Objective obj;
  obj.dim = space.size();
  obj.cost = [&](const Eigen::VectorXd& u) { return evaluate_at(u).total; };
  obj.residual_count = set.residual_count();
  obj.residuals = [&](const Eigen::VectorXd& u, Eigen::VectorXd& r) { set.residuals(evaluate_at(u), r); };
  obj.candidates = [&](const Eigen::VectorXd& u) {
    return snapped_exponent_candidates(space, u, job.snap_max_odd);
  };

  JobOutcome out;
  out.start = space.base();
  out.before = set.evaluate(out.start);

  Checkpoint cp;
  cp.best_u = space.space().to_unit(space.extract(out.start));  // in the box: the space checks it
  cp.best_cost = out.before.total;
  if (hooks.resume) {
    cp = *hooks.resume;
    if (cp.best_u.size() != space.size())
      throw InputError("checkpoint: best_u has " + std::to_string(cp.best_u.size()) +
                       " entries, the space has " + std::to_string(space.size()));
    if (cp.stage > static_cast<int>(job.pipeline.size()))
      throw InputError("checkpoint: stage " + std::to_string(cp.stage) + " is beyond the pipeline's " +
                       std::to_string(job.pipeline.size()) + " stages");
  }
  const double seconds_offset = cp.seconds;

  for (int s = cp.stage; s < static_cast<int>(job.pipeline.size()); ++s) {
    StageOptions opt = job.pipeline[s];
    const long spent = s == cp.stage ? cp.stage_evaluations : 0;
    if (spent > 0) {  // resumed mid-stage: continue with what is left, new draws (not a replay)
      opt.max_evaluations = std::max(1L, opt.max_evaluations - spent);
      opt.seed += static_cast<std::uint64_t>(spent);
    }
    cp.stage = s;
    cp.stage_evaluations = spent;
    SearchMonitor mon;
    mon.stop = hooks.stop;
    mon.evaluations_before = cp.evaluations;
    mon.stage = s;
    mon.seconds_before = seconds_offset + since();
    mon.on_evaluation = [&](const Evaluation& e) {
      ++cp.stage_evaluations;
      cp.evaluations = e.index;
      cp.seconds = seconds_offset + since();
      if (e.cost < cp.best_cost) {  // every evaluated point passes here: the best so far
        cp.best_cost = e.cost;
        cp.best_u = e.u;
      }
      if (hooks.on_evaluation) hooks.on_evaluation(e, space.space().from_unit(e.u));
      if (hooks.on_checkpoint && e.index % job.checkpoint_every == 0) hooks.on_checkpoint(cp);
    };
    const StageResult r = run_stage(obj, opt, cp.best_u, mon);
    if (r.interrupted) {  // the checkpoint a resume needs: this stage, unfinished, and the best so far
      if (hooks.on_checkpoint) hooks.on_checkpoint(cp);
      out.interrupted = true;
    }
    // the best so far after the stage (each stage starts from it, so it is the stage's best
    // unless the stage stopped before evaluating anything); evaluations of every session
    cp.stages_done.push_back({{"stage", s},
                              {"algorithm", to_string(opt.algorithm)},
                              {"evaluations", spent + r.evaluations},
                              {"seconds", r.seconds},
                              {"best_cost", cp.best_cost},
                              {"best_parameters", parameters_json(space, space.space().from_unit(cp.best_u))},
                              {"termination", r.termination},
                              {"local_minimum", r.local_minimum},
                              {"interrupted", r.interrupted}});
    if (r.interrupted) break;
    cp.stage = s + 1;
    cp.stage_evaluations = 0;
    if (hooks.on_checkpoint) hooks.on_checkpoint(cp);
  }
  out.search_seconds = seconds_offset + since();
  out.evaluations = cp.evaluations;
  out.stages = cp.stages_done;
  out.tuned = space.apply(space.space().from_unit(cp.best_u));

  evaluate_outcome(job, set, out);
  out.total_seconds = seconds_offset + since();
  return out;
}

json optimiser_versions() {
  return {{"nlopt", std::to_string(nlopt::version_major()) + "." + std::to_string(nlopt::version_minor()) +
                        "." + std::to_string(nlopt::version_bugfix())},
          {"ceres", CERES_VERSION_STRING}};
}

json result_json(const JobConfig& job, const JobOutcome& o, int threads) {
  json prov = provenance();
  const json versions = optimiser_versions();
  prov["libraries"]["nlopt"] = versions.at("nlopt");
  prov["libraries"]["ceres"] = versions.at("ceres");
  json out = {{"tuned", to_json(o.tuned)},
              {"tuned_parameters", parameters_json(job.space, o.best_x)},
              {"on_bounds", on_bounds_json(job.space, o.best_x)},
              {"start", to_json(o.start)},
              {"interrupted", o.interrupted},
              {"cost", {{"before", to_json(o.before)}, {"after", to_json(o.after)},
                        {"improvement", o.before.total > 0 ? 1 - o.after.total / o.before.total : 0.0}}},
              {"job", to_json(job)},
              {"stages", o.stages},
              {"evaluations", o.evaluations},
              {"threads", threads},
              {"ranks", rank_count()},
              {"timings", {{"search_seconds", o.search_seconds}, {"total_seconds", o.total_seconds}}},
              {"provenance", prov}};
  // what each sampled scenario drew (the job holds the blocks, which expand to these again)
  const json drawn = sample_draws_json(job.cost.scenarios), drawn_held = sample_draws_json(job.cost.held_out);
  if (!drawn.empty() || !drawn_held.empty()) out["samples"] = {{"scenarios", drawn}, {"held_out", drawn_held}};
  if (o.snapped) {
    out["snapped"] = {{"gains", to_json(*o.snapped)}, {"note", o.snapped_note},
                      {"cost", o.snapped_cost->total}, {"breakdown", to_json(*o.snapped_cost)}};
  }
  if (!job.cost.held_out.empty()) {
    const double tuned_gap = o.held_out_after.total - o.after.total;
    out["held_out"] = {{"before", to_json(o.held_out_before)},
                       {"after", to_json(o.held_out_after)},
                       {"generalisation_gap", tuned_gap},
                       {"improvement",
                        o.held_out_before.total > 0 ? 1 - o.held_out_after.total / o.held_out_before.total : 0.0}};
  }
  return out;
}

}  // namespace smctune
