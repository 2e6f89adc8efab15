// The multi-objective search (pagmo2's NSGA-II or MOEA/D, each generation one batch of
// (candidate, scenario) runs), the epsilon-constraint check (NLopt COBYLA) and the result document.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <nlopt.hpp>
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/moead.hpp>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/pareto.hpp"
#include "smctune/tuning.hpp"

namespace smctune {

using nlohmann::json;

namespace {

/// The fitness of an infeasible candidate in every objective: worse than any feasible value (the
/// objectives stay far below it), ordered by violation, so the search is pushed back to the
/// feasible region; such a point is never put on a front (the archive takes feasible points only).
constexpr double kInfeasible = 1e9;

/// pagmo's 32-bit seed of one generation of one controller, from the job's 64-bit seed.
unsigned generation_seed(std::uint64_t seed, std::size_t controller, int generation) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (1 + controller) + 0xbf58476d1ce4e5b9ULL * static_cast<std::uint64_t>(generation);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;  // splitmix64's finaliser
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return static_cast<unsigned>((z ^ (z >> 31)) & 0xffffffffu);
}

/// Evaluates batches of candidates (unit coordinates) through a problem's batch function, keeps the
/// archive of non-dominated feasible points, and counts evaluations.
class Evaluator {
 public:
  explicit Evaluator(const MoBatch& batch) : batch_(batch) {}

  std::vector<ParetoPoint> evaluate(const std::vector<Eigen::VectorXd>& us) {
    std::vector<Eigen::VectorXd> clamped;
    for (const Eigen::VectorXd& u : us) clamped.push_back(u.cwiseMax(0.0).cwiseMin(1.0));
    std::vector<ParetoPoint> points = batch_(clamped);
    if (points.size() != us.size()) throw std::logic_error("MoBatch: one point per candidate expected");
    for (std::size_t i = 0; i < points.size(); ++i) points[i].u = clamped[i];
    evaluations += static_cast<long>(points.size());
    std::vector<ParetoPoint> all = archive;
    for (const ParetoPoint& p : points)
      if (p.feasible) all.push_back(p);
    archive = non_dominated(all);
    return points;
  }

  static pagmo::vector_double fitness(const std::vector<ParetoPoint>& points) {
    pagmo::vector_double f;
    for (const ParetoPoint& p : points)
      for (double o : p.objectives) f.push_back(p.feasible ? o : kInfeasible + p.violation);
    return f;
  }

  std::vector<ParetoPoint> archive;
  long evaluations = 0;

 private:
  const MoBatch& batch_;
};

std::vector<Eigen::VectorXd> split(const pagmo::vector_double& dvs, std::size_t nx) {
  std::vector<Eigen::VectorXd> us;
  for (std::size_t k = 0; k + nx <= dvs.size(); k += nx)
    us.push_back(Eigen::Map<const Eigen::VectorXd>(dvs.data() + k, static_cast<Eigen::Index>(nx)));
  return us;
}

struct UnitBoxProblem {
  Evaluator* ev = nullptr;
  unsigned dim = 0, nobj = 2;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return ev->fitness(ev->evaluate(split(x, dim))); }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(dim, 0.0), pagmo::vector_double(dim, 1.0)};
  }
  pagmo::vector_double::size_type get_nobj() const { return nobj; }
};

/// pagmo's batch evaluator: a whole generation in one ScenarioSet::evaluate call.
struct GenerationBatch {
  Evaluator* ev = nullptr;
  pagmo::vector_double operator()(const pagmo::problem& p, const pagmo::vector_double& dvs) const {
    return ev->fitness(ev->evaluate(split(dvs, p.get_nx())));
  }
};

json metrics_json(const CostBreakdown& b) {
  json runs = json::array();
  for (const ScenarioCost& c : b.scenarios)
    runs.push_back({{"scenario", c.label}, {"status", to_string(c.status)}, {"reason", c.reason},
                    {"t_end", c.t_end}, {"metrics", to_json(c.metrics)}});
  return runs;
}

ObjectiveValues objective_values(const ParetoJob& job, const std::vector<double>& o) {
  ObjectiveValues values;
  for (std::size_t k = 0; k < job.objectives.size(); ++k) values[job.objectives[k]] = o[k];
  return values;
}

}  // namespace

