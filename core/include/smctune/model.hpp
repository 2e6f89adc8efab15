#pragma once
// The immutable robot model: a standard-DH serial arm with rigid links, armature and a tool payload.
//
// Conventions (docs/MODEL.md): standard (distal) DH, A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
// joint i turns about z_{i-1}; link i is fixed to frame i, and its mass properties (centre of mass,
// inertia about the centre of mass) are expressed in frame i. Gravity is a vector in the base frame.
#include <array>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "smctune/types.hpp"

namespace smctune {

class Where;


/// Accepted ranges of parameter-set values (RobotParams::validate; docs/MODEL.md): far beyond any
/// real arm, and small enough that no kinematics or dynamics output can overflow.
inline constexpr double kMaxLength = 100.0;       ///< |DH d, a|, |centre of mass| [m]
inline constexpr double kMaxMass = 1e4;           ///< link and payload mass [kg]
inline constexpr double kMaxInertia = 1e4;        ///< inertia entries, armature [kg m^2]
inline constexpr double kMaxGravity = 1e3;        ///< each gravity component [m/s^2]
inline constexpr double kMaxTorque = 1e6;         ///< torque limit [N m]
inline constexpr double kMaxJointSpeed = 1e3;     ///< velocity limit, and joint speeds given [rad/s]
inline constexpr double kMaxJointAngle = 1e3;     ///< position limits, and joint angles given [rad]

/// One rigid link, as read from a parameter file (frame i coordinates).
struct LinkParams {
  double d = 0, a = 0, alpha = 0;  ///< DH parameters [m, m, rad]
  double mass = 0;                 ///< [kg], > 0
  Vec3 com = Vec3::Zero();         ///< centre of mass in frame i [m]
  Mat3 inertia = Mat3::Zero();     ///< rotational inertia about the CoM, frame i axes [kg m^2], SPD

  static constexpr bool kHasFields = true;  ///< fields.hpp: an entry of "links" (the DH values are in "dh")
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("mass", s.mass);
    a.required("com", s.com);
    a.required("inertia", s.inertia);
    a.allow("note");
  }
};
using Links = std::array<LinkParams, kDof>;

/// One DH parameter of every link as a field (fields.hpp): an array of 6 in "dh".
template <class L>
struct LinkColumn {
  L& links;
  double LinkParams::*member;
};
void read_value(const nlohmann::json& v, const Where& at, LinkColumn<Links> column);
nlohmann::json write_value(LinkColumn<const Links> column);

/// A point-mass tool payload fixed to the flange (frame 6).
struct Payload {
  double mass = 0;          ///< [kg], in [0, kMaxMass]
  Vec3 com = Vec3::Zero();  ///< in frame 6 [m], each in [-kMaxLength, kMaxLength]

  static constexpr bool kHasFields = true;  ///< fields.hpp: a "payload" object, both keys required
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("mass", s.mass);
    a.required("com", s.com);
  }
  void validate(const Where& at) const;
};

/// Joint friction (docs/MODEL.md), opposing the joint's motion, default none. The plant applies it
/// (docs/SIMULATION.md: an equivalent joint torque on our engine, joint damping and frictionloss on
/// MuJoCo); a controller whose own model has it compensates it. Our engine's Coulomb term is the
/// smooth sign tanh(dq / coulomb_velocity), continuous at zero speed.
struct JointFriction {
  Vec6 viscous = Vec6::Zero();     ///< viscous coefficient per joint [N m s/rad], in [0, 1e4]
  Vec6 coulomb = Vec6::Zero();     ///< Coulomb (dry) friction torque per joint [N m], in [0, 1e6]
  double coulomb_velocity = 0.01;  ///< v0 of tanh(dq / v0) on our engine [rad/s], in (0, 1e3]
  bool any() const { return (viscous.array() != 0).any() || (coulomb.array() != 0).any(); }

  static constexpr bool kHasFields = true;  ///< fields.hpp: a "friction" object (numbers: every joint)
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("viscous", per_joint(s.viscous));
    a("coulomb", per_joint(s.coulomb));
    a("coulomb_velocity", s.coulomb_velocity);
  }
  /// Throws InputError "<file>: <at>.viscous[i]: ..." for a value outside the ranges above.
  void validate(const Where& at) const;
  /// The friction torque tau_f = viscous .* dq + coulomb .* tanh(dq / v0); the joint feels -tau_f.
  Vec6 torque(const Vec6& dq) const;
  /// d tau_f / d dq per joint: viscous + coulomb (1 - tanh^2(dq / v0)) / v0 (gradients).
  Vec6 slope(const Vec6& dq) const;
};
inline constexpr double kMaxViscous = 1e4;  ///< viscous friction coefficient [N m s/rad]

