#pragma once
// The controller interface shared by every law (law.hpp lists the laws and their gains): the paper's
// computed-torque control (eq. 33), SMC with the exponential reaching law (eq. 34), SMC with the
// improved reaching law and nonlinear surface (eqs. 4, 22, 23, 28), and the rivals super-twisting
// SMC and nonsingular fast terminal SMC (docs/CONTROL.md). Every law computes a joint acceleration
// command v, then tau = M(q) v + C(q,dq) dq + G(q) with the controller's own model, saturated at its
// torque limits (eq. 32). Errors are e = q_d - q, de = dq_d - dq.
#include <memory>
#include <vector>

#include "smctune/arm.hpp"
#include "smctune/law.hpp"

namespace smctune {

/// What the controller sees at a sample.
template <class Arm>
struct BasicControlInput {
  using Vec = typename Arm::Vec;
  double t = 0;
  Vec q, dq;              ///< measured state
  Vec q_d, dq_d, qdd_d;   ///< reference
  Vec tau_d_known;        ///< disturbance subtracted in the law (paper's reading) or 0
  /// Every vector of `joints` entries (a UR set: 6), tau_d_known zero.
  explicit BasicControlInput(int joints = Arm::kJoints > 0 ? Arm::kJoints : 0)
      : q(joints), dq(joints), q_d(joints), dq_d(joints), qdd_d(joints), tau_d_known(Vec::Zero(joints)) {}
};

template <class Arm>
struct BasicControlOutput {
  using Vec = typename Arm::Vec;
  Vec tau;      ///< saturated torque (eq. 32)
  Vec tau_cmd;  ///< before saturation
  Vec s;        ///< sliding variable (zero for CTC)
  /// The controller model's M(q) and C(q,dq) dq + G(q) at the sample's (q, dq), as the law used
  /// them (every law here is model-based; `model_terms` says they are set). simulate() hands them
  /// to the plant when the plant is the same model, whose first right-hand side is at that state.
  typename Arm::Mat M;
  Vec nle;
  bool model_terms = false;
  explicit BasicControlOutput(int joints = Arm::kJoints > 0 ? Arm::kJoints : 0)
      : tau(joints), tau_cmd(joints), s(joints), M(joints, joints), nle(joints) {}
};

using ControlInput = BasicControlInput<UrArm>;
using ControlOutput = BasicControlOutput<UrArm>;

/// The tangent of a law's gains (docs/GRADIENTS.md): entry g (the law's gains in descriptor order) is
/// n x P, the derivative of gain g's value on each joint with respect to P tuned parameters (a
/// one-number gain: the same row on every joint).
using GainsTangent = std::vector<TangentN>;

/// A control law bound to the controller's own model of the arm (which may differ from the plant).
/// One virtual call per control period; the joint loops inside are plain code, of a fixed size on
/// a UR set.
template <class Arm>
class BasicController {
 public:
  virtual ~BasicController() = default;
  /// Clears internal state (integrals) before a run.
  virtual void reset() {}
  /// Computes the torque for one sample; `dt` is the control period (used by integral terms).
  virtual void compute(const BasicControlInput<Arm>& in, double dt, BasicControlOutput<Arm>& out) = 0;
  /// The tangent of the next compute() at the same input, called just before it: the acceleration
  /// command v the law will take (the torque is M(q) v + C dq + G at the measured state) and its
  /// derivative dv (n x P) from the measured state's tangent dQ, dV (n x P) and the gains' `dg`;
  /// it advances the tangent of the law's internal state (integrals) as compute() will advance the
  /// state. A sign(s) has zero derivative (docs/GRADIENTS.md). reset() clears the tangent's state.
  virtual void tangent(const BasicControlInput<Arm>& in, double dt, const GainsTangent& dg, const TangentN& dQ,
                       const TangentN& dV, typename Arm::Vec& v, TangentN& dv) = 0;
};

/// Pieces of the laws, exposed for tests: sig(x)^r = |x|^r sign(x), and SMC-IERL's saturation
/// (eq. 23): sign(s) outside the boundary layer |s| < phi = 1/h, h s inside.
double signed_power(double x, double r);
double reaching_sat(double s, double h);

}  // namespace smctune
