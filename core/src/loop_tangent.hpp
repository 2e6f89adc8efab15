#pragma once
// Internal to simulate.cpp: the closed loop's forward sensitivities (docs/GRADIENTS.md). run_loop
// calls a tangent policy at each stage of a period; NoTangent's calls are empty (the value path),
// LoopTangent's carry the derivatives of every signal along P parameters (the gains' tangent) and
// sum those of the cost's metrics. The plant integrates its state's tangent with the state
// (BasicPlantIntegrator with directions); what each stage does to a tangent:
//   sensor     q_m, dq_m as the state's (encoder quantisation and noise: as if absent); the
//              difference estimator differentiates as it computes;
//   law        BasicController::tangent, then tau_cmd = RNEA(q_m, dq_m, v) by the chain kernels' tangent;
//   saturation zero where |tau_cmd| >= its limit, one-sided at the edge;
//   rate limit the previous command's where the limit acts, the command's elsewhere;
//   latency    the queued commands' tangents, held as the commands are;
//   metrics    tool RMS, effort and the total variations (sign(0) taken as 0); the saturation time
//              and a failed run's end have zero derivative.
#include <memory>
#include <type_traits>
#include <vector>

#include "smctune/arm.hpp"
#include "smctune/loop.hpp"
#include "smctune/plant.hpp"
#include "smctune/simulate.hpp"

namespace smctune::detail {

/// The chain kernels of an arm, for its tangent: a UR set's as chain_from_dh gives them.
inline ChainModel tangent_chain(const RobotModel& m) { return ChainModel(chain_from_dh(m.params())); }
inline const ChainModel& tangent_chain(const ChainArmModel& m) { return m.chain(); }

template <class Arm>
class LoopTangent {
 public:
  using Vec = typename Arm::Vec;
  using Model = typename Arm::Model;
  using Integrator = BasicPlantIntegrator<Arm>;

  LoopTangent(const Model& plant, const Model& controller, const GainsTangent& dg, int joints, double dt,
              MetricsTangent& out)
      : out_(out), plant_model_(plant), controller_model_(controller), plant_chain_(tangent_chain(plant)),
        controller_chain_(tangent_chain(controller)), dg_(dg), n_(joints),
        p_(dg.empty() ? 0 : static_cast<int>(dg.front().cols())), dt_(dt) {
    for (TangentN* t : {&dq_m_, &dv_m_, &dv_, &dtau_cmd_, &dtau_, &previous_, &last_tau_, &last_applied_})
      t->setZero(n_, p_);
    for (Eigen::VectorXd* g : {&tool_, &effort_, &variation_, &applied_variation_}) g->setZero(p_);
  }

