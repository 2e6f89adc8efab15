#include "smctune/cost.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <map>
#include <stdexcept>

#include <omp.h>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/ranks.hpp"
#include "smctune/sample.hpp"

namespace smctune {

using nlohmann::json;

std::string ScenarioSpec::label() const {
  if (sample) return experiment + "/sample=" + std::to_string(sample_index) + "@" + std::to_string(sample->seed);
  std::string s = experiment;
  if (disturbance) s += *disturbance ? "/disturbed" : "/undisturbed";
  if (disturbance_seed) s += "/seed=" + std::to_string(*disturbance_seed);
  if (noise_seed) s += "/noise=" + std::to_string(*noise_seed);
  if (duration) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "/T=%gs", *duration);
    s += buf;
  }
  if (loop) s += "/loop=" + (loop->name.empty() ? std::string("inline") : loop->name);
  if (plant) {
    s += "/plant=" + plant->params;
    if (plant->mass_scale != 1) s += "*" + std::to_string(plant->mass_scale).substr(0, 5);
    if (plant->payload) s += "+payload";
    if (plant->armature) s += "+armature";
    if (plant->friction) s += "+friction";
    if (plant->engine == PlantEngine::mujoco) {
      char buf[48];
      std::snprintf(buf, sizeof buf, "/mujoco-%s@%gs", to_string(plant->mujoco.integrator),
                    plant->mujoco.timestep);
      s += buf;
    }
  }
  return s;
}

void read_value(const json& v, const Where& at, ExperimentField<std::string, std::optional<Experiment>> f) {
  read_named_or_inline(v, at, f.name, f.base, experiment_from_json, load_experiment);
}

json write_value(ExperimentField<const std::string, const std::optional<Experiment>> f) {
  return write_named_or_inline(f.name, f.base);
}

void ScenarioSpec::validate(const Where& at) const {
  if (duration) (at / "duration").check_range(*duration, 0, kMaxDuration, true);
  if (steady_after) (at / "steady_after").check_range(*steady_after, 0, kMaxDuration);
  if (initial_error)
    for (std::size_t i = 0; i < static_cast<std::size_t>(initial_error->size()); ++i)
      (at / "initial_error")[i].check_range((*initial_error)[static_cast<Eigen::Index>(i)], -kPi, kPi);
  if (loop) loop->validate(at / "loop");
}

double slowest_period(const std::vector<ScenarioSpec>& scenarios, const Catalogue& c) {
  double period = 0;
  for (const ScenarioSpec& s : scenarios)
    period = std::max(period, s.base ? s.base->reference.dt : load_experiment(s.experiment, c).reference.dt);
  return period > 0 ? period : kBoundsPeriod;
}

ScenarioArm scenario_arm(const std::vector<ScenarioSpec>& scenarios, const Catalogue& c, const Where& at) {
  ScenarioArm arm;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const ScenarioSpec& s = scenarios[i];
    const Experiment e = s.base ? *s.base : load_experiment(s.experiment, c);
    const int n = e.plant.urdf ? e.plant.urdf->robot().chain.dof() : kDof;
    if (i > 0 && n != arm.joints)
      at[i].fail("is an arm of " + std::to_string(n) + " joints, the scenarios before it " + std::to_string(arm.joints),
                 "\"" + e.name + "\"");
    arm.joints = n;
    if (i == 0 && e.controller_model.urdf) {
      const ChainArmModel model(e.controller_model.resolve_urdf(at[i] / "controller_model"));
      arm.authority = ArmAuthority{model.name(), switching_authority(model, e.reference.q_start)};
    }
  }
  return arm;
}

void read_value(const json& v, const Where& at, ScenarioList<std::vector<ScenarioSpec>> f) {
  if (!v.is_array()) at.fail("must be an array", format_json(v));
  f.list.clear();
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i].is_object() && v[i].contains("sample"))) {
      f.list.push_back(read_config(v[i], at[i], ScenarioSpec{}));
      continue;
    }
    FieldReader entry(v[i], at[i], Presence::optional);  // {"sample": {...}} and no other key
    entry.allow("sample");
    entry.finish();
    const auto spec = std::make_shared<const SampleSpec>(sample_spec_from_json(v[i].at("sample"), at[i] / "sample"));
    for (ScenarioSpec& s : expand_sample(spec, at[i] / "sample")) f.list.push_back(std::move(s));
  }
}

