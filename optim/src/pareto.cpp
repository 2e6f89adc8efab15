#include "smctune/pareto.hpp"

#include <algorithm>
#include <cmath>

#include <pagmo/utils/hypervolume.hpp>
#include <pagmo/utils/multi_objective.hpp>

#include "smctune/files.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"
#include "smctune/search.hpp"

namespace smctune {

using nlohmann::json;

namespace {

constexpr double kDefaultReference[] = {5.0, 2000.0, 1e4};  // mm, N m/s, N^2 m^2

}  // namespace

void ParetoConstraints::validate(const Where& at) const {
  (at / "max_saturation_share").check_range(max_saturation_share, 0, 1);
}

void ParetoSearchOptions::validate(const Where& at) const {
  if (population < 8 || population > 10000) (at / "population").fail("must be in [8, 10000]", std::to_string(population));
  if (algorithm == MoAlgorithm::nsga2 && population % 4 != 0)
    (at / "population").fail("must be a multiple of 4 for nsga2", std::to_string(population));
  if (generations < 1 || generations > 100000) (at / "generations").fail("must be in [1, 100000]", std::to_string(generations));
}

void EpsilonCheck::validate(const Where& at) const {
  if (levels < 0 || levels > 20) (at / "levels").fail("must be in [0, 20]", std::to_string(levels));
  if (max_evaluations < 1 || max_evaluations > kMaxEvaluations)
    (at / "max_evaluations").fail("must be in [1, " + std::to_string(kMaxEvaluations) + "]", std::to_string(max_evaluations));
}

ParetoJob pareto_job_from_json(const json& doc, const std::string& source) {
  const JsonReader r(doc, source);
  r.allow_keys({"name", "note", "controllers", "spaces", "cost", "objectives", "chattering_measure", "reference",
                "constraints", "search", "epsilon_check", "threads", "checkpoint_every", "out_dir"});
  ParetoJob j;
  j.source = source;
  j.name = r.get_string("name", j.name);
  check_file_name(j.name, r.where("name"));

  std::vector<const LawDescriptor*> kinds;
  const json& ctrl = r.array("controllers");
  if (ctrl.empty() || ctrl.size() > 3) fail(source, "controllers", "must list 1 to 3 controllers", format_json(ctrl));
  for (std::size_t i = 0; i < ctrl.size(); ++i) {
    const std::string f = "controllers[" + std::to_string(i) + "]";
    if (!ctrl[i].is_string()) fail(source, f, "must be a controller name", format_json(ctrl[i]));
    const LawDescriptor* k = &find_law(ctrl[i].get<std::string>(), Where(source, f));
    if (std::find(kinds.begin(), kinds.end(), k) != kinds.end())
      fail(source, f, "is listed twice", format_json(ctrl[i]));
    kinds.push_back(k);
  }
  const json no_spaces = json::object();
  const JsonReader spaces(r.has("spaces") ? r.node().at("spaces") : no_spaces, source, "spaces");
  for (const auto& item : spaces.node().items()) {
    bool listed = false;
    for (const LawDescriptor* k : kinds) listed = listed || item.key() == k->name;
    if (!listed) fail(source, spaces.field(item.key()), "is not one of the job's controllers", format_json(item.value()));
  }

  // the scenarios of an optimise job; weights and aggregation mean nothing here
  const JsonReader cost = r.object("cost");
  cost.allow_keys({"scenarios", "held_out"});
  const CostSpec spec = cost_spec_from_json(cost.node(), cost.where());
  j.scenarios = spec.scenarios;
  j.held_out = spec.held_out;
  for (const LawDescriptor* k : kinds) {
    const char* key = k->name;
    const json space = spaces.has(key) ? spaces.node().at(key) : json::object();
    j.spaces.push_back(gains_space_from_json(space, paper_gains(*k), spaces.where(key), slowest_period(j.scenarios)));
  }

  if (r.has("objectives")) {
    const json& a = r.array("objectives");
    if (a.size() < 2 || a.size() > 3) fail(source, "objectives", "must list 2 or 3 objectives", format_json(a));
    j.objectives.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string f = "objectives[" + std::to_string(i) + "]";
      if (!a[i].is_string()) fail(source, f, "must be an objective name", format_json(a[i]));
      const Criterion c = enum_from_string<Criterion>(a[i].get<std::string>(), Where(source, f));
      if (std::find(j.objectives.begin(), j.objectives.end(), c) != j.objectives.end())
        fail(source, f, "is listed twice", format_json(a[i]));
      j.objectives.push_back(c);
    }
  }
  if (r.has("chattering_measure")) {
    ChatteringMeasure m{};
    read_value(r.node().at("chattering_measure"), r.where("chattering_measure"), m);
    j.chattering_measure = m;
  }
  const json no_reference = json::object();
  const JsonReader ref(r.has("reference") ? r.node().at("reference") : no_reference, source, "reference");
  ref.allow_keys({"tracking", "chattering", "effort"});
  for (Criterion c : j.objectives) {
    const double v = ref.get_number(to_string(c), kDefaultReference[static_cast<int>(c)]);
    check_range(source, ref.field(to_string(c)), v, 0, 1e9, true);
    j.reference.push_back(v);
  }
  for (const auto& item : ref.node().items())
    if (std::find_if(j.objectives.begin(), j.objectives.end(),
                     [&](Criterion c) { return item.key() == to_string(c); }) == j.objectives.end())
      fail(source, ref.field(item.key()), "is not one of the job's objectives", format_json(item.value()));