  /// Our plant with the state's tangent (rk4; simulate_tangent checked the engine and the method).
  std::unique_ptr<BasicPlant<Arm>> make_plant(const PreparedExperiment& px, const Model&, double lag) {
    lag_ = lag;
    auto plant = std::make_unique<Integrator>(plant_model_, px.experiment.sim.integrator, lag, plant_chain_, p_);
    plant_ = plant.get();
    return plant;
  }
  void start(const LoopProfile* loop, const BasicTransport<Vec>* transport) {
    difference_ = loop && loop->velocity == VelocitySource::difference;
    if (transport) queue_.assign(static_cast<std::size_t>(transport->whole_periods() + 2), zero_);
    split_ = transport && transport->split() > 0;
  }
  /// The reading's tangent, from the state's.
  void read(const BasicSensor<Vec>* sensor, bool first) {
    const typename Integrator::StateTangent& s = plant_->state_tangent();
    dq_m_ = s.q;
    if (!difference_) {
      dv_m_ = s.dq;
      return;
    }
    const TangentN x = first ? s.dq : TangentN((s.q - previous_) / dt_);
    dv_m_ = first ? x : TangentN(dv_m_ + sensor->smoothing() * (x - dv_m_));
    previous_ = s.q;
  }
  /// The law's tangent and the command's, tau_cmd = M v + C dq + G (+ friction) at the reading.
  void command(BasicController<Arm>& controller, const BasicControlInput<Arm>& in, double dt) {
    controller.tangent(in, dt, dg_, dq_m_, dv_m_, v_, dv_);
    inverse_dynamics_tangent(controller_chain_, VecN(in.q), VecN(in.dq), VecN(v_), dq_m_, dv_m_, dv_,
                             dtau_cmd_);
    if (has_friction(controller_model_))
      dtau_cmd_ += friction_slope(controller_model_, in.dq).asDiagonal() * dv_m_;
  }
  void saturate(const BasicControlOutput<Arm>& out) {
    const Vec& limit = torque_limit(controller_model_);
    dtau_ = dtau_cmd_;
    for (int i = 0; i < n_; ++i)
      if (!(std::abs(out.tau_cmd[i]) < limit[i])) dtau_.row(i).setZero();
  }
  /// After the transport's push of `command` (the saturated torque): its tangent, rate-limited.
  void push(const BasicTransport<Vec>& transport, const Vec& command) {
    const TangentN& before = at(0);
    TangentN shaped = dtau_;
    const Vec& now = transport.latest();
    for (int i = 0; i < n_; ++i)
      if (now[i] != command[i]) shaped.row(i) = before.row(i);  // the rate limit acts: prev +- step
    queue_[static_cast<std::size_t>(pushed_ % static_cast<long>(queue_.size()))] = shaped;
    ++pushed_;
  }
  /// The tangent of the torque held on the next advance: the saturated command's (ideal loop), or
  /// the queued command's of the part (older: the first part of a period cut by the latency).
  void hold(bool older) {
    if (queue_.empty()) return plant_->hold_tangent(dtau_);
    plant_->hold_tangent(queued(older));
  }
  /// Sample k's contribution to the metrics' derivatives: the tool error, the effort, the total
  /// variations of the command and (real loop) of the applied torque.
  void record(const Vec& q, const Vec& tau, const Vec3& p, const Vec3& p_d, const Vec* applied) {
    const typename Integrator::StateTangent& s = plant_->state_tangent();
    geometric_jacobian(plant_chain_, ws_, VecN(q), jacobian_);
    const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxTangentDirections> dp =
        jacobian_.topRows<3>() * s.q;
    tool_.noalias() += dp.transpose() * (p - p_d);  // no temporary: nothing allocated per period
    for (int i = 0; i < n_; ++i) effort_ += (2 * tau[i] * dt_) * dtau_.row(i).transpose();
    if (samples_ > 0)
      for (int i = 0; i < n_; ++i)
        variation_ += law_sign(tau[i] - last_tau_value_[i]) * (dtau_.row(i) - last_tau_.row(i)).transpose();
    last_tau_ = dtau_;
    last_tau_value_ = tau;
    if (applied) {
      const TangentN& da = lag_ > 0 ? s.tau_a : queued(split_);
      if (samples_ > 0)
        for (int i = 0; i < n_; ++i)
          applied_variation_ +=
              law_sign((*applied)[i] - last_applied_value_[i]) * (da.row(i) - last_applied_.row(i)).transpose();
      last_applied_ = da;
      last_applied_value_ = *applied;
    }
    ++samples_;
  }
  /// The metrics' derivatives, from the run's metrics (the values they differentiate).
  void finish(const Metrics& m, bool real_loop) {
    MetricsTangent& out = out_;
    const double n = static_cast<double>(samples_);
    out.tool_rms = m.tool_rms > 0 ? Eigen::VectorXd(tool_ / (n * m.tool_rms)) : Eigen::VectorXd::Zero(p_);
    out.effort_total = effort_;
    out.torque_variation_total = variation_ / (n * dt_);
    out.applied_torque_variation_total = real_loop ? Eigen::VectorXd(applied_variation_ / (n * dt_)) : out.torque_variation_total;
  }

 private:
  static double law_sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }
  /// The tangent of the command the transport holds: older() or newer() (BasicTransport).
  const TangentN& queued(bool older) const {
    const int whole = static_cast<int>(queue_.size()) - 2;
    return at(older ? whole + 1 : whole);
  }
  /// The command pushed `age` samples ago (the hold, zero tangent, before any).
  const TangentN& at(int age) const {
    if (age >= pushed_) return zero_;
    return queue_[static_cast<std::size_t>((pushed_ - 1 - age) % static_cast<long>(queue_.size()))];
  }

  MetricsTangent& out_;
  const Model& plant_model_;
  const Model& controller_model_;
  // UR sets: chain_from_dh's chains, owned; URDF arms: the model's own
  std::conditional_t<Arm::kJoints == Eigen::Dynamic, const ChainModel&, ChainModel> plant_chain_, controller_chain_;
  const GainsTangent& dg_;
  const int n_, p_;
  const double dt_;
  double lag_ = 0;
  Integrator* plant_ = nullptr;
  bool difference_ = false, split_ = false;
  ChainWorkspace ws_;
  JacobianN jacobian_;
  Vec v_ = Vec::Zero(n_);
  TangentN dq_m_, dv_m_, dv_, dtau_cmd_, dtau_, previous_, last_tau_, last_applied_;
  const TangentN zero_ = TangentN::Zero(n_, p_);
  Vec last_tau_value_ = Vec::Zero(n_), last_applied_value_ = Vec::Zero(n_);
  std::vector<TangentN> queue_;
  long pushed_ = 0;
  long samples_ = 0;
  Eigen::VectorXd tool_, effort_, variation_, applied_variation_;
};

}  // namespace smctune::detail