json write_value(ScenarioList<const std::vector<ScenarioSpec>> f) {
  const std::vector<ScenarioSpec>& scenarios = f.list;
  json list = json::array();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const ScenarioSpec& s = scenarios[i];
    if (!s.sample) {
      list.push_back(to_json_fields(s));
      continue;
    }
    list.push_back({{"sample", to_json(*s.sample)}});
    while (i + 1 < scenarios.size() && scenarios[i + 1].sample == s.sample) ++i;  // the block's others
  }
  return list;
}

json scenario_list_json(const std::vector<ScenarioSpec>& scenarios) { return write_value(scenario_list(scenarios)); }

CostSpec cost_spec_from_json(const json& node, const Where& at) { return read_config(node, at, CostSpec{}); }

void CostSpec::validate(const Where& at) const {
  if (scenarios.empty()) (at / "scenarios").fail("must list at least one scenario", "[]");
  weights.validate(at / "weights");
  if (aggregation == Aggregation::cvar) (at / "cvar_alpha").check_range(weights.cvar_alpha, 0, 1, true);
}

void CostWeights::validate(const Where& at) const {
  for (const auto& [key, v] : {std::pair{"tracking", tracking}, {"chattering", chattering}, {"effort", effort},
                               {"saturation", saturation}, {"failure", failure}})
    (at / key).check_range(v, 0, kMaxCostWeight);
  for (const auto& [key, v] : {std::pair{"tracking_scale", tracking_scale}, {"chattering_scale", chattering_scale},
                               {"effort_scale", effort_scale}})
    (at / key).check_range(v, kMinCostScale, kMaxCostScale);
}

json to_json(const CostSpec& c) { return to_json_fields(c); }

std::size_t cvar_count(double alpha, std::size_t n) {
  const double k = std::ceil(alpha * static_cast<double>(n) - 1e-9);  // 0.25 * 64 is 16, not 17
  return std::clamp<std::size_t>(static_cast<std::size_t>(std::max(k, 1.0)), 1, n);
}

json scenario_costs_json(const CostBreakdown& c) { return write_any(c.scenarios); }

json to_json(const CostBreakdown& c) { return to_json_fields(c); }

// ---- evaluation -------------------------------------------------------------------------------

struct ScenarioSet::Prepared {
  std::string label;
  PreparedExperiment px;
  Prepared(std::string l, Experiment e, const Where& at, const Reference* built)
      : label(std::move(l)), px(std::move(e), at, built) {}
};

ScenarioSet::ScenarioSet(const std::vector<ScenarioSpec>& specs, const CostWeights& weights,
                         Aggregation aggregation, const Where& at, int threads)
    : weights_(weights), aggregation_(aggregation),
      threads_(threads > 0 ? threads : omp_get_max_threads()) {
  std::map<std::string, std::size_t> reference_of;  // reference spec + controller model -> first scenario
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ScenarioSpec& s = specs[i];
    Experiment e;
    if (s.base) {
      e = *s.base;
    } else {
      try {
        e = load_experiment(s.experiment, catalogue(at));
      } catch (const InputError& err) {
        throw InputError(at.file() + ": scenario " + std::to_string(i) + ": " + err.what());
      }
    }
    if (s.disturbance_seed) e.disturbance.seed = *s.disturbance_seed;
    if (s.noise_seed) e.reference.path.noise_seed = *s.noise_seed;
    if (s.disturbance) e.disturbance.enabled = *s.disturbance;
    if (s.duration) e.reference.duration = *s.duration;
    if (s.steady_after) e.sim.metrics.steady_after = *s.steady_after;
    const std::string scenario = "scenario " + std::to_string(i) + " (" + s.label() + ")";
    check_steady_window(e, at.at(scenario + ": " + (s.steady_after ? "steady_after" : "metrics.steady_after of its experiment")));
    if (s.plant) {
      e.plant = *s.plant;
      if (e.plant.is_urdf() != e.controller_model.is_urdf())
        at.at(scenario + ": plant.params")
            .fail(std::string("must be ") +
                      (e.controller_model.is_urdf() ? "a URDF arm, as the experiment's controller model is"
                                                    : "a DH parameter set, as the experiment's controller model is"),
                  "\"" + e.plant.params + "\"");
    }
    if (s.initial_error) e.initial_error = *s.initial_error;
    if (s.loop) {
      e.loop = *s.loop;
      check_loop_period(*e.loop, e.reference.dt, at.at(scenario + ": loop"));
    }
    check_plant_engine(e, at.at(scenario + ": plant"));
    // scenarios that differ only in the plant (sampled sets) share one reference: built once, copied
    const std::string key = to_json_fields(e.reference).dump() + to_json(e.controller_model).dump();
    const auto same = reference_of.find(key);
    const Reference* built = same == reference_of.end() ? nullptr : &scenarios_[same->second]->px.reference;
    const Where where = Where(at.file() + " (" + s.label() + ")").within(catalogue(at));
    scenarios_.push_back(std::make_unique<Prepared>(s.label(), std::move(e), where, built));
    if (!built) reference_of.emplace(key, scenarios_.size() - 1);
    if (const int n = scenarios_.back()->px.joints(); n != scenarios_.front()->px.joints())
      throw InputError(at.file() + ": " + scenario + ": an arm of " + std::to_string(n) + " joints, scenario 0's has " +
                       std::to_string(scenarios_.front()->px.joints()) + " (one arm per scenario set)");
  }
}

