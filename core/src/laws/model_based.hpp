#pragma once
// Internal to the laws: what every model-based law shares. A law is a class template on the arm
// (arm.hpp): Law<UrArm> on a UR set (six joints known at compile time), Law<ChainArm> on a URDF arm.
#include <cmath>

#include "smctune/control.hpp"

namespace smctune::law_detail {

inline double sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

/// The shared tail of every law: tau = M v + (C dq + G) - tau_d_known (+ the model's joint
/// friction, if it has any), then eq. (32).
template <class Arm>
class ModelBasedController : public BasicController<Arm> {
 protected:
  using Vec = typename Arm::Vec;
  using Input = BasicControlInput<Arm>;
  using Output = BasicControlOutput<Arm>;

  explicit ModelBasedController(const typename Arm::Model& model)
      : model_(model), n_(dof(model)), friction_(has_friction(model)) {}
  /// The arm's joints: a compile-time constant on a UR set, so the joint loops unroll as before.
  int joints() const {
    if constexpr (Arm::kJoints > 0) return Arm::kJoints;
    else return n_;
  }
  /// A gain's values on this arm's joints.
  Vec gain(const Gains& g, const char* key) const { return Vec(g.for_joints(key, joints())); }
  Vec zeros() const { return Vec::Zero(joints()); }
  void finish(const Input& in, const Vec& v, Output& out) {
    mass_matrix_and_nonlinear_effects(model_, ws_, in.q, in.dq, out.M, out.nle);
    out.model_terms = true;
    out.tau_cmd = out.M * v + out.nle - in.tau_d_known;
    // a model with joint friction compensates it at the measured speed (none in the shipped sets)
    if (friction_) out.tau_cmd += friction_torque(model_, in.dq);
    const Vec& limit = torque_limit(model_);
    out.tau = out.tau_cmd.cwiseMax(-limit).cwiseMin(limit);
  }
  const typename Arm::Model& model_;
  const int n_;
  const bool friction_;
  typename Arm::Workspace ws_;
};

/// A law's two constructors for its descriptor (LawDescriptor::make, make_chain).
template <template <class> class Law>
struct Makers {
  static std::unique_ptr<Controller> ur(const RobotModel& m, const Gains& g) { return std::make_unique<Law<UrArm>>(m, g); }
  static std::unique_ptr<ChainController> chain(const ChainArmModel& m, const Gains& g) {
    return std::make_unique<Law<ChainArm>>(m, g);
  }
};

}  // namespace smctune::law_detail