  if (r.has("constraints")) j.constraints = read_config(r.node().at("constraints"), r.where("constraints"), j.constraints);
  if (r.has("search")) j.search = read_config(r.node().at("search"), r.where("search"), j.search);
  if (r.has("epsilon_check")) j.epsilon = read_config(r.node().at("epsilon_check"), r.where("epsilon_check"), j.epsilon);
  j.threads = static_cast<int>(r.get_integer_in("threads", j.threads, 0, 1024));
  j.checkpoint_every = static_cast<long>(r.get_integer_in("checkpoint_every", j.checkpoint_every, 1, 100000));
  j.out_dir = r.get_string("out_dir", j.out_dir);
  check_relative_folder(j.out_dir, r.where("out_dir"));
  return j;
}

json to_json(const ParetoJob& j) {
  json controllers = json::array(), spaces = json::object(), objectives = json::array(), reference = json::object();
  for (const GainsSpace& s : j.spaces) {
    controllers.push_back(s.law().name);
    spaces[s.law().name] = to_json(s);
  }
  for (std::size_t i = 0; i < j.objectives.size(); ++i) {
    objectives.push_back(to_string(j.objectives[i]));
    reference[to_string(j.objectives[i])] = j.reference[i];
  }
  CostSpec spec;
  spec.scenarios = j.scenarios;
  spec.held_out = j.held_out;
  json cost = to_json(spec);
  cost.erase("weights");
  cost.erase("aggregation");
  json out = {{"name", j.name},
          {"controllers", controllers},
          {"spaces", spaces},
          {"cost", cost},
          {"objectives", objectives},
          {"reference", reference},
          {"constraints", to_json_fields(j.constraints)},
          {"search", to_json_fields(j.search)},
          {"epsilon_check", to_json_fields(j.epsilon)},
          {"threads", j.threads},
          {"checkpoint_every", j.checkpoint_every}};
  if (j.chattering_measure) out["chattering_measure"] = enum_name(*j.chattering_measure);
  return out;
}

ParetoPoint pareto_point(const ParetoJob& job, const Eigen::VectorXd& x, CostBreakdown breakdown) {
  ParetoPoint p;
  p.x = x;
  const double n = static_cast<double>(breakdown.scenarios.size());
  const ChatteringMeasure measure = job.chattering_measure.value_or(ChatteringMeasure::torque_variation);
  double tracking = 0, chattering = 0, effort = 0;
  for (const ScenarioCost& c : breakdown.scenarios) {
    const Metrics& m = c.metrics;
    const double T = m.duration > 0 ? m.duration : 1.0;
    tracking += 1e3 * m.tool_rms / n;
    chattering += chattering_value(m, measure) / n;
    effort += m.effort_total / T / n;
    if (job.constraints.no_failure && c.status == RunStatus::failed)
      p.violation += 1 + std::max(0.0, 1 - c.t_end / T);
    p.violation += std::max(0.0, m.saturation_time_any / T - job.constraints.max_saturation_share);
  }
  for (Criterion c : job.objectives)
    p.objectives.push_back(c == Criterion::tracking ? tracking : c == Criterion::chattering ? chattering : effort);
  p.feasible = p.violation == 0;
  p.scenarios = std::move(breakdown);
  return p;
}