ScenarioSet::~ScenarioSet() = default;
ScenarioSet::ScenarioSet(ScenarioSet&&) noexcept = default;

std::size_t ScenarioSet::size() const { return scenarios_.size(); }

CostBreakdown ScenarioSet::evaluate(const Gains& gains) const { return evaluate(std::vector<Gains>{gains})[0]; }

void check_tangent(const CostSpec& cost, const Catalogue& c, const Where& at) {
  check_tangent(cost.weights, at / "weights");
  for (std::size_t i = 0; i < cost.scenarios.size(); ++i) {
    const ScenarioSpec& s = cost.scenarios[i];
    Experiment e = s.base ? *s.base : load_experiment(s.experiment, c);
    if (s.plant) e.plant = *s.plant;
    try {
      check_tangent(e, (at / "scenarios")[i]);
    } catch (const InputError& err) {
      throw InputError(std::string(err.what()) + " (scenario " + s.label() + ")");
    }
  }
}

std::size_t ScenarioSet::counted_scenarios() const {
  return aggregation_ == Aggregation::mean ? size() : aggregation_ == Aggregation::worst ? 1 : cvar_count(weights_.cvar_alpha, size());
}

namespace {

/// Hands every number of a struct's field list (fields.hpp) to f(double&), counts and flags
/// through a double exactly.
template <class F>
struct NumberArchive {
  F& f;
  void operator()(const char*, double& v) { f(v); }
  void operator()(const char*, bool& v) {
    double x = v ? 1 : 0;
    f(x);
    v = x != 0;
  }
  void operator()(const char*, std::size_t& v) {
    double x = static_cast<double>(v);
    f(x);
    v = static_cast<std::size_t>(x);
  }
  void operator()(const char*, VecN& v) {  // the joint count, then the values
    double n = static_cast<double>(v.size());
    f(n);
    v.resize(static_cast<Eigen::Index>(n));
    for (int j = 0; j < v.size(); ++j) f(v[j]);
  }
  template <class T>
  void operator()(const char*, T& nested) {
    T::fields(nested, *this);
  }
  template <class T>
  void operator()(const char* key, std::optional<T>& v) {  // a presence flag, then the fields
    double present = v ? 1 : 0;
    f(present);
    if (present == 0) return v.reset();
    if (!v) v.emplace();
    (*this)(key, *v);
  }
  template <class G>
  void group(const char*, G&& fields) {
    fields(*this);
  }
};

/// Every number of a run's result, in a fixed order, for packing into doubles and back (the
/// exchange between ranks): f(double&) for each.
template <class F>
void visit_numbers(ScenarioCost& c, F&& f) {
  for (double* v : {&c.tracking, &c.chattering, &c.effort, &c.saturation, &c.failure, &c.total, &c.t_end}) f(*v);
  double status = c.status == RunStatus::failed ? 1 : 0;
  f(status);
  c.status = status != 0 ? RunStatus::failed : RunStatus::completed;
  NumberArchive<F> numbers{f};
  Metrics::fields(c.metrics, numbers);
}

void pack(ScenarioCost& c, std::vector<double>& out) {
  visit_numbers(c, [&](double& v) { out.push_back(v); });
  out.push_back(static_cast<double>(c.reason.size()));
  for (char ch : c.reason) out.push_back(static_cast<unsigned char>(ch));
}

std::size_t unpack(ScenarioCost& c, const std::vector<double>& in, std::size_t at) {
  visit_numbers(c, [&](double& v) { v = in.at(at++); });
  const auto n = static_cast<std::size_t>(in.at(at++));
  c.reason.resize(n);
  for (std::size_t k = 0; k < n; ++k) c.reason[k] = static_cast<char>(static_cast<unsigned char>(in.at(at++)));
  return at;
}

double duration_of(const PreparedExperiment& px) {  // = metrics.duration of a completed run
  return static_cast<double>(px.reference.size()) * px.reference.dt;
}
ChatteringMeasure measure_of(const CostWeights& w) {
  return w.chattering_measure.value_or(ChatteringMeasure::torque_variation);
}

/// A run's cost terms (docs/TUNING.md); the label is the caller's.
ScenarioCost score(const PreparedExperiment& px, const SimResult& r, const CostWeights& w) {
  ScenarioCost c;
  const double T = duration_of(px);
  c.status = r.status;
  c.reason = r.reason;
  c.t_end = r.t_end;
  c.metrics = r.metrics;
  c.tracking = w.tracking * r.metrics.tool_rms / w.tracking_scale;
  c.chattering = w.chattering * chattering_value(r.metrics, measure_of(w)) / w.chattering_scale;
  c.effort = w.effort * r.metrics.effort_total / (w.effort_scale * T);
  c.saturation = w.saturation * r.metrics.saturation_time_any / T;
  c.failure = r.status == RunStatus::failed ? w.failure * (1 + (T - r.t_end) / T) : 0.0;
  c.total = c.tracking + c.chattering + c.effort + c.saturation + c.failure;
  return c;
}

/// The derivatives of score's five terms (tracking, chattering, effort, saturation, failure) along
/// the run's tangent: the last two are piecewise constant (zero).
std::array<Eigen::VectorXd, 5> score_tangent(const PreparedExperiment& px, const MetricsTangent& d, const CostWeights& w) {
  const double T = duration_of(px);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(d.tool_rms.size());
  const ChatteringMeasure measure = measure_of(w);
  const Eigen::VectorXd& chattering =
      measure == ChatteringMeasure::torque_variation ? d.torque_variation_total : d.applied_torque_variation_total;
  return {w.tracking / w.tracking_scale * d.tool_rms, w.chattering / w.chattering_scale * chattering,
          w.effort / (w.effort_scale * T) * d.effort_total, zero, zero};
}

}  // namespace

