#include "smctune/tuning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <ceres/version.h>
#include <nlopt.hpp>

#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/provenance.hpp"
#include "smctune/fields.hpp"
#include "smctune/ranks.hpp"
#include "smctune/sample.hpp"

namespace smctune {

using nlohmann::json;

void check_run_options(int threads, long checkpoint_every, const std::string& out_dir, const Where& at) {
  if (threads < 0 || threads > 1024) (at / "threads").fail("must be in [0, 1024]", std::to_string(threads));
  if (checkpoint_every < 1 || checkpoint_every > kMaxEvaluations)
    (at / "checkpoint_every").fail("must be in [1, " + std::to_string(kMaxEvaluations) + "]", std::to_string(checkpoint_every));
  check_relative_folder(out_dir, at / "out_dir");
}

void read_value(const json& v, const Where& at, StartGains& out) {
  if (v.is_object()) {
    Gains g;
    read_value(v, at, g);
    out.gains = std::move(g);
  } else {
    if (!v.is_string()) at.fail("must be \"paper\", a gains file or a gains object", format_json(v));
    out.file = v.get<std::string>();
    out.gains.reset();
  }
}

json write_value(const StartGains& s) { return s.gains ? write_value(*s.gains) : json(s.file); }

namespace {

Gains start_gains(const StartGains& s, const LawDescriptor& law, const Where& at) {
  if (s.gains) {
    s.gains->validate(at);
    return *s.gains;
  }
  if (s.file == "paper") return paper_gains(law);
  try {
    return load_gains(s.file, catalogue(at));
  } catch (const InputError& e) {
    at.fail(std::string("cannot use this gains file: ") + e.what(), "\"" + s.file + "\"");
  }
}

}  // namespace

JobConfig resolve_job(const JobSpec& s, const Where& at) {
  JobConfig j;
  j.source = at.file();
  j.name = s.name;
  check_file_name(j.name, at / "name");
  const LawDescriptor& law = find_law(s.controller, at / "controller");
  const Gains start = start_gains(s.start, law, at / "start");
  if (&start.law() != &law) (at / "start").fail("gains are for another controller", start.name());
  j.cost = s.cost;
  j.cost.validate(at / "cost");
  const ScenarioArm arm = scenario_arm(j.cost.scenarios, catalogue(at), at / "cost" / "scenarios");
  j.space = resolve_space(s.space, start, at / "space", slowest_period(j.cost.scenarios, catalogue(at)), arm.joints,
                          arm.authority ? &*arm.authority : nullptr);
  if (s.pipeline.empty()) (at / "pipeline").fail("must list at least one stage", "[]");
  for (std::size_t i = 0; i < s.pipeline.size(); ++i) {
    const Where stage = (at / "pipeline")[i];
    s.pipeline[i].validate(stage);
    if (s.pipeline[i].algorithm == Algorithm::ceres && j.cost.aggregation != Aggregation::mean)
      (stage / "algorithm")
          .fail("ceres minimises a sum of squares (the mean cost); use an NLopt stage with \"aggregation\": \"" +
                    std::string(to_string(j.cost.aggregation)) + "\"",
                "\"ceres\"");
    if (uses_exact_derivatives(s.pipeline[i])) {
      if (j.space.size() > kMaxTangentDirections)
        (at / "space")
            .fail("tunes " + std::to_string(j.space.size()) + " parameters; exact derivatives follow at most " +
                      std::to_string(kMaxTangentDirections),
                  std::to_string(j.space.size()));
      check_tangent(j.cost, catalogue(at), at / "cost");
    }
  }
  j.pipeline = s.pipeline;
  if (s.seeds) {
    const std::vector<std::uint64_t>& seeds = *s.seeds;
    if (seeds.empty() || seeds.size() > kMaxSeeds)
      (at / "seeds").fail("must list 1 to " + std::to_string(kMaxSeeds) + " seeds", format_json(json(seeds)));
    check_unique(seeds, at / "seeds");
    j.seeds = seeds;
  }
  j.threads = s.threads;
  j.checkpoint_every = s.checkpoint_every;
  j.out_dir = s.out_dir.value_or(j.out_dir);
  check_run_options(j.threads, j.checkpoint_every, j.out_dir, at);
  if (s.snap_max_odd < 3 || s.snap_max_odd > 199) (at / "snap_max_odd").fail("must be in [3, 199]", std::to_string(s.snap_max_odd));
  j.snap_max_odd = s.snap_max_odd;
  return j;
}

JobConfig job_from_json(const json& doc, const Where& at) {
  JobSpec spec;
  read_fields(doc, at, spec);
  return resolve_job(spec, at);
}

json to_json(const JobConfig& j) {
  JobSpec s;
  s.name = j.name;
  s.controller = j.space.law().name;
  s.start.gains = j.space.base();
  s.space = space_spec(j.space);
  s.cost = j.cost;
  s.pipeline = j.pipeline;
  if (!j.seeds.empty()) s.seeds = j.seeds;
  s.threads = j.threads;
  s.checkpoint_every = j.checkpoint_every;
  s.snap_max_odd = j.snap_max_odd;
  return to_json_fields(s);
}

json to_json(const Checkpoint& c) { return to_json_fields(c); }

Checkpoint checkpoint_from_json(const json& node, const Where& at) { return read_record<Checkpoint>(node, at); }

void Checkpoint::validate(const Where& at) const {
  if (stage < 0) (at / "stage").fail("must be >= 0", stage);
  if (stage_evaluations < 0 || evaluations < stage_evaluations)
    (at / "stage_evaluations").fail("must be in [0, evaluations]", static_cast<double>(stage_evaluations));
  for (Eigen::Index i = 0; i < best_u.size(); ++i)
    if (!(best_u[i] >= 0 && best_u[i] <= 1)) (at / "best_u")[static_cast<std::size_t>(i)].fail("must be in [0, 1]", best_u[i]);
  for (std::size_t i = 0; i < stages_done.size(); ++i) stages_done[i].validate((at / "stages_done")[i]);
}

std::map<std::string, double> parameter_values(const GainsSpace& space, const Eigen::VectorXd& x) {
  std::map<std::string, double> values;
  for (int i = 0; i < space.size(); ++i) values[space.space().parameters()[static_cast<std::size_t>(i)].name] = x[i];
  return values;
}

Eigen::VectorXd parameters_from_values(const std::map<std::string, double>& values, const GainsSpace& space,
                                       const Where& at) {
  const std::vector<Parameter>& params = space.space().parameters();
  for (const auto& value : values)
    if (std::none_of(params.begin(), params.end(), [&](const Parameter& p) { return p.name == value.first; }))
      (at / value.first).fail("is not a parameter of the job's space", value.second);
  Eigen::VectorXd x(space.size());
  for (int i = 0; i < space.size(); ++i) {
    const std::string& name = params[static_cast<std::size_t>(i)].name;
    const auto it = values.find(name);
    if (it == values.end()) (at / name).fail("is required", "nothing");
    x[i] = it->second;
  }
  return x;
}

void StageRecord::validate(const Where& at) const {
  if (stage < 0) (at / "stage").fail("must be >= 0", stage);
  if (evaluations < 0 || evaluations > kMaxEvaluations)
    (at / "evaluations").fail("must be in [0, " + std::to_string(kMaxEvaluations) + "]", std::to_string(evaluations));
  if (!(seconds >= 0)) (at / "seconds").fail("must be >= 0", seconds);
}

std::vector<OnBound> on_bounds(const GainsSpace& space, const Eigen::VectorXd& x) {
  std::vector<OnBound> list;
  const Eigen::VectorXd u = space.space().to_unit(x);
  for (int i = 0; i < space.size(); ++i) {
    const Parameter& p = space.space().parameters()[static_cast<std::size_t>(i)];
    if (u[i] > kOnBound && u[i] < 1 - kOnBound) continue;
    const bool lower = u[i] <= kOnBound;
    list.push_back({p.name, lower ? "lower" : "upper", x[i], lower ? p.lower : p.upper,
                    lower ? p.lower_reason : p.upper_reason});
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

std::optional<ScenarioSet> held_out_set(const JobConfig& job, int threads) {
  if (job.cost.held_out.empty()) return std::nullopt;
  return ScenarioSet(job.cost.held_out, job.cost.weights, job.cost.aggregation, job.source + " (held out)", threads);
}

void evaluate_outcome(const JobConfig& job, const ScenarioSet& set, const std::optional<ScenarioSet>& held,
                      JobOutcome& out) {
  const GainsSpace& space = job.space;
  out.best_x = space.extract(out.tuned);
  out.after = set.evaluate(out.tuned);
  if (auto [snapped, note] = snap_odd_ratios(space, out.tuned, job.snap_max_odd); !note.empty()) {
    out.snapped = snapped;
    out.snapped_cost = set.evaluate(snapped);
    out.snapped_note = note;
  }
  if (held) {
    out.held_out_before = held->evaluate(out.start);
    out.held_out_after = held->evaluate(out.tuned);
  }
}

namespace {

/// Where a run starts: the start gains before any stage, or the checkpoint it resumes (which must
/// fit the job's space and pipeline).
Checkpoint first_checkpoint(const JobConfig& job, const JobOutcome& out, const std::optional<Checkpoint>& resume) {
  const GainsSpace& space = job.space;
  Checkpoint cp;
  cp.best_u = space.space().to_unit(space.extract(out.start));  // in the box: the space checks it
  cp.best_cost = out.before.total;
  if (!resume) return cp;
  cp = *resume;
  if (cp.best_u.size() != space.size())
    throw InputError("checkpoint: best_u has " + std::to_string(cp.best_u.size()) + " entries, the space has " +
                     std::to_string(space.size()));
  if (cp.stage > static_cast<int>(job.pipeline.size()))
    throw InputError("checkpoint: stage " + std::to_string(cp.stage) + " is beyond the pipeline's " +
                     std::to_string(job.pipeline.size()) + " stages");
  return cp;
}

}  // namespace

JobOutcome run_job(const JobConfig& job, JobHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const GainsSpace& space = job.space;
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, job.source, job.threads);
  const std::optional<ScenarioSet> held = held_out_set(job, job.threads);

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
  // exact derivatives by forward sensitivities (docs/GRADIENTS.md), in unit coordinates
  const auto tangent_at = [&](const Eigen::VectorXd& u, CostTangent& t) {
    return set.tangent(space.apply(space.space().from_unit(u)), space.unit_tangent(u), t);
  };
  obj.residual_jacobian = [&](const Eigen::VectorXd& u, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    CostTangent t;
    set.residuals(tangent_at(u, t), r);
    J = t.residuals;
  };
  obj.parts_count = static_cast<int>(set.size());
  obj.parts_counted = static_cast<int>(set.counted_scenarios());
  obj.parts = [&](const Eigen::VectorXd& u, Eigen::VectorXd& c, Eigen::MatrixXd& G) {
    CostTangent t;
    const CostBreakdown b = tangent_at(u, t);
    c.resize(obj.parts_count);
    for (int i = 0; i < obj.parts_count; ++i) c[i] = b.scenarios[static_cast<std::size_t>(i)].total;
    G = t.scenario_totals;
    return b.total;
  };

  JobOutcome out;
  out.start = space.base();
  out.before = set.evaluate(out.start);

  Checkpoint cp = first_checkpoint(job, out, hooks.resume);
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
    cp.stages_done.push_back({s, opt.algorithm, spent + r.evaluations, r.seconds, cp.best_cost,
                              parameter_values(space, space.space().from_unit(cp.best_u)), r.termination,
                              r.local_minimum, r.interrupted});
    if (r.interrupted) break;
    cp.stage = s + 1;
    cp.stage_evaluations = 0;
    if (hooks.on_checkpoint) hooks.on_checkpoint(cp);
  }
  out.search_seconds = seconds_offset + since();
  out.evaluations = cp.evaluations;
  out.stages = cp.stages_done;
  out.tuned = space.apply(space.space().from_unit(cp.best_u));

  evaluate_outcome(job, set, held, out);
  out.total_seconds = seconds_offset + since();
  return out;
}

json optimiser_versions() {
  return {{"nlopt", std::to_string(nlopt::version_major()) + "." + std::to_string(nlopt::version_minor()) +
                        "." + std::to_string(nlopt::version_bugfix())},
          {"ceres", CERES_VERSION_STRING}};
}

TunedResult tuned_result(const JobConfig& job, const JobOutcome& o, int threads) {
  TunedResult r;
  r.tuned = o.tuned;
  r.start = o.start;
  r.tuned_parameters = parameter_values(job.space, o.best_x);
  r.on_bounds = on_bounds(job.space, o.best_x);
  r.interrupted = o.interrupted;
  r.cost = {to_json(o.before), to_json(o.after), o.before.total > 0 ? 1 - o.after.total / o.before.total : 0.0};
  r.job = to_json(job);
  r.stages = o.stages;
  r.evaluations = o.evaluations;
  r.threads = threads;
  r.ranks = rank_count();
  r.timings = {o.search_seconds, o.total_seconds};
  r.provenance = result_provenance();
  // what each sampled scenario drew (the job holds the blocks, which expand to these again)
  const json drawn = sample_draws_json(job.cost.scenarios), drawn_held = sample_draws_json(job.cost.held_out);
  if (!drawn.empty() || !drawn_held.empty()) r.samples = json{{"scenarios", drawn}, {"held_out", drawn_held}};
  if (o.snapped) r.snapped = TunedResult::Snapped{*o.snapped, o.snapped_note, o.snapped_cost->total, to_json(*o.snapped_cost)};
  if (!job.cost.held_out.empty())
    r.held_out = TunedResult::HeldOut{
        to_json(o.held_out_before), to_json(o.held_out_after), o.held_out_after.total - o.after.total,
        o.held_out_before.total > 0 ? 1 - o.held_out_after.total / o.held_out_before.total : 0.0};
  return r;
}

namespace {

double total_of(const json& breakdown, const Where& at) {
  double total = 0;
  if (!breakdown.is_object() || !breakdown.contains("total")) (at / "total").fail("is required", "nothing");
  read_value(breakdown.at("total"), at / "total", total);
  return total;
}

}  // namespace

double TunedResult::cost_after(const Where& at) const { return total_of(cost.after, at / "cost" / "after"); }

std::optional<double> TunedResult::held_out_after(const Where& at) const {
  if (!held_out) return std::nullopt;
  return total_of(held_out->after, at / "held_out" / "after");
}

json result_provenance() {
  json prov = provenance();
  const json versions = optimiser_versions();  // (a temporary's items() would dangle)
  for (const auto& item : versions.items()) prov["libraries"][item.key()] = item.value();
  return prov;
}

json result_json(const JobConfig& job, const JobOutcome& o, int threads) { return to_json_fields(tuned_result(job, o, threads)); }

void TunedResult::validate(const Where& at) const {
  if (threads < 1 || threads > 1024) (at / "threads").fail("must be in [1, 1024]", std::to_string(threads));
  if (ranks && *ranks < 1) (at / "ranks").fail("must be >= 1", std::to_string(*ranks));
  if (!provenance.is_object()) (at / "provenance").fail("must be an object", format_json(provenance));
  if (!(timings.search_seconds >= 0)) (at / "timings" / "search_seconds").fail("must be >= 0", timings.search_seconds);
  if (!(timings.total_seconds >= 0)) (at / "timings" / "total_seconds").fail("must be >= 0", timings.total_seconds);
  for (std::size_t i = 0; i < stages.size(); ++i) stages[i].validate((at / "stages")[i]);
  if (evaluations < 0) (at / "evaluations").fail("must be >= 0", std::to_string(evaluations));
}

}  // namespace smctune