ParetoPointRecord pareto_point_record(const ParetoJob& job, const GainsSpace& space, const ParetoPoint& p,
                                      const CostBreakdown* held) {
  ParetoPointRecord r;
  r.parameters = parameter_values(space, p.x);
  r.gains = space.apply(p.x);
  r.objectives = objective_values(job, p.objectives);
  r.feasible = p.feasible;
  r.violation = p.violation;
  r.scenarios = metrics_json(p.scenarios);
  if (held) r.held_out = metrics_json(*held);
  return r;
}

namespace {

int objective_index(const ParetoJob& job, Criterion c) {
  for (std::size_t k = 0; k < job.objectives.size(); ++k)
    if (job.objectives[k] == c) return static_cast<int>(k);
  return -1;
}

/// The best tracking of the front among points with chattering <= eps (+inf if none).
double front_tracking_at(const ParetoJob& job, const std::vector<ParetoPoint>& front, double eps) {
  const int t = objective_index(job, Criterion::tracking), c = objective_index(job, Criterion::chattering);
  double best = INFINITY;
  for (const ParetoPoint& p : front)
    if (p.objectives[static_cast<std::size_t>(c)] <= eps) best = std::min(best, p.objectives[static_cast<std::size_t>(t)]);
  return best;
}

/// The closed-loop problem of one controller: candidates in unit coordinates -> gains -> one batch
/// of (candidate, scenario) runs -> objectives and feasibility.
MoBatch scenario_batch(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set) {
  return [&job, &space, &set](const std::vector<Eigen::VectorXd>& us) {
    std::vector<Gains> gains;
    std::vector<Eigen::VectorXd> xs;
    for (const Eigen::VectorXd& u : us) {
      xs.push_back(space.space().from_unit(u));
      gains.push_back(space.apply(xs.back()));
    }
    std::vector<CostBreakdown> b = set.evaluate(gains);
    std::vector<ParetoPoint> points;
    for (std::size_t i = 0; i < b.size(); ++i) points.push_back(pareto_point(job, xs[i], std::move(b[i])));
    return points;
  };
}

struct EpsilonRun {
  double eps = 0;
  bool found = false;  ///< a feasible point with chattering <= eps was evaluated
  ParetoPoint point;   ///< the best such point
  long evaluations = 0;
};

/// COBYLA's view of one epsilon run: objective tracking (plus a penalty when infeasible), constraint
/// (chattering - eps) / eps (plus one and the violation when infeasible); both at a point share one
/// evaluation. Exceptions wait here while NLopt unwinds (nlopt.hpp keeps only forced_stop).
struct EpsilonData {
  Evaluator* ev;
  const std::atomic<bool>* stop;
  std::size_t t, c;
  double eps;
  std::vector<double> last_u;
  ParetoPoint last;
  EpsilonRun* run;
  std::exception_ptr error;

  const ParetoPoint& at(const std::vector<double>& u) {
    if (u == last_u && !last.objectives.empty()) return last;
    if (stop && stop->load()) throw nlopt::forced_stop();
    try {
      last = ev->evaluate({Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()))})[0];
    } catch (...) {
      error = std::current_exception();
      throw nlopt::forced_stop();
    }
    last_u = u;
    if (last.feasible && last.objectives[c] <= eps &&
        (!run->found || last.objectives[t] < run->point.objectives[t])) {
      run->point = last;
      run->found = true;
    }
    return last;
  }
  static double objective(const std::vector<double>& u, std::vector<double>&, void* raw) {
    const ParetoPoint& p = static_cast<EpsilonData*>(raw)->at(u);
    return p.objectives[static_cast<EpsilonData*>(raw)->t] + (p.feasible ? 0.0 : 1e3 * (1 + p.violation));
  }
  static double constraint(const std::vector<double>& u, std::vector<double>&, void* raw) {
    EpsilonData& d = *static_cast<EpsilonData*>(raw);
    const ParetoPoint& p = d.at(u);
    return (p.objectives[d.c] - d.eps) / d.eps + (p.feasible ? 0.0 : 1 + p.violation);
  }
};