void check_tangent(const CostWeights& w, const Where& at) {
  const ChatteringMeasure measure = measure_of(w);
  if (measure != ChatteringMeasure::torque_variation && measure != ChatteringMeasure::applied_torque_variation)
    (at / "chattering_measure")
        .fail("exact derivatives cover torque_variation and applied_torque_variation (an averaged power's "
              "spectrum is not differentiated)",
              std::string("\"") + enum_name(measure) + "\"");
}

int ScenarioSet::joints() const { return scenarios_.empty() ? kDof : scenarios_.front()->px.joints(); }

std::vector<CostBreakdown> ScenarioSet::evaluate(const std::vector<Gains>& candidates) const {
  const int m = static_cast<int>(scenarios_.size());
  const int tasks = static_cast<int>(candidates.size()) * m;
  std::vector<CostBreakdown> out(candidates.size());
  for (CostBreakdown& c : out) c.scenarios.resize(static_cast<std::size_t>(m));
  // Under MPI this rank runs its static share of the tasks; the others arrive by the all-gather.
  RankGroup* group = rank_group();
  const auto [first, last] = rank_share(static_cast<std::size_t>(tasks), group ? group->rank() : 0, group ? group->size() : 1);
  const int begin = static_cast<int>(first), end = static_cast<int>(last);
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(tasks));  // none may leave the region
  // One run per (candidate, scenario) task, in parallel; each thread reuses its own trace buffers.
  // Results land in their task's slot and are reduced below in index order: thread-count independent.
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
  for (int t = begin; t < end; ++t) try {
    thread_local Trace trace;
    const int i = t % m;
    const PreparedExperiment& px = scenarios_[static_cast<std::size_t>(i)]->px;
    const SimResult r = simulate(px, candidates[static_cast<std::size_t>(t / m)], trace);
    out[static_cast<std::size_t>(t / m)].scenarios[static_cast<std::size_t>(i)] = score(px, r, weights_);
  } catch (...) {
    errors[static_cast<std::size_t>(t)] = std::current_exception();
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);  // under MPI: main aborts the job (the others wait in the gather)
  const auto slot = [&](int t) -> ScenarioCost& {
    return out[static_cast<std::size_t>(t / m)].scenarios[static_cast<std::size_t>(t % m)];
  };
  if (group && group->size() > 1) {
    std::vector<double> mine;
    for (int t = begin; t < end; ++t) pack(slot(t), mine);
    const std::atomic<bool>* local = local_stop();
    bool stop = local && local->load();
    const std::vector<double> all = group->all_gather(mine, stop);
    set_agreed_stop(stop || agreed_stop().load());
    std::size_t at = 0;
    for (int t = 0; t < tasks; ++t) at = unpack(slot(t), all, at);  // blocks arrive in rank order = task order
    if (at != all.size()) throw std::logic_error("rank exchange: " + std::to_string(all.size() - at) + " doubles left over");
  }
  for (int t = 0; t < tasks; ++t) slot(t).label = scenarios_[static_cast<std::size_t>(t % m)]->label;
  for (CostBreakdown& b : out) aggregate(b);
  return out;
}

