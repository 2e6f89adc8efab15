#pragma once
// The two kinds of arm the closed loop runs (issue #20, item 3; docs/CHAIN.md "The N-joint loop"):
// a UR parameter set (RobotModel: six joints, the UR-specialised kernels of dynamics.hpp, fixed-size
// Vec6 arithmetic, the fast path) and any serial arm from URDF (ChainArmModel: 1 to kMaxJoints
// joints, the generic kernels of chain.hpp, VecN arithmetic). The laws, the plant integrator, the
// loop's stages and simulate() are templates on these two traits; every one is instantiated for
// both, so a UR set keeps its fixed-size code (and its bits) and a URDF arm needs no second copy.
//
// The functions below give the templates one spelling for what differs between the two models.
#include <string>

#include "smctune/chain.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/urdf.hpp"

namespace smctune {

/// A URDF arm compiled for the loop: the chain's kernels with the limits and the joint friction
/// that a Chain does not hold. Built once, shared read-only by every thread.
class ChainArmModel {
 public:
  explicit ChainArmModel(UrdfRobot robot);  ///< validates the chain, the limits and the friction
  const UrdfRobot& robot() const { return robot_; }
  const ChainModel& chain() const { return chain_; }
  const std::string& name() const { return robot_.name; }
  int dof() const { return chain_.dof(); }
  const VecN& torque_limit() const { return robot_.limits.effort; }
  bool has_friction() const { return friction_; }
  /// tau_f = viscous .* dq + coulomb .* tanh(dq / v0), v0 = JointFriction's default (0.01 rad/s),
  /// as a UR set's JointFriction::torque; the joint feels -tau_f.
  VecN friction_torque(const VecN& dq) const;
  VecN friction_slope(const VecN& dq) const;  ///< d tau_f / d dq per joint (JointFriction::slope)

 private:
  UrdfRobot robot_;
  ChainModel chain_;
  bool friction_ = false;
};

/// A UR parameter set: six joints, the UR kernels.
struct UrArm {
  using Model = RobotModel;
  using Vec = Vec6;
  using Mat = Mat6;
  using Workspace = smctune::Workspace;
  static constexpr int kJoints = kDof;  ///< known at compile time: the joint loops unroll
};

/// Any serial arm from URDF: n joints, the generic kernels.
struct ChainArm {
  using Model = ChainArmModel;
  using Vec = VecN;
  using Mat = MatN;
  using Workspace = ChainWorkspace;
  static constexpr int kJoints = Eigen::Dynamic;
};

inline constexpr int dof(const RobotModel&) { return kDof; }
inline int dof(const ChainArmModel& m) { return m.dof(); }
inline const Vec6& torque_limit(const RobotModel& m) { return m.params().torque_limit; }
inline const VecN& torque_limit(const ChainArmModel& m) { return m.torque_limit(); }
inline bool has_friction(const RobotModel& m) { return m.params().friction.any(); }
inline bool has_friction(const ChainArmModel& m) { return m.has_friction(); }
inline Vec6 friction_torque(const RobotModel& m, const Vec6& dq) { return m.params().friction.torque(dq); }
inline VecN friction_torque(const ChainArmModel& m, const VecN& dq) { return m.friction_torque(dq); }
inline Vec6 friction_slope(const RobotModel& m, const Vec6& dq) { return m.params().friction.slope(dq); }
inline VecN friction_slope(const ChainArmModel& m, const VecN& dq) { return m.friction_slope(dq); }

/// The chain kernels on a ChainArmModel, spelled as the UR kernels are.
inline void mass_matrix_and_nonlinear_effects(const ChainArmModel& m, ChainWorkspace& ws, const VecN& q,
                                              const VecN& dq, MatN& M, VecN& nle) {
  mass_matrix_and_nonlinear_effects(m.chain(), ws, q, dq, M, nle);
}
inline VecN forward_dynamics(const ChainArmModel& m, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                             const VecN& tau) {
  return forward_dynamics(m.chain(), ws, q, dq, tau);
}
inline VecN gravity_torque(const ChainArmModel& m, ChainWorkspace& ws, const VecN& q) {
  return gravity_torque(m.chain(), ws, q);
}
/// Forward dynamics from M(q) and C dq + G computed at the state (by mass_matrix_and_nonlinear_effects):
/// the same bits as forward_dynamics there. The UR form needs no workspace; the chain's solves in it.
inline Vec6 forward_dynamics_from_terms(const RobotModel&, Workspace&, const Mat6& M, const Vec6& nle, const Vec6& tau) {
  return forward_dynamics(M, nle, tau);
}
inline VecN forward_dynamics_from_terms(const ChainArmModel& m, ChainWorkspace& ws, const MatN& M, const VecN& nle,
                                        const VecN& tau) {
  return forward_dynamics_from_terms(m.chain(), ws, M, nle, tau);
}
inline Vec3 tool_position(const ChainArmModel& m, ChainWorkspace& ws, const VecN& q) {
  return tool_pose(m.chain(), ws, q).translation();
}
inline Vec3 tool_position(const RobotModel& m, Workspace&, const Vec6& q) { return tool_position(m, q); }

/// The switching acceleration at which a term alone saturates a joint at q: min_i tau_max_i / M_ii(q)
/// [rad/s^2], and the joint (0-based) where it does (the reason of SMC gains' upper bounds).
struct Authority {
  double acceleration = 0;
  int joint = 0;
};
Authority switching_authority(const ChainArmModel& model, const VecN& q);

}  // namespace smctune