/// minimise tracking s.t. chattering <= eps and feasibility, COBYLA from `start` (unit coordinates).
EpsilonRun epsilon_run(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set, double eps,
                       const Eigen::VectorXd& start, const std::atomic<bool>* stop) {
  const MoBatch batch = scenario_batch(job, space, set);
  Evaluator ev(batch);
  EpsilonRun out;
  out.eps = eps;
  EpsilonData data{&ev, stop, static_cast<std::size_t>(objective_index(job, Criterion::tracking)),
                   static_cast<std::size_t>(objective_index(job, Criterion::chattering)), eps, {}, {}, &out, nullptr};
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(space.size()));
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  opt.set_maxeval(static_cast<int>(std::min<long>(job.epsilon.max_evaluations, 1000000000)));
  opt.set_xtol_rel(1e-6);
  opt.set_initial_step(0.05);
  opt.set_min_objective(&EpsilonData::objective, &data);
  opt.add_inequality_constraint(&EpsilonData::constraint, &data, 1e-9);
  std::vector<double> u(start.data(), start.data() + start.size());
  double f = 0;
  try {
    opt.optimize(u, f);
  } catch (const nlopt::roundoff_limited&) {  // x and f are filled in; the best is kept in `out`
  } catch (const nlopt::forced_stop&) {
  }
  if (data.error) std::rethrow_exception(data.error);
  out.evaluations = ev.evaluations;
  return out;
}

/// The result of one evaluation of known gains (paper gains, marks), parameters in `space`.
ParetoPoint point_of(const ParetoJob& job, const ScenarioSet& set, const Gains& gains, Eigen::VectorXd x) {
  return pareto_point(job, std::move(x), set.evaluate(gains));
}

std::vector<ParetoPoint> sorted_front(std::vector<ParetoPoint> front) {
  std::stable_sort(front.begin(), front.end(),
                   [](const ParetoPoint& a, const ParetoPoint& b) { return a.objectives < b.objectives; });
  return front;
}

}  // namespace

ParetoResult pareto_result(const ParetoJob& job, const std::vector<ControllerFront>& fronts,
                           const std::vector<ParetoMark>& marks, const std::vector<ParetoPoint>& mark_points) {
  double box = 1;
  for (double r : job.reference) box *= r;
  ParetoResult out;
  for (std::size_t k = 0; k < fronts.size(); ++k) {
    const ControllerFront& cf = fronts[k];
    const GainsSpace& space = job.spaces[k];
    ParetoResult::Controller c;
    c.controller = space.law().name;
    c.generations = cf.generations;
    c.evaluations = cf.evaluations;
    for (std::size_t i = 0; i < cf.front.size(); ++i) {
      c.front.push_back(pareto_point_record(job, space, cf.front[i], cf.held_out.empty() ? nullptr : &cf.held_out[i]));
      c.front.back().index = static_cast<long>(i);
    }
    const int t = objective_index(job, Criterion::tracking), ch = objective_index(job, Criterion::chattering);
    for (const EpsilonResult& e : cf.epsilon) {
      EpsilonRecord one{e.eps, e.found, e.evaluations, std::nullopt, std::nullopt, std::nullopt};
      if (e.found) {
        // how much better the epsilon optimum tracks than the front does at its chattering
        const double chat = e.point.objectives[static_cast<std::size_t>(ch)];
        const double along = front_tracking_at(job, cf.front, chat);
        one.point = pareto_point_record(job, space, e.point, nullptr);
        one.front_tracking = std::isfinite(along) ? json(along) : json("none");
        one.improvement = std::isfinite(along) ? (along - e.point.objectives[static_cast<std::size_t>(t)]) / along : 0.0;
      }
      c.epsilon.push_back(one);
    }
    c.hypervolume = hypervolume(cf.front, job.reference);
    c.hypervolume_share = c.hypervolume / box;
    c.paper = pareto_point_record(job, space, cf.paper, nullptr);
    out.controllers.push_back(std::move(c));
  }
  for (std::size_t a = 0; a < fronts.size(); ++a)
    for (std::size_t b = 0; b < fronts.size(); ++b)
      if (a != b)
        out.dominance[job.spaces[a].law().name][job.spaces[b].law().name] = dominated_share(fronts[a].front, fronts[b].front);
  for (std::size_t i = 0; i < marks.size(); ++i)
    out.marks.push_back({marks[i].label, marks[i].gains, objective_values(job, mark_points[i].objectives),
                         mark_points[i].feasible, mark_points[i].violation, metrics_json(mark_points[i].scenarios)});
  out.job = to_json(job);
  out.objectives = job.objectives;
  out.reference = job.reference;
  return out;
}