/// A parameter set as stored in data/*.json. Plain data; `validate` checks it, `RobotModel` compiles it.
struct RobotParams {
  std::string name;
  std::string provenance;  ///< where the numbers come from
  Links links;
  Vec6 armature = Vec6::Zero();  ///< reflected rotor inertia per joint [kg m^2], >= 0
  Payload payload;
  Vec3 gravity = Vec3(0, 0, -9.81);  ///< [m/s^2], base frame
  Vec6 torque_limit;                 ///< symmetric |tau_i| <= limit [N m], > 0
  Vec6 velocity_limit;               ///< |dq_i| <= limit [rad/s], > 0
  Vec6 position_min, position_max;   ///< joint range [rad], min < max
  JointFriction friction;            ///< optional in files, default none

  static constexpr bool kHasFields = true;  ///< fields.hpp: a parameter file (docs/MODEL.md)
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    using Column = LinkColumn<std::remove_reference_t<decltype((s.links))>>;
    a.required("name", s.name);
    a.required("provenance", s.provenance);
    a.group("dh", [&](auto& dh) {
      dh.required("d", Column{s.links, &LinkParams::d});
      dh.required("a", Column{s.links, &LinkParams::a});
      dh.required("alpha", Column{s.links, &LinkParams::alpha});
    }, true);
    a.required("links", s.links);
    a.group("limits", [&](auto& lim) {
      lim.required("torque", s.torque_limit);
      lim.required("velocity", s.velocity_limit);
      lim.required("position_min", s.position_min);
      lim.required("position_max", s.position_max);
    }, true);
    a("armature", s.armature);
    a("payload", s.payload);
    a("gravity", s.gravity);
    // written only when set, so the parameter sets of every earlier output stay as they were
    if (Archive::kReading || s.friction.any() || s.friction.coulomb_velocity != JointFriction{}.coulomb_velocity)
      a("friction", s.friction);
  }
  /// Throws InputError naming the file, the field below `at` and its value on the first violation.
  void validate(const Where& at) const;
};

/// Reads and validates a parameter set's document at `at` (unknown keys are errors).
RobotParams robot_params_from_json(const nlohmann::json& doc, const Where& at);
nlohmann::json to_json(const RobotParams& params);  ///< "friction" only when it is not the default
/// {"viscous": number or [6], "coulomb": number or [6], "coulomb_velocity": number}, each optional
/// (default 0, 0, 0.01); ranges are checked by RobotParams::validate.

/// Resolves a parameter-set argument in catalogue `c`: a shipped name (a file data/robots/<name>.json:
/// "paper", "ur-official", "ur3", "ur5e", "ur10", "ur10e") or a path to a file.
RobotParams resolve_robot_params(const std::string& name_or_path, const Catalogue& c = shipped_catalogue());

/// Mass properties of one link in the form the recursions use, about the frame-i origin.
struct LinkInertia {
  double mass = 0;
  Vec3 first_moment = Vec3::Zero();  ///< mass * CoM, frame i [kg m]
  Mat3 inertia_origin = Mat3::Zero();  ///< rotational inertia about the frame-i origin [kg m^2]
};

/// The compiled, immutable model. Built once from RobotParams (payload merged into link 6, sines and
/// cosines of alpha and the DH offsets precomputed) and shared read-only by every thread.
class RobotModel {
 public:
  explicit RobotModel(RobotParams params);  ///< validates `params` first

  const RobotParams& params() const { return params_; }
  const std::string& name() const { return params_.name; }

  // Per-link constants used by kinematics and dynamics (index 0..5 = joint/link 1..6).
  double sin_alpha(int i) const { return sa_[i]; }
  double cos_alpha(int i) const { return ca_[i]; }
  /// Origin of frame i seen from frame i-1's origin, in frame i: (a, d sin alpha, d cos alpha).
  const Vec3& p_star(int i) const { return p_star_[i]; }
  /// Link i's mass properties; for link 6 the payload is included.
  const LinkInertia& link(int i) const { return link_[i]; }
  const Vec6& armature() const { return params_.armature; }
  const Vec3& gravity() const { return params_.gravity; }
  /// The UR kinematic structure: alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), a1 = a4 = a5 = a6 = 0,
  /// d2 = d3 = 0. The dynamics then run kernels with these zeros and right angles folded in.
  bool ur_structure() const { return ur_structure_; }

 private:
  RobotParams params_;
  std::array<double, kDof> sa_{}, ca_{};
  std::array<Vec3, kDof> p_star_;
  std::array<LinkInertia, kDof> link_;
  bool ur_structure_ = false;
};

/// The paper's initial joint angles (pi/2, -8pi/9, 5pi/6, 0, pi/2, 0) read as CoppeliaSim angles,
/// in DH: (0, 11pi/18, 5pi/6, -pi/2, pi/2, 0) (docs/MODEL.md).
inline Vec6 paper_initial_configuration() {
  return (Vec6() << 0, 11 * kPi / 18, 5 * kPi / 6, -kPi / 2, kPi / 2, 0).finished();
}

}  // namespace smctune
