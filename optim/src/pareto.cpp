#include "smctune/pareto.hpp"

#include <algorithm>
#include <cmath>

#include <pagmo/utils/hypervolume.hpp>
#include <pagmo/utils/multi_objective.hpp>

#include "smctune/files.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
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

ParetoJob resolve_pareto_job(const ParetoSpec& s, const Where& at) {
  ParetoJob j;
  j.source = at.file();
  j.name = s.name;
  check_file_name(j.name, at / "name");

  std::vector<const LawDescriptor*> kinds;
  const Where controllers = at / "controllers";
  if (s.controllers.empty() || s.controllers.size() > 3)
    controllers.fail("must list 1 to 3 controllers", format_json(json(s.controllers)));
  for (std::size_t i = 0; i < s.controllers.size(); ++i) kinds.push_back(&find_law(s.controllers[i], controllers[i]));
  check_unique(s.controllers, controllers);
  for (const auto& [name, space] : s.spaces)
    if (std::find(s.controllers.begin(), s.controllers.end(), name) == s.controllers.end())
      (at / "spaces" / name).fail("is not one of the job's controllers", format_json(to_json_fields(space)));

  j.scenarios = s.cost.scenarios;
  j.held_out = s.cost.held_out;
  if (j.scenarios.empty()) (at / "cost" / "scenarios").fail("must list at least one scenario", "[]");
  const ScenarioArm arm = scenario_arm(j.scenarios, catalogue(at), at / "cost" / "scenarios");
  for (const LawDescriptor* k : kinds) {
    const auto it = s.spaces.find(k->name);
    j.spaces.push_back(resolve_space(it == s.spaces.end() ? SpaceSpec{} : it->second, paper_gains(*k),
                                     at / "spaces" / k->name, slowest_period(j.scenarios, catalogue(at)), arm.joints,
                                     arm.authority ? &*arm.authority : nullptr));
  }

  if (s.objectives) {
    const Where objectives = at / "objectives";
    if (s.objectives->size() < 2 || s.objectives->size() > 3)
      objectives.fail("must list 2 or 3 objectives", format_json(write_any(*s.objectives)));
    check_unique(*s.objectives, objectives);
    j.objectives = *s.objectives;
  }
  j.chattering_measure = s.chattering_measure;
  for (Criterion c : j.objectives) {
    const auto it = s.reference.find(to_string(c));
    const double v = it == s.reference.end() ? kDefaultReference[static_cast<int>(c)] : it->second;
    (at / "reference" / to_string(c)).check_range(v, 0, 1e9, true);
    j.reference.push_back(v);
  }
  for (const auto& entry : s.reference)
    if (std::none_of(j.objectives.begin(), j.objectives.end(), [&](Criterion c) { return entry.first == to_string(c); }))
      (at / "reference" / entry.first).fail("is not one of the job's objectives", entry.second);

  j.constraints = s.constraints;
  j.constraints.validate(at / "constraints");
  j.search = s.search;
  j.search.validate(at / "search");
  j.epsilon = s.epsilon;
  j.epsilon.validate(at / "epsilon_check");
  j.threads = s.threads;
  j.checkpoint_every = s.checkpoint_every;
  j.out_dir = s.out_dir.value_or(j.out_dir);
  check_run_options(j.threads, j.checkpoint_every, j.out_dir, at);
  return j;
}

ParetoJob pareto_job_from_json(const json& doc, const Where& at) {
  ParetoSpec spec;
  read_fields(doc, at, spec);
  return resolve_pareto_job(spec, at);
}

json to_json(const ParetoJob& j) {
  ParetoSpec s;
  s.name = j.name;
  for (const GainsSpace& space : j.spaces) {
    s.controllers.push_back(space.law().name);
    s.spaces[space.law().name] = space_spec(space);
  }
  s.cost.scenarios = j.scenarios;
  s.cost.held_out = j.held_out;
  s.objectives = j.objectives;
  for (std::size_t i = 0; i < j.objectives.size(); ++i) s.reference[to_string(j.objectives[i])] = j.reference[i];
  s.chattering_measure = j.chattering_measure;
  s.constraints = j.constraints;
  s.search = j.search;
  s.epsilon = j.epsilon;
  s.threads = j.threads;
  s.checkpoint_every = j.checkpoint_every;
  return to_json_fields(s);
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

ParetoCheckpoint pareto_checkpoint_from_json(const json& node, const Where& at) {
  return read_record<ParetoCheckpoint>(node, at);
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