void ParetoResult::validate(const Where& at) const {
  if (threads < 1 || threads > 1024) (at / "threads").fail("must be in [1, 1024]", std::to_string(threads));
  if (!(timings.seconds >= 0)) (at / "timings" / "seconds").fail("must be >= 0", timings.seconds);
  if (!provenance.is_object()) (at / "provenance").fail("must be an object", format_json(provenance));
  for (std::size_t k = 0; k < controllers.size(); ++k) {
    const Controller& c = controllers[k];
    const Where ck = (at / "controllers")[k];
    if (c.generations < 0) (ck / "generations").fail("must be >= 0", std::to_string(c.generations));
    if (c.evaluations < 0) (ck / "evaluations").fail("must be >= 0", std::to_string(c.evaluations));
    for (std::size_t i = 0; i < c.epsilon.size(); ++i) {
      const EpsilonRecord& e = c.epsilon[i];
      if (e.evaluations < 0) ((ck / "epsilon")[i] / "evaluations").fail("must be >= 0", std::to_string(e.evaluations));
      if (e.found && !e.point) ((ck / "epsilon")[i] / "point").fail("is required", "nothing");
    }
  }
}

void PickedPoint::validate(const Where& at) const {
  if (index < 0) (at / "index").fail("must be >= 0", std::to_string(index));
  if (!provenance.is_object()) (at / "provenance").fail("must be an object", format_json(provenance));
}

namespace {

Eigen::VectorXd as_vector(const std::vector<double>& u) {
  return Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
}
std::vector<double> as_std(const Eigen::VectorXd& u) { return std::vector<double>(u.data(), u.data() + u.size()); }

/// A finished controller's front, paper point, held-out runs and epsilon points, evaluated from
/// their parameters: how run_pareto completes a controller, and how a resume rebuilds one.
ControllerFront complete_front(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set,
                               const std::optional<ScenarioSet>& held, const ParetoCheckpoint::Finished& f) {
  ControllerFront cf;
  const MoBatch batch = scenario_batch(job, space, set);
  Evaluator ev(batch);
  std::vector<Eigen::VectorXd> us;
  for (const auto& u : f.front_u) us.push_back(as_vector(u));
  if (!us.empty()) cf.front = ev.evaluate(us);
  cf.evaluations = f.evaluations;
  cf.generations = f.generations;
  cf.paper = point_of(job, set, space.base(), space.extract(space.base()));
  if (held && !cf.front.empty()) {
    std::vector<Gains> gains;
    for (const ParetoPoint& p : cf.front) gains.push_back(space.apply(p.x));
    cf.held_out = held->evaluate(gains);
  }
  for (std::size_t l = 0; l < f.eps.size(); ++l) {
    EpsilonResult e;
    e.eps = f.eps[l];
    e.evaluations = f.eps_evaluations[l];
    e.found = !f.eps_u[l].empty();
    if (e.found) e.point = ev.evaluate({as_vector(f.eps_u[l])})[0];
    cf.epsilon.push_back(e);
  }
  return cf;
}

}  // namespace

std::vector<double> epsilon_levels(const ParetoJob& job, const std::vector<ParetoPoint>& front) {
  const int c = objective_index(job, Criterion::chattering), t = objective_index(job, Criterion::tracking);
  if (job.epsilon.levels <= 0 || c < 0 || t < 0 || front.empty()) return {};
  double lo = INFINITY, hi = 0;
  for (const ParetoPoint& p : front) {
    lo = std::min(lo, p.objectives[static_cast<std::size_t>(c)]);
    hi = std::max(hi, p.objectives[static_cast<std::size_t>(c)]);
  }
  std::vector<double> levels;
  for (int l = 1; l <= job.epsilon.levels; ++l)
    levels.push_back(lo * std::pow(hi / lo, static_cast<double>(l) / (job.epsilon.levels + 1)));
  return levels;
}