std::vector<std::size_t> ScenarioSet::counted(const CostBreakdown& b) const {
  const std::size_t m = b.scenarios.size();
  std::vector<std::size_t> chosen(m);
  for (std::size_t i = 0; i < m; ++i) chosen[i] = i;
  if (aggregation_ != Aggregation::mean) {
    const std::size_t k = aggregation_ == Aggregation::worst ? 1 : cvar_count(weights_.cvar_alpha, m);
    std::stable_sort(chosen.begin(), chosen.end(),
                     [&](std::size_t x, std::size_t y) { return b.scenarios[x].total > b.scenarios[y].total; });
    chosen.resize(k);
    std::sort(chosen.begin(), chosen.end());  // summed in index order
  }
  return chosen;
}

CostBreakdown ScenarioSet::tangent(const Gains& gains, const GainsTangent& dg, CostTangent& out) const {
  const int m = static_cast<int>(scenarios_.size());
  const int p = dg.empty() ? 0 : static_cast<int>(dg.front().cols());
  CostBreakdown b;
  b.scenarios.resize(static_cast<std::size_t>(m));
  std::vector<std::array<Eigen::VectorXd, 5>> terms(static_cast<std::size_t>(m));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(m));
  // every rank runs every scenario (the tangents are not exchanged): the same numbers on each
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
  for (int i = 0; i < m; ++i) try {
    thread_local Trace trace;
    const auto k = static_cast<std::size_t>(i);
    const PreparedExperiment& px = scenarios_[k]->px;
    MetricsTangent d;
    const SimResult r = simulate_tangent(px, gains, dg, trace, d);
    b.scenarios[k] = score(px, r, weights_);
    terms[k] = score_tangent(px, d, weights_);
  } catch (...) {
    errors[static_cast<std::size_t>(i)] = std::current_exception();
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  for (int i = 0; i < m; ++i) b.scenarios[static_cast<std::size_t>(i)].label = scenarios_[static_cast<std::size_t>(i)]->label;
  aggregate(b);
  // residual r = sqrt(term / m): dr = dterm / (2 m r), taken as 0 where r = 0 (a term at its minimum)
  out.residuals.setZero(residual_count(), p);
  out.scenario_totals.setZero(m, p);
  for (int i = 0; i < m; ++i) {
    const ScenarioCost& c = b.scenarios[static_cast<std::size_t>(i)];
    const double values[5] = {c.tracking, c.chattering, c.effort, c.saturation, c.failure};
    for (int t = 0; t < 5; ++t) {
      const Eigen::VectorXd& d = terms[static_cast<std::size_t>(i)][static_cast<std::size_t>(t)];
      const double r = std::sqrt(values[t] / m);
      if (r > 0) out.residuals.row(5 * i + t) = d.transpose() / (2 * m * r);
      out.scenario_totals.row(i) += d.transpose();
    }
  }
  const std::vector<std::size_t> chosen = counted(b);
  out.total.setZero(p);
  for (const std::size_t i : chosen) out.total += out.scenario_totals.row(static_cast<Eigen::Index>(i)).transpose() / static_cast<double>(chosen.size());
  return b;
}

void ScenarioSet::aggregate(CostBreakdown& b) const {
  const std::vector<std::size_t> chosen = counted(b);  // all (mean), the worst, or the worst ceil(alpha m)
  const double n = static_cast<double>(chosen.size());
  b.total = b.tracking = b.chattering = b.effort = b.saturation = b.failure = 0;
  for (const std::size_t i : chosen) {
    const ScenarioCost& c = b.scenarios[i];
    b.total += c.total / n;
    b.tracking += c.tracking / n;
    b.chattering += c.chattering / n;
    b.effort += c.effort / n;
    b.saturation += c.saturation / n;
    b.failure += c.failure / n;
  }
}

void ScenarioSet::residuals(const CostBreakdown& cost, Eigen::VectorXd& r) const {
  const double n = static_cast<double>(cost.scenarios.size());
  r.resize(residual_count());
  int k = 0;
  for (const ScenarioCost& c : cost.scenarios)
    for (double term : {c.tracking, c.chattering, c.effort, c.saturation, c.failure})
      r[k++] = std::sqrt(term / n);
}

}  // namespace smctune
