#include "smctune/simulate.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"

namespace smctune {

using nlohmann::json;

PreparedExperiment::PreparedExperiment(Experiment e, const std::string& source)
    : experiment(std::move(e)),
      plant(experiment.plant.resolve(Where(source, "plant"))),
      controller_model(experiment.controller_model.resolve(Where(source, "controller_model"))),
      reference(make_reference(controller_model, experiment.reference, source)),
      plant_is_controller_model(to_json(plant.params()) == to_json(controller_model.params())) {
  prepare_plant_engine(source);
}

PreparedExperiment::PreparedExperiment(Experiment e, const std::string& source, const Reference& built)
    : experiment(std::move(e)),
      plant(experiment.plant.resolve(Where(source, "plant"))),
      controller_model(experiment.controller_model.resolve(Where(source, "controller_model"))),
      reference(built),
      plant_is_controller_model(to_json(plant.params()) == to_json(controller_model.params())) {
  prepare_plant_engine(source);
}

void PreparedExperiment::prepare_plant_engine(const std::string& source) {
  if (experiment.plant.engine == PlantEngine::mujoco) {
    check_plant_engine(experiment, Where(source, "plant"));
    mujoco = std::make_shared<const MujocoModel>(plant.params(), experiment.plant.mujoco, source,
                                                 "plant");
  }
}

// ---- disturbance ------------------------------------------------------------------------------

Disturbance::Disturbance(const DisturbanceSpec& spec) : spec_(spec), rng_(spec.seed) {}


Vec6 Disturbance::next() {
  Vec6 d;
  for (int i = 0; i < kDof; ++i) {
    double x;
    if (spec_.distribution == DisturbanceDistribution::uniform) {
      x = uniform01(rng_);
    } else if (has_spare_) {
      x = spare_normal_;
      has_spare_ = false;
    } else {  // Box-Muller on portable uniforms (std::normal_distribution is not portable)
      const double u1 = 1.0 - uniform01(rng_), u2 = uniform01(rng_);
      const double r = std::sqrt(-2.0 * std::log(u1)), a = 2 * kPi * u2;
      x = r * std::cos(a);
      spare_normal_ = r * std::sin(a);
      has_spare_ = true;
    }
    d[i] = spec_.amplitude * x;
  }
  return d;
}

// ---- the closed loop --------------------------------------------------------------------------

namespace {
std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}
std::string seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", t);
  return buf;
}
}  // namespace

const char* to_string(RunStatus status) {
  return status == RunStatus::failed ? "failed" : "completed";
}

SimResult simulate(const PreparedExperiment& px, Controller& controller, Trace& tr) {
  const Experiment& ex = px.experiment;
  const Reference& ref = px.reference;
  const std::size_t n = ref.size();
  // the plant engine: ours (SUNDIALS over our dynamics) or MuJoCo, with memory of this run's own
  const std::unique_ptr<Plant> plant_engine =
      px.mujoco ? std::unique_ptr<Plant>(std::make_unique<MujocoPlant>(*px.mujoco))
                : std::unique_ptr<Plant>(std::make_unique<PlantIntegrator>(px.plant, ex.sim.integrator));
  Plant& plant = *plant_engine;
  Disturbance disturbance(ex.disturbance);
  controller.reset();
  tr.clear();
  tr.dt = ref.dt;
  tr.reserve(n);

  SimResult res;
  Vec6 q = ref.q[0] - ex.initial_error, dq = ref.dq[0];
  ControlInput in;
  ControlOutput out;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = ref.t[k];
    const Vec6 tau_d = ex.disturbance.enabled ? disturbance.next() : Vec6::Zero();
    in.t = t;
    in.q = q;
    in.dq = dq;
    in.q_d = ref.q[k];
    in.dq_d = ref.dq[k];
    in.qdd_d = ref.qdd[k];
    in.tau_d_known = ex.disturbance.known_to_controller ? tau_d : Vec6::Zero();
    controller.compute(in, ref.dt, out);
    if (!out.tau_cmd.allFinite() || !out.s.allFinite()) {  // e.g. absurd gains overflow
      res.status = RunStatus::failed;
      res.reason = "non-finite controller torque at t = " + seconds(t) + " s";
      break;
    }

    tr.t.push_back(t);
    tr.q.push_back(q);
    tr.dq.push_back(dq);
    tr.q_d.push_back(ref.q[k]);
    tr.dq_d.push_back(ref.dq[k]);
    tr.tau.push_back(out.tau);
    tr.tau_cmd.push_back(out.tau_cmd);
    tr.tau_d.push_back(tau_d);
    tr.s.push_back(out.s);
    tr.p.push_back(tool_position(px.plant, q));
    tr.p_d.push_back(ref.p_d[k]);
    res.t_end = t;
    if (k + 1 == n) break;

    const bool advanced =
        px.plant_is_controller_model && out.model_terms
            ? plant.advance(t, ref.t[k + 1], out.tau + tau_d, q, dq, out.M, out.nle)
            : plant.advance(t, ref.t[k + 1], out.tau + tau_d, q, dq);
    if (!advanced) {
      res.status = RunStatus::failed;
      res.reason = "integrator: " + plant.error();
      break;
    }
    Eigen::Index joint;
    if (dq.cwiseAbs().maxCoeff(&joint) > ex.sim.speed_bound) {
      res.status = RunStatus::failed;
      res.reason = "joint " + std::to_string(joint + 1) + " speed " + fmt_g(std::abs(dq[joint])) +
                   " rad/s above the " + fmt_g(ex.sim.speed_bound) + " rad/s bound at t = " +
                   seconds(ref.t[k + 1]) + " s";
      break;
    }
  }
  res.rhs_evaluations = plant.rhs_evaluations();
  res.metrics = compute_metrics(tr, px.controller_model.params().torque_limit, ex.sim.metrics);
  return res;
}

SimResult simulate(const PreparedExperiment& px, const Gains& gains, Trace& trace) {
  const auto controller = make_controller(px.controller_model, gains);
  return simulate(px, *controller, trace);
}

}  // namespace smctune