namespace {

/// The epsilon runs of a front (EpsilonCheck), recorded into `f`.
void run_epsilon_checks(const ParetoJob& job, const GainsSpace& space, const ScenarioSet& set,
                        const std::vector<ParetoPoint>& front, const std::atomic<bool>* stop,
                        ParetoCheckpoint::Finished& f) {
  const int c = objective_index(job, Criterion::chattering), t = objective_index(job, Criterion::tracking);
  const auto chat = [&](const ParetoPoint& p) { return p.objectives[static_cast<std::size_t>(c)]; };
  const auto track = [&](const ParetoPoint& p) { return p.objectives[static_cast<std::size_t>(t)]; };
  for (const double eps : epsilon_levels(job, front)) {
    const ParetoPoint* start = &front.front();  // the best-tracking front point with chattering <= eps
    bool any = false;
    for (const ParetoPoint& p : front)
      if (chat(p) <= eps && (!any || track(p) < track(*start))) {
        start = &p;
        any = true;
      }
    const EpsilonRun run = epsilon_run(job, space, set, eps, space.space().to_unit(start->x), stop);
    f.eps.push_back(eps);
    f.eps_evaluations.push_back(run.evaluations);
    f.eps_u.push_back(run.found ? as_std(space.space().to_unit(run.point.x)) : std::vector<double>{});
  }
}

}  // namespace

MoState mo_search(int dim, int nobj, const MoBatch& batch, const ParetoSearchOptions& options, std::size_t stream,
                  const std::vector<Eigen::VectorXd>& first, const MoState* resume,
                  const std::function<void(const MoState&)>& after_generation, const std::atomic<bool>* stop,
                  bool& interrupted) {
  interrupted = false;
  Evaluator ev(batch);
  const pagmo::problem problem(UnitBoxProblem{&ev, static_cast<unsigned>(dim), static_cast<unsigned>(nobj)});
  pagmo::population pop(problem, 0u, generation_seed(options.seed, stream, 0));
  MoState state;
  if (resume) {  // the population as it was (no evaluation), the archive as given
    state.generation = resume->generation;
    ev.evaluations = resume->evaluations;
    ev.archive = resume->archive;
    for (std::size_t i = 0; i < resume->population_u.size(); ++i) {
      if (resume->population_u[i].size() != static_cast<std::size_t>(dim) ||
          resume->population_f[i].size() != static_cast<std::size_t>(nobj))
        throw InputError("checkpoint: the population does not fit the job's space and objectives");
      pop.push_back(resume->population_u[i], resume->population_f[i]);
    }
  } else {
    const std::vector<ParetoPoint> points = ev.evaluate(first);
    for (std::size_t i = 0; i < first.size(); ++i) pop.push_back(as_std(first[i]), Evaluator::fitness({points[i]}));
  }
  const auto snapshot = [&] {
    state.evaluations = ev.evaluations;
    state.population_u = pop.get_x();
    state.population_f = pop.get_f();
    state.archive = ev.archive;
    return state;
  };
  if (after_generation && !resume) after_generation(snapshot());
  while (state.generation < options.generations) {
    if (stop && stop->load()) {
      interrupted = true;
      break;
    }
    // a fresh algorithm per generation, seeded by (seed, stream, generation): the population
    // carries all the state, so a resumed search continues exactly as an uninterrupted one
    const unsigned seed = generation_seed(options.seed, stream, state.generation + 1);
    if (options.algorithm == MoAlgorithm::nsga2) {
      pagmo::nsga2 nsga(1u, 0.95, 10., 1.0 / dim, 50., seed);
      nsga.set_bfe(pagmo::bfe(GenerationBatch{&ev}));
      pop = pagmo::algorithm(nsga).evolve(pop);
    } else {
      const unsigned neighbours = std::min(20u, static_cast<unsigned>(options.population) - 1);
      pop = pagmo::algorithm(pagmo::moead(1u, "random", "tchebycheff", neighbours, 1.0, 0.5, 20., 0.9, 2u, true, seed))
                .evolve(pop);
    }
    ++state.generation;
    if (after_generation) after_generation(snapshot());
  }
  return snapshot();
}

namespace {

/// The first population of controller k: the paper gains and uniform points from the job's seed.
std::vector<Eigen::VectorXd> first_population(const ParetoJob& job, const GainsSpace& space, std::size_t k) {
  std::vector<Eigen::VectorXd> first = {space.space().to_unit(space.extract(space.base()))};
  std::mt19937_64 rng(job.search.seed + k);
  for (int i = 1; i < job.search.population; ++i) {
    Eigen::VectorXd u(space.size());
    for (int d = 0; d < space.size(); ++d) u[d] = uniform01(rng);
    first.push_back(u);
  }
  return first;
}

/// The search state of a checkpoint taken mid-controller (its archive's points evaluated again),
/// moved out of `cp`; none if the checkpoint is between controllers.
std::optional<MoState> resumed_state(ParetoCheckpoint& cp, const MoBatch& batch) {
  if (cp.population_u.empty()) return std::nullopt;
  MoState resume;
  resume.generation = cp.generation;
  resume.evaluations = cp.evaluations;
  resume.population_u = cp.population_u;
  resume.population_f = cp.population_f;
  std::vector<Eigen::VectorXd> us;
  for (const auto& u : cp.archive_u) us.push_back(as_vector(u));
  if (!us.empty()) {
    Evaluator again(batch);
    again.evaluate(us);
    resume.archive = again.archive;
  }
  cp.population_u.clear();
  cp.population_f.clear();
  cp.archive_u.clear();
  return resume;
}

}  // namespace

