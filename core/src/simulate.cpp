#include "smctune/simulate.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/dynamics.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"

namespace smctune {

using nlohmann::json;

PreparedExperiment::PreparedExperiment(Experiment e, const Where& at)
    : experiment(std::move(e)),
      plant(experiment.plant.resolve(at / "plant")),
      controller_model(experiment.controller_model.resolve(at / "controller_model")),
      reference(make_reference(controller_model, experiment.reference, at)),
      plant_is_controller_model(to_json(plant.params()) == to_json(controller_model.params())) {
  prepare_plant_engine(at);
}

PreparedExperiment::PreparedExperiment(Experiment e, const Where& at, const Reference& built)
    : experiment(std::move(e)),
      plant(experiment.plant.resolve(at / "plant")),
      controller_model(experiment.controller_model.resolve(at / "controller_model")),
      reference(built),
      plant_is_controller_model(to_json(plant.params()) == to_json(controller_model.params())) {
  prepare_plant_engine(at);
}

void PreparedExperiment::prepare_plant_engine(const Where& at) {
  if (experiment.plant.engine == PlantEngine::mujoco) {
    check_plant_engine(experiment, at / "plant");
    MujocoOptions options = experiment.plant.mujoco;
    if (experiment.loop) options.actuator_time_constant = experiment.loop->actuator_time_constant;
    mujoco = std::make_shared<const MujocoModel>(plant.params(), options, at / "plant");
  }
}

// ---- disturbance ------------------------------------------------------------------------------

Disturbance::Disturbance(const DisturbanceSpec& spec) : spec_(spec), rng_(spec.seed) {}


Vec6 Disturbance::next() {
  Vec6 d;
  for (int i = 0; i < kDof; ++i)
    d[i] = spec_.amplitude *
           (spec_.distribution == DisturbanceDistribution::uniform ? uniform01(rng_) : normal_(rng_));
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
  // The loop's stages (loop.hpp), only when one of its elements is on: the ideal loop runs as it
  // always has, bit for bit.
  const LoopProfile* loop = ex.loop && !ex.loop->ideal() ? &*ex.loop : nullptr;
  const double lag = loop ? loop->actuator_time_constant : 0.0;
  // the plant engine: ours (SUNDIALS over our dynamics) or MuJoCo, with memory of this run's own
  const std::unique_ptr<Plant> plant_engine =
      px.mujoco ? std::unique_ptr<Plant>(std::make_unique<MujocoPlant>(*px.mujoco))
                : std::unique_ptr<Plant>(std::make_unique<PlantIntegrator>(px.plant, ex.sim.integrator, lag));
  Plant& plant = *plant_engine;
  Disturbance disturbance(ex.disturbance);
  controller.reset();
  tr.clear();
  tr.dt = ref.dt;
  tr.real_loop = loop != nullptr;
  tr.reserve(n);

  SimResult res;
  Vec6 q = ref.q[0] - ex.initial_error, dq = ref.dq[0];
  // Before the first command takes effect the arm is held by the controller model's gravity torque
  // at q(0): the transport's and the rate limiter's previous command and the actuator's state.
  std::optional<Sensor> sensor;
  std::optional<Transport> transport;
  Vec6 tau_a = Vec6::Zero();
  if (loop) {
    Workspace ws;
    const Vec6 hold = gravity_torque(px.controller_model, ws, q);
    sensor.emplace(*loop, ref.dt);
    transport.emplace(*loop, ref.dt, hold);
    tau_a = hold;
  }
  // A period cut in two by a fractional latency shares its rk4 substeps between the parts in
  // proportion to their lengths (each part at least one step), so the step length stays about the
  // period's: with one substep each part takes one.
  const int substeps = ex.sim.integrator.substeps;
  int first_part_steps = 1, second_part_steps = 1;
  if (loop && transport->split() > 0 && substeps > 1) {
    first_part_steps = std::clamp(static_cast<int>(std::lround(substeps * transport->split() / ref.dt)), 1, substeps - 1);
    second_part_steps = substeps - first_part_steps;
  }
  // The controller's M and C dq + G belong to the plant's state only when it reads that state.
  const bool reuse_terms = px.plant_is_controller_model && (!loop || loop->exact_sensor());
  ControlInput in;
  ControlOutput out;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = ref.t[k];
    const Vec6 tau_d = ex.disturbance.enabled ? disturbance.next() : Vec6::Zero();
    in.t = t;
    if (loop) {
      sensor->read(q, dq, in.q, in.dq);
    } else {
      in.q = q;
      in.dq = dq;
    }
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
    if (loop) transport->push(out.tau);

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
    if (loop) {
      tr.q_m.push_back(in.q);
      tr.dq_m.push_back(in.dq);
      // what acts on the joints just after t_k: the actuator's torque, or the held command
      tr.tau_applied.push_back(lag > 0 ? tau_a : transport->split() > 0 ? transport->older() : transport->newer());
    }
    res.t_end = t;
    if (k + 1 == n) break;

    const double t1 = ref.t[k + 1];
    const Mat6* M = reuse_terms && out.model_terms ? &out.M : nullptr;
    const Vec6* nle = M ? &out.nle : nullptr;
    bool advanced;
    if (!loop) {
      advanced = M ? plant.advance(t, t1, out.tau + tau_d, q, dq, *M, *nle)
                   : plant.advance(t, t1, out.tau + tau_d, q, dq);
    } else {
      // one held torque per part of the period: [t_k, t_k + split) the older command, then the newer
      auto part = [&](double a, double b, const Vec6& held, bool at_sample) {
        const Mat6* m = at_sample ? M : nullptr;
        const Vec6* c = at_sample ? nle : nullptr;
        if (lag > 0) return plant.advance_actuated(a, b, held, tau_d, q, dq, tau_a, m, c);
        return m ? plant.advance(a, b, held + tau_d, q, dq, *m, *c) : plant.advance(a, b, held + tau_d, q, dq);
      };
      const double split = transport->split();
      if (split > 0) {
        plant.set_substeps(first_part_steps);
        advanced = part(t, t + split, transport->older(), true);
        plant.set_substeps(second_part_steps);
        advanced = advanced && part(t + split, t1, transport->newer(), false);
      } else {
        advanced = part(t, t1, transport->newer(), true);
      }
    }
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
                   seconds(t1) + " s";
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
