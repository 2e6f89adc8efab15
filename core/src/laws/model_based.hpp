#pragma once
// Internal to the laws: what every model-based law shares. A law is a class template on the arm
// (arm.hpp): Law<UrArm> on a UR set (six joints known at compile time), Law<ChainArm> on a URDF arm.
#include <cmath>

#include "smctune/control.hpp"

#include "../jet.hpp"

namespace smctune::law_detail {

using detail::Jet;

inline double sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }
/// sign of a Jet's value: a constant, zero derivative (docs/GRADIENTS.md)
inline double sign(const Jet& x) { return sign(x.a); }

/// sig(x)^r = sign(x) |x|^r (signed_power); on Jets r may be a Jet too. At x = 0 the value is 0 and
/// the derivative is taken as 0 (|x|^r has none there for r < 1).
inline double spow(double x, double r) { return sign(x) * std::pow(std::abs(x), r); }
template <class R>
inline Jet spow(const Jet& x, const R& r) {
  using std::pow;
  return x.a == 0 ? Jet(0.0) : sign(x) * pow(abs(x), r);
}
/// sqrt(|x|): at x = 0 the derivative is taken as 0 (it is infinite there).
inline double sqrt_abs(double x) { return std::sqrt(std::abs(x)); }
inline Jet sqrt_abs(const Jet& x) { return x.a == 0 ? Jet(0.0) : sqrt(abs(x)); }

/// SMC-IERL's saturation (eq. 23): sign(s) for |s| h >= 1, h s inside the boundary layer.
template <class T>
inline T sat(const T& s, const T& h) {
  using std::abs;
  return abs(s) * h >= 1.0 ? T(sign(s)) : h * s;
}

/// A law's tangent, joint by joint and block by block of its P directions (docs/GRADIENTS.md):
/// body(i, block, jet, store) where jet(x, t, sign = 1) makes x a Jet with the derivatives of row
/// i of `t` in the block, and store(j, t) writes a Jet's back. dv is sized n x P first.
inline constexpr int kMaxBlocks = (kMaxTangentDirections + detail::kJetWidth - 1) / detail::kJetWidth;
template <class Body>
inline void joint_blocks(int joints, int directions, TangentN& dv, Body&& body) {
  dv.resize(joints, directions);
  for (int i = 0; i < joints; ++i)
    detail::for_each_block(directions, [&](int col, int width) {
      const auto jet = [&](double x, const TangentN& t, double sign = 1) { return detail::jet(x, t, i, col, width, sign); };
      const auto store = [&](const Jet& j, TangentN& t) { detail::store(j, t, i, col, width); };
      body(i, col / detail::kJetWidth, jet, store);
    });
}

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