ParetoResult run_pareto(const ParetoJob& job, const std::vector<ParetoMark>& marks, ParetoHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  const ScenarioSet set(job.scenarios, CostWeights{}, Aggregation::mean, job.source, job.threads);
  std::optional<ScenarioSet> held;
  if (!job.held_out.empty())
    held.emplace(job.held_out, CostWeights{}, Aggregation::mean, job.source + " (held out)", job.threads);
  ParetoCheckpoint cp;
  if (hooks.resume) cp = *hooks.resume;
  if (cp.finished.size() > job.spaces.size())
    throw InputError("checkpoint: " + std::to_string(cp.finished.size()) + " finished controllers, the job has " +
                     std::to_string(job.spaces.size()));
  const double seconds_before = cp.seconds;
  const auto now = [&] {
    return seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  bool interrupted = false;
  std::vector<ControllerFront> fronts;
  for (std::size_t k = 0; k < cp.finished.size(); ++k)
    fronts.push_back(complete_front(job, job.spaces[k], set, held, cp.finished[k]));

  for (std::size_t k = cp.finished.size(); k < job.spaces.size() && !interrupted; ++k) {
    const GainsSpace& space = job.spaces[k];
    const int dim = space.size();
    const MoBatch batch = scenario_batch(job, space, set);
    const std::vector<Eigen::VectorXd> first = first_population(job, space, k);
    const std::optional<MoState> resume = resumed_state(cp, batch);
    const auto checkpoint = [&](const MoState& st) {
      if (!hooks.on_checkpoint) return;
      ParetoCheckpoint c = cp;
      c.generation = st.generation;
      c.evaluations = st.evaluations;
      c.seconds = now();
      c.population_u = st.population_u;
      c.population_f = st.population_f;
      for (const ParetoPoint& p : st.archive) c.archive_u.push_back(as_std(p.u));
      hooks.on_checkpoint(c);
    };
    const auto after_generation = [&](const MoState& st) {
      if (hooks.on_generation)
        hooks.on_generation({k, st.generation, st.evaluations, st.archive.size(), hypervolume(st.archive, job.reference), now()});
      if (st.generation > 0 && st.generation % job.checkpoint_every == 0 && st.generation < job.search.generations)
        checkpoint(st);
    };
    const MoState end = mo_search(dim, static_cast<int>(job.objectives.size()), batch, job.search, k, first,
                                  resume ? &*resume : nullptr, after_generation, hooks.stop, interrupted);
    ParetoCheckpoint::Finished f;
    const std::vector<ParetoPoint> front = sorted_front(end.archive);
    for (const ParetoPoint& p : front) f.front_u.push_back(as_std(p.u));
    f.generations = end.generation;
    f.evaluations = end.evaluations;
    if (interrupted) {  // the front so far, without epsilon runs, and where to continue
      checkpoint(end);
      fronts.push_back(complete_front(job, space, set, held, f));
      break;
    }
    run_epsilon_checks(job, space, set, front, hooks.stop, f);
    cp.finished.push_back(f);
    cp.generation = 0;
    cp.evaluations = 0;
    fronts.push_back(complete_front(job, space, set, held, f));
    if (hooks.on_checkpoint) {
      ParetoCheckpoint c = cp;
      c.seconds = now();
      hooks.on_checkpoint(c);
    }
  }
  std::vector<ParetoPoint> mark_points;
  for (const ParetoMark& m : marks) mark_points.push_back(point_of(job, set, m.gains, Eigen::VectorXd()));
  ParetoResult result = pareto_result(job, fronts, marks, mark_points);
  result.interrupted = interrupted;
  result.threads = set.threads();
  result.timings.seconds = now();
  return result;
}

}  // namespace smctune