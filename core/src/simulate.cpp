#include "smctune/simulate.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/arm.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"

#include "loop_tangent.hpp"

namespace smctune {

using nlohmann::json;

namespace {

/// The model spec as a model: its engine keys (the plant's only) left out.
nlohmann::json model_json(const ModelSpec& spec) {
  json j = to_json(spec);
  for (const char* key : {"engine", "integrator", "timestep"}) j.erase(key);
  return j;
}

}  // namespace

PreparedExperiment::PreparedExperiment(Experiment e, const Where& at, const Reference* built)
    : experiment(std::move(e)) {
  const ModelSpec& p = experiment.plant;
  const ModelSpec& c = experiment.controller_model;
  if (p.is_urdf()) {
    chain_plant.emplace(p.resolve_urdf(at / "plant"));
    chain_controller_model.emplace(c.resolve_urdf(at / "controller_model"));
    reference = built ? *built : make_reference(*chain_controller_model, experiment.reference, at);
    plant_is_controller_model = model_json(p) == model_json(c);
    initial_error = for_joints(experiment.initial_error, chain_plant->dof(), at / "initial_error");
  } else {
    plant.emplace(p.resolve(at / "plant"));
    controller_model.emplace(c.resolve(at / "controller_model"));
    reference = built ? *built : make_reference(*controller_model, experiment.reference, at);
    plant_is_controller_model = to_json(plant->params()) == to_json(controller_model->params());
    initial_error = for_joints(experiment.initial_error, kDof, at / "initial_error");
  }
  if (experiment.plant.engine == PlantEngine::mujoco) {
    check_plant_engine(experiment, at / "plant");
    MujocoOptions options = experiment.plant.mujoco;
    if (experiment.loop) options.actuator_time_constant = experiment.loop->actuator_time_constant;
    mujoco = p.is_urdf() ? std::make_shared<const MujocoModel>(chain_plant->robot(), options, at / "plant")
                         : std::make_shared<const MujocoModel>(plant->params(), options, at / "plant");
  }
}

VecN PreparedExperiment::torque_limit() const {
  return is_urdf() ? chain_controller_model->torque_limit() : VecN(controller_model->params().torque_limit);
}

// ---- disturbance ------------------------------------------------------------------------------

Disturbance::Disturbance(const DisturbanceSpec& spec) : spec_(spec), rng_(spec.seed) {}

template <class Vec>
void Disturbance::draw(Vec& d) {
  for (int i = 0; i < d.size(); ++i)
    d[i] = spec_.amplitude *
           (spec_.distribution == DisturbanceDistribution::uniform ? uniform01(rng_) : normal_(rng_));
}

Vec6 Disturbance::next() {
  Vec6 d;
  draw(d);
  return d;
}

VecN Disturbance::next(int joints) {
  VecN d(joints);
  draw(d);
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

namespace {

/// The plant engine of a run: ours (SUNDIALS over our dynamics) or MuJoCo, with memory of its own.
std::unique_ptr<Plant> make_plant(const PreparedExperiment& px, const RobotModel& plant, double lag) {
  if (px.mujoco) return std::make_unique<MujocoPlant>(*px.mujoco);
  return std::make_unique<PlantIntegrator>(plant, px.experiment.sim.integrator, lag);
}
std::unique_ptr<ChainPlant> make_plant(const PreparedExperiment& px, const ChainArmModel& plant, double lag) {
  if (px.mujoco) return std::make_unique<ChainMujocoPlant>(*px.mujoco);
  return std::make_unique<ChainPlantIntegrator>(plant, px.experiment.sim.integrator, lag);
}

/// The value path's tangent policy (loop_tangent.hpp): none.
template <class Arm>
struct NoTangent {
  using Vec = typename Arm::Vec;
  template <class Model>
  auto make_plant(const PreparedExperiment& px, const Model& plant, double lag) {
    return smctune::make_plant(px, plant, lag);
  }
  void start(const LoopProfile*, const BasicTransport<Vec>*) {}
  void read(const BasicSensor<Vec>*, bool) {}
  void command(BasicController<Arm>&, const BasicControlInput<Arm>&, double) {}
  void saturate(const BasicControlOutput<Arm>&) {}
  void push(const BasicTransport<Vec>&, const Vec&) {}
  void hold(bool) {}
  void record(const Vec&, const Vec&, const Vec3&, const Vec3&, const Vec*) {}
  void finish(const Metrics&, bool) {}
};

template <class Arm>
SimResult run_loop(const PreparedExperiment& px, BasicController<Arm>& controller, Trace& tr) {
  NoTangent<Arm> none;
  return run_loop(px, controller, tr, none);
}

/// The experiment's plant and controller model of the arm kind `Arm`.
const RobotModel& plant_of(const PreparedExperiment& px, UrArm) { return *px.plant; }
const ChainArmModel& plant_of(const PreparedExperiment& px, ChainArm) { return *px.chain_plant; }
const RobotModel& controller_model_of(const PreparedExperiment& px, UrArm) { return *px.controller_model; }
const ChainArmModel& controller_model_of(const PreparedExperiment& px, ChainArm) { return *px.chain_controller_model; }

/// What the controller gets at sample k: the state as the sensor reads it (exactly, without one),
/// the reference, and the disturbance if the controller knows it.
template <class Arm, class Vec = typename Arm::Vec>
void fill_input(BasicControlInput<Arm>& in, const PreparedExperiment& px, std::size_t k, const Vec& q, const Vec& dq,
                const Vec& tau_d, BasicSensor<Vec>* sensor) {
  const Reference& ref = px.reference;
  in.t = ref.t[k];
  if (sensor) {
    sensor->read(q, dq, in.q, in.dq);
  } else {
    in.q = q;
    in.dq = dq;
  }
  in.q_d = ref.q.sample<Arm::kJoints>(k);
  in.dq_d = ref.dq.sample<Arm::kJoints>(k);
  in.qdd_d = ref.qdd.sample<Arm::kJoints>(k);
  if (px.experiment.disturbance.known_to_controller) in.tau_d_known = tau_d;
  else in.tau_d_known.setZero();
}

/// Under a real loop, what acts on the joints just after t_k: the actuator's torque, or the held command.
template <class Vec>
const Vec& applied_torque(const BasicTransport<Vec>& transport, double lag, const Vec& tau_a) {
  return lag > 0 ? tau_a : transport.split() > 0 ? transport.older() : transport.newer();
}

/// What the loop records at sample k: the state, the reference, the command and the torques, and
/// under a real loop what the controller read and what acts on the joints just after t_k (the
/// actuator's torque, or the held command).
template <class Arm, class Vec = typename Arm::Vec>
void record(Trace& tr, const PreparedExperiment& px, std::size_t k, const Vec& q, const Vec& dq,
            const BasicControlInput<Arm>& in, const BasicControlOutput<Arm>& out, const Vec& tau_d,
            const BasicTransport<Vec>* transport, double lag, const Vec& tau_a, const Vec3& p) {
  const Reference& ref = px.reference;
  tr.t.push_back(ref.t[k]);
  tr.q.push_back(q);
  tr.dq.push_back(dq);
  tr.q_d.push_back(ref.q.sample<Arm::kJoints>(k));
  tr.dq_d.push_back(ref.dq.sample<Arm::kJoints>(k));
  tr.tau.push_back(out.tau);
  tr.tau_cmd.push_back(out.tau_cmd);
  tr.tau_d.push_back(tau_d);
  tr.s.push_back(out.s);
  tr.p.push_back(p);
  tr.p_d.push_back(ref.p_d[k]);
  if (transport) {
    tr.q_m.push_back(in.q);
    tr.dq_m.push_back(in.dq);
    tr.tau_applied.push_back(applied_torque(*transport, lag, tau_a));
  }
}

/// A period dt cut in two by a fractional latency (`split` first) shares its rk4 substeps between
/// the parts in proportion to their lengths (each part at least one step), so the step length stays
/// about the period's: with one substep each part takes one.
void split_substeps(int substeps, double split, double dt, int& first, int& second) {
  if (split <= 0 || substeps <= 1) return;
  first = std::clamp(static_cast<int>(std::lround(substeps * split / dt)), 1, substeps - 1);
  second = substeps - first;
}

/// One control period [t, t1] of a real loop, with the actuator's lag and the substeps of each part.
struct RealPeriod {
  double t, t1, lag;
  int first_part_steps, second_part_steps;
};

/// Advances the plant through a real loop's period: one held torque per part, [t_k, t_k + split)
/// the older command, then the newer (the model terms M, nle of the sample only for the first).
template <class Arm, class Tangent, class Vec = typename Arm::Vec, class Mat = typename Arm::Mat>
bool advance_real_loop(BasicPlant<Arm>& plant, const BasicTransport<Vec>& transport, const RealPeriod& p, const Mat* M,
                       const Vec* nle, const Vec& tau_d, Vec& q, Vec& dq, Vec& tau_a, Tangent& tangent) {
  auto part = [&](double a, double b, const Vec& held, bool at_sample) {
    tangent.hold(&held == &transport.older());
    const Mat* m = at_sample ? M : nullptr;
    const Vec* c = at_sample ? nle : nullptr;
    if (p.lag > 0) return plant.advance_actuated(a, b, held, tau_d, q, dq, tau_a, m, c);
    return m ? plant.advance(a, b, held + tau_d, q, dq, *m, *c) : plant.advance(a, b, held + tau_d, q, dq);
  };
  const double split = transport.split();
  if (split <= 0) return part(p.t, p.t1, transport.newer(), true);
  plant.set_substeps(p.first_part_steps);
  const bool first = part(p.t, p.t + split, transport.older(), true);
  plant.set_substeps(p.second_part_steps);
  return first && part(p.t + split, p.t1, transport.newer(), false);
}

template <class Arm, class Tangent>
SimResult run_loop(const PreparedExperiment& px, BasicController<Arm>& controller, Trace& tr, Tangent& tangent) {
  using Vec = typename Arm::Vec;
  using Mat = typename Arm::Mat;
  const Experiment& ex = px.experiment;
  const Reference& ref = px.reference;
  const auto& plant_model = plant_of(px, Arm{});
  const auto& controller_model = controller_model_of(px, Arm{});
  const int joints = px.joints();
  const std::size_t n = ref.size();
  // The loop's stages (loop.hpp), only when one of its elements is on: the ideal loop runs as it
  // always has, bit for bit.
  const LoopProfile* loop = ex.loop && !ex.loop->ideal() ? &*ex.loop : nullptr;
  const double lag = loop ? loop->actuator_time_constant : 0.0;
  const auto plant_engine = tangent.make_plant(px, plant_model, lag);
  BasicPlant<Arm>& plant = *plant_engine;
  typename Arm::Workspace ws;
  Disturbance disturbance(ex.disturbance);
  controller.reset();
  tr.clear();
  tr.dt = ref.dt;
  tr.real_loop = loop != nullptr;
  tr.reserve(n, joints);

  SimResult res;
  Vec q = ref.q.sample<Arm::kJoints>(0) - Vec(px.initial_error), dq = ref.dq.sample<Arm::kJoints>(0);
  // Before the first command takes effect the arm is held by the controller model's gravity torque
  // at q(0): the transport's and the rate limiter's previous command and the actuator's state.
  std::optional<BasicSensor<Vec>> sensor;
  std::optional<BasicTransport<Vec>> transport;
  Vec tau_a = Vec::Zero(joints);
  int first_part_steps = 1, second_part_steps = 1;
  if (loop) {
    const Vec hold = gravity_torque(controller_model, ws, q);
    sensor.emplace(*loop, ref.dt, joints);
    transport.emplace(*loop, ref.dt, hold);
    tau_a = hold;
    split_substeps(ex.sim.integrator.substeps, transport->split(), ref.dt, first_part_steps, second_part_steps);
  }
  tangent.start(loop, loop ? &*transport : nullptr);
  // The controller's M and C dq + G belong to the plant's state only when it reads that state.
  const bool reuse_terms = px.plant_is_controller_model && (!loop || loop->exact_sensor());
  BasicControlInput<Arm> in(joints);
  BasicControlOutput<Arm> out(joints);
  const Vec no_disturbance = Vec::Zero(joints);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = ref.t[k];
    const Vec tau_d = ex.disturbance.enabled ? Vec(disturbance.next(joints)) : no_disturbance;
    fill_input(in, px, k, q, dq, tau_d, loop ? &*sensor : nullptr);
    tangent.read(loop ? &*sensor : nullptr, k == 0);
    tangent.command(controller, in, ref.dt);
    controller.compute(in, ref.dt, out);
    if (!out.tau_cmd.allFinite() || !out.s.allFinite()) {  // e.g. absurd gains overflow
      res.status = RunStatus::failed;
      res.reason = "non-finite controller torque at t = " + seconds(t) + " s";
      break;
    }
    tangent.saturate(out);
    if (loop) {
      transport->push(out.tau);
      tangent.push(*transport, out.tau);
    }

    record(tr, px, k, q, dq, in, out, tau_d, loop ? &*transport : nullptr, lag, tau_a,
           tool_position(plant_model, ws, q));
    tangent.record(q, out.tau, tr.p.back(), ref.p_d[k], loop ? &applied_torque(*transport, lag, tau_a) : nullptr);
    res.t_end = t;
    if (k + 1 == n) break;

    const double t1 = ref.t[k + 1];
    const Mat* M = reuse_terms && out.model_terms ? &out.M : nullptr;
    if (!loop) tangent.hold(false);
    const bool advanced =
        !loop ? (M ? plant.advance(t, t1, out.tau + tau_d, q, dq, *M, out.nle) : plant.advance(t, t1, out.tau + tau_d, q, dq))
              : advance_real_loop(plant, *transport, {t, t1, lag, first_part_steps, second_part_steps}, M,
                                  M ? &out.nle : nullptr, tau_d, q, dq, tau_a, tangent);
    if (!advanced) {
      res.status = RunStatus::failed;
      res.reason = "integrator: " + plant.error();
      break;
    }
    if (Eigen::Index joint; dq.cwiseAbs().maxCoeff(&joint) > ex.sim.speed_bound) {
      res.status = RunStatus::failed;
      res.reason = "joint " + std::to_string(joint + 1) + " speed " + fmt_g(std::abs(dq[joint])) + " rad/s above the " +
                   fmt_g(ex.sim.speed_bound) + " rad/s bound at t = " + seconds(t1) + " s";
      break;
    }
  }
  res.rhs_evaluations = plant.rhs_evaluations();
  res.metrics = compute_metrics(tr, px.torque_limit(), ex.sim.metrics);
  tangent.finish(res.metrics, tr.real_loop);
  return res;
}

}  // namespace

SimResult simulate(const PreparedExperiment& px, Controller& controller, Trace& tr) {
  if (px.is_urdf()) throw std::invalid_argument("simulate: a controller for a DH set on a URDF arm's experiment");
  return run_loop<UrArm>(px, controller, tr);
}

SimResult simulate(const PreparedExperiment& px, ChainController& controller, Trace& tr) {
  if (!px.is_urdf()) throw std::invalid_argument("simulate: a controller for a URDF arm on a DH set's experiment");
  return run_loop<ChainArm>(px, controller, tr);
}

SimResult simulate(const PreparedExperiment& px, const Gains& gains, Trace& trace) {
  gains.check_joints(px.joints(), Where("gains", ""));
  if (px.is_urdf()) {
    const auto controller = make_controller(*px.chain_controller_model, gains);
    return simulate(px, *controller, trace);
  }
  const auto controller = make_controller(*px.controller_model, gains);
  return simulate(px, *controller, trace);
}

void check_tangent(const Experiment& e, const Where& at) {
  if (e.plant.engine != PlantEngine::smctune)
    (at / "plant" / "engine").fail("exact derivatives need our engine (\"smctune\"): MuJoCo's steps are not differentiated",
                                   std::string("\"") + to_string(e.plant.engine) + "\"");
  if (e.sim.integrator.method != IntegratorMethod::rk4)
    (at / "simulation" / "integrator")
        .fail("exact derivatives need the fixed-step \"rk4\" method (an adaptive step's choice is not differentiated)",
              std::string("\"") + to_string(e.sim.integrator.method) + "\"");
}

SimResult simulate_tangent(const PreparedExperiment& px, const Gains& gains, const GainsTangent& dg, Trace& trace,
                           MetricsTangent& out) {
  check_tangent(px.experiment, Where(px.experiment.name.empty() ? "experiment" : px.experiment.name, ""));
  const int n = px.joints();
  gains.check_joints(n, Where("gains", ""));
  const int p = dg.empty() ? 0 : static_cast<int>(dg.front().cols());
  if (dg.size() != gains.law().gains.size() || p < 1 || p > kMaxTangentDirections)
    throw std::invalid_argument("simulate_tangent: one tangent per gain of " + std::string(gains.name()) +
                                " with 1 to " + std::to_string(kMaxTangentDirections) + " directions");
  for (const TangentN& t : dg)
    if (t.rows() != n || t.cols() != p)
      throw std::invalid_argument("simulate_tangent: gain tangents must be " + std::to_string(n) + " x " +
                                  std::to_string(p));
  const double dt = px.reference.dt;
  if (px.is_urdf()) {
    const auto controller = make_controller(*px.chain_controller_model, gains);
    detail::LoopTangent<ChainArm> tangent(*px.chain_plant, *px.chain_controller_model, dg, n, dt, out);
    return run_loop<ChainArm>(px, *controller, trace, tangent);
  }
  const auto controller = make_controller(*px.controller_model, gains);
  detail::LoopTangent<UrArm> tangent(*px.plant, *px.controller_model, dg, n, dt, out);
  return run_loop<UrArm>(px, *controller, trace, tangent);
}

}  // namespace smctune