bool dominates(const std::vector<double>& a, const std::vector<double>& b) { return pagmo::pareto_dominance(a, b); }

std::vector<ParetoPoint> non_dominated(const std::vector<ParetoPoint>& points) {
  std::vector<ParetoPoint> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const ParetoPoint& p = points[i];
    if (!p.feasible) continue;
    bool dominated = false;
    for (std::size_t k = 0; k < points.size() && !dominated; ++k)
      dominated = k != i && points[k].feasible && dominates(points[k].objectives, p.objectives);
    for (const ParetoPoint& q : out) dominated = dominated || q.objectives == p.objectives;  // once
    if (!dominated) out.push_back(p);
  }
  return out;
}

double hypervolume(const std::vector<ParetoPoint>& front, const std::vector<double>& reference) {
  std::vector<pagmo::vector_double> inside;
  for (const ParetoPoint& p : front) {
    bool better = true;
    for (std::size_t k = 0; k < reference.size(); ++k) better = better && p.objectives[k] < reference[k];
    if (better) inside.push_back(p.objectives);
  }
  if (inside.empty()) return 0;
  return pagmo::hypervolume(inside, true).compute(reference);
}

double dominated_share(const std::vector<ParetoPoint>& a, const std::vector<ParetoPoint>& b) {
  if (a.empty()) return 0;
  std::size_t n = 0;
  for (const ParetoPoint& p : a) {
    bool dominated = false;
    for (const ParetoPoint& q : b) dominated = dominated || dominates(q.objectives, p.objectives);
    n += dominated;
  }
  return static_cast<double>(n) / static_cast<double>(a.size());
}

}  // namespace smctune

namespace smctune {

namespace {

/// Each coordinate of `rows` in [0, 1].
void check_unit_rows(const ParetoCheckpoint::Rows& rows, const Where& at) {
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t k = 0; k < rows[i].size(); ++k)
      if (!(rows[i][k] >= 0 && rows[i][k] <= 1)) at[i][k].fail("must be in [0, 1]", rows[i][k]);
}

}  // namespace

json to_json(const ParetoCheckpoint& c) { return to_json_fields(c); }

ParetoCheckpoint pareto_checkpoint_from_json(const json& node, const std::string& source) {
  ParetoCheckpoint c;
  const Where at(source, "checkpoint");
  read_fields(node, at, c, Presence::required);
  c.validate(at);
  return c;
}

void ParetoCheckpoint::validate(const Where& at) const {
  for (std::size_t i = 0; i < finished.size(); ++i) {
    const Finished& f = finished[i];
    const Where fi = (at / "finished")[i];
    check_unit_rows(f.front_u, fi / "front_u");
    (fi / "generations").check_range(f.generations, 0, 100000);
    (fi / "evaluations").check_range(static_cast<double>(f.evaluations), 0, 1e12);
    for (std::size_t k = 0; k < f.eps_evaluations.size(); ++k)
      if (f.eps_evaluations[k] < 0) (fi / "eps_evaluations")[k].fail("must be >= 0", static_cast<double>(f.eps_evaluations[k]));
    check_unit_rows(f.eps_u, fi / "eps_u");
    if (f.eps_u.size() != f.eps.size() || f.eps_evaluations.size() != f.eps.size())
      (fi / "eps_u").fail("must have one entry per level", std::to_string(f.eps_u.size()));
  }
  (at / "generation").check_range(generation, 0, 100000);
  (at / "evaluations").check_range(static_cast<double>(evaluations), 0, 1e12);
  check_unit_rows(population_u, at / "population_u");
  check_unit_rows(archive_u, at / "archive_u");
  if (population_f.size() != population_u.size())
    (at / "population_f").fail("must have one row per individual", std::to_string(population_f.size()));
}

}  // namespace smctune
