#pragma once
// A generic serial arm of 1 to kMaxJoints revolute or prismatic joints, described as a URDF
// describes one (joint origins, axes in the joint frame, inertials in their own frames), and its
// rigid-body kernels: forward kinematics, the geometric Jacobian, RNEA, CRBA, forward dynamics and
// the energies (docs/CHAIN.md). The UR kernels of kinematics.hpp and dynamics.hpp stay the fast
// path for UR parameter sets; chain_from_dh turns such a set into a Chain, so the two can be
// compared.
//
// Shape (as RobotParams / RobotModel / Workspace): `Chain` is plain data with a validate(); a
// `ChainModel` is compiled from it once and shared read-only; a `ChainWorkspace` is per-thread
// scratch. No kernel allocates on the heap: vectors and matrices have a fixed capacity of
// kMaxJoints, and their size is the chain's number of joints.
//
// Frames (the URDF convention): the base frame is frame 0; joint k (1-based) sits at its `origin`
// in frame k-1 and moves link k, whose frame is frame k: for a revolute joint frame k is the
// origin turned by q_k about the axis, for a prismatic one the origin shifted by q_k along the
// axis. The tool frame is fixed to frame n.
#include <array>
#include <string>
#include <vector>

#include "smctune/model.hpp"
#include "smctune/types.hpp"

namespace smctune {

/// Geometric Jacobian of a Chain's tool, 6 x n: rows linear (0-2) then angular (3-5), base frame.
using JacobianN = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxJoints>;

/// How a joint moves its link.
enum class JointType {
  revolute,   ///< turns by q [rad] about its axis
  prismatic,  ///< slides by q [m] along its axis
};
const char* to_string(JointType type);  ///< "revolute", "prismatic"

/// The mass properties of one link, as a URDF <inertial> gives them.
struct ChainInertial {
  double mass = 0;                ///< [kg], in (0, kMaxMass]
  Vec3 com = Vec3::Zero();        ///< centre of mass in the link frame [m] (<inertial><origin xyz>)
  Mat3 rotation = Mat3::Identity();  ///< axes of the inertial frame in the link frame (<origin rpy>)
  /// Rotational inertia about the centre of mass, inertial-frame axes [kg m^2]: symmetric, positive
  /// definite, principal moments satisfying the triangle inequality, entries in [-kMaxInertia, kMaxInertia].
  Mat3 inertia = Mat3::Zero();
};

/// One joint and the link it moves.
struct ChainJoint {
  std::string name;  ///< the joint's name in messages (empty: "joint <k>", 1-based)
  JointType type = JointType::revolute;
  /// Pose of the joint frame at q = 0 in the previous link's frame (a URDF <joint><origin>):
  /// rotation orthonormal with determinant +1, translation in [-kMaxLength, kMaxLength] m.
  Pose origin = Pose::Identity();
  Vec3 axis = Vec3::UnitZ();  ///< unit axis in the joint frame (|axis| = 1 within 1e-9)
  double armature = 0;        ///< reflected rotor inertia added to M_kk [kg m^2 or kg], in [0, kMaxInertia]
  std::string link;           ///< the moved link's name in messages (empty: "link <k>")
  ChainInertial inertial;     ///< the moved link's mass properties, in its frame
};

/// A serial arm: plain data, checked by validate(), compiled by ChainModel.
struct Chain {
  std::string name;                 ///< shown as the "file" of messages (empty: "chain")
  std::vector<ChainJoint> joints;   ///< base to tip, 1 to kMaxJoints
  Pose tool = Pose::Identity();     ///< tool frame in the last link's frame (rotation orthonormal)
  Vec3 gravity = Vec3(0, 0, -9.81); ///< [m/s^2], base frame; each component in [-kMaxGravity, kMaxGravity]

  int dof() const { return static_cast<int>(joints.size()); }
  /// Throws InputError "<at>: joint <name>.axis: must be a unit vector (got [0, 0, 2])" (and so on
  /// for every rule in the field comments above) on the first violation.
  void validate(const Where& at) const;
  void validate() const { validate(Where(name.empty() ? "chain" : name)); }  ///< `name` as the file
};

/// Rz(yaw) Ry(pitch) Rx(roll): the rotation of a URDF rpy triple [rad].
Mat3 rpy_rotation(double roll, double pitch, double yaw);

/// A standard-DH parameter set as a Chain (docs/CHAIN.md): joint k at DH frame k-1 about its z
/// axis, link k's frame the URDF-style frame of joint k (DH frame k-1 turned by q_k), link k's
/// inertial at the DH CoM with the DH frame k's axes, armature and gravity copied, the payload
/// merged into link 6's inertial (one rigid body: combined mass, CoM and inertia about it), the tool
/// frame = DH frame 6 (the flange). Joint friction and the limits are not part of a Chain; the
/// names are "joint1".."joint6" and "link1".."link6".
Chain chain_from_dh(const RobotParams& params);

namespace chain_detail {
/// A 3-vector as the recursions store it (plain scalars: for 3-vectors Eigen's SSE packing costs
/// more in shuffles than it saves; see dynamics.cpp). The scalar is double, or in chain.cpp a Jet
/// for the directional derivatives.
template <class T>
struct V3T {
  T x, y, z;
};
using V3 = V3T<double>;
/// A 3x3 matrix, row-major.
template <class T>
struct M3T {
  T m[3][3];
};
using M3 = M3T<double>;
/// A symmetric 3x3 matrix.
struct S3 {
  double xx, yy, zz, xy, xz, yz;
};
/// The shape of a joint transform R = F Rz(q), chosen when the model is compiled: F is one of the
/// exact rotations Rx(0), Rx(pi/2), Rx(pi), Rx(3 pi/2) (a DH-like origin, as every shipped arm's
/// joints except the iiwa's Rz(pi) Rx(pi/2) ones have), so R applies as Rz(q) and a signed swap of
/// two coordinates; or it is any other rotation (and every prismatic joint), applied as a 3x3 matrix.
enum class JointRotation : unsigned char { general, rx0, rx90, rx180, rx270 };
/// The joint transforms at the current q, of the scalar type of V3T (ChainWorkspace's for double).
template <class T>
struct JointTransforms {
  /// kernel frame k in frame k-1 (the dynamics kernels fill it only for joints of
  /// JointRotation::general; they turn the others by cos_q, sin_q)
  std::array<M3T<T>, kMaxJoints> R{};
  std::array<T, kMaxJoints> cos_q{}, sin_q{};  ///< cos, sin of q_k (revolute joints)
  std::array<V3T<T>, kMaxJoints> p{};          ///< origin of frame k in frame k-1 [m]
};
}  // namespace chain_detail

/// Which loops the kernels run (ChainModel::Options::kernels; docs/CHAIN.md has the measurement).
/// Both are the same arithmetic and give the same bits; they differ in speed only.
enum class ChainKernels {
  automatic,   ///< fixed_size up to kMaxUnrolledJoints joints, run_time above (the faster of the two)
  fixed_size,  ///< loops over a compile-time number of joints (one instantiation per n = 1..12)
  run_time,    ///< loops over model.dof() joints: one instantiation for every n
};
/// The most joints for which `automatic` unrolls. Measured (docs/CHAIN.md): unrolled loops are
/// 11-18 % faster than run-time ones for forward dynamics and M + nle at n = 6 and 7; at n = 12 the
/// two are within noise (-8 % to +9 % over four runs), so larger chains keep one compact instantiation.
inline constexpr int kMaxUnrolledJoints = 8;

/// The compiled, immutable chain, shared read-only by every thread. Each joint's axis is made the z
/// axis of a "kernel frame" fixed to its link (a constant rotation Q_k of frame k), so that the
/// recursions turn about z only; inertias are moved into these frames, about the frame origins.
class ChainModel {
 public:
  /// Options of the compiled model. Default: the faster kernels.
  struct Options {
    /// automatic (default) unrolls the joint loops for the chain's n up to kMaxUnrolledJoints;
    /// fixed_size and run_time force one form, for the measurement in docs/CHAIN.md.
    ChainKernels kernels = ChainKernels::automatic;
  };

  /// Per-joint constants the kernels read (kernel frames; index k = joint k+1).
  struct Joint {
    chain_detail::M3 F;           ///< rotation of kernel frame k at q = 0 in kernel frame k-1
    /// The shape of F: revolute joints whose F is within 1e-15 of an Rx(multiple of pi/2), which
    /// the dynamics kernels then take exactly (the kinematics use F); general otherwise.
    chain_detail::JointRotation rotation = chain_detail::JointRotation::general;
    chain_detail::V3 p;           ///< origin of frame k at q = 0, kernel frame k-1 coordinates [m]
    double revolute = 1;          ///< 1 for a revolute joint, 0 for a prismatic one
    double prismatic = 0;         ///< 1 - revolute
    double armature = 0;          ///< [kg m^2 or kg]
    double mass = 0;              ///< link mass [kg]
    chain_detail::V3 h;           ///< first moment mass * CoM, kernel frame [kg m]
    chain_detail::S3 I;           ///< rotational inertia about the frame origin, kernel frame [kg m^2]
    Mat3 Q;                       ///< kernel frame k's axes in link frame k (third column: the axis)
  };

  explicit ChainModel(Chain chain) : ChainModel(std::move(chain), Options{}) {}
  ChainModel(Chain chain, Options options);  ///< validates `chain` first (Chain::validate)

  const Chain& chain() const { return chain_; }
  const std::string& name() const { return chain_.name; }
  int dof() const { return n_; }
  const Options& options() const { return options_; }
  const Joint& joint(int k) const { return joint_[static_cast<std::size_t>(k)]; }
  const Vec3& gravity() const { return chain_.gravity; }
  /// The tool frame in kernel frame n: Q_n^T times Chain::tool.
  const Pose& tool_in_kernel_frame() const { return tool_; }

 private:
  Chain chain_;
  Options options_;
  int n_ = 0;
  std::array<Joint, kMaxJoints> joint_{};
  Pose tool_ = Pose::Identity();
};

/// Per-thread scratch for the chain kernels. Create one per thread and reuse it; it is not shared.
/// Its joint transforms (R, cos_q, sin_q, p) are those of the last call's q.
struct ChainWorkspace : chain_detail::JointTransforms<double> {
  MatN M = MatN::Zero(kMaxJoints, kMaxJoints);   ///< mass matrix (forward dynamics, kinetic energy)
  VecN bias = VecN::Zero(kMaxJoints);            ///< C dq + G (forward dynamics)
  double L[kMaxJoints][kMaxJoints];              ///< L D L' factor of M (forward dynamics)
};

/// Pose of every link frame and of the tool in the base frame.
struct ChainFrames {
  int count = 0;                                       ///< the chain's joints
  std::array<Pose, kMaxJoints> links;                  ///< links[k] = frame of link k+1 (URDF link frame)
  Pose tool = Pose::Identity();                        ///< tool frame
};

// Every kernel takes the chain's joint values q [rad or m], dq [/s], qdd [/s^2], tau [N m or N] of
// size model.dof(); a vector of another size is a std::invalid_argument ("expected 7, got 6").

/// Forward kinematics: every link frame and the tool frame in the base frame.
void forward_kinematics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, ChainFrames& out);
/// The tool pose in the base frame.
Pose tool_pose(const ChainModel& model, ChainWorkspace& ws, const VecN& q);
/// Geometric Jacobian of the tool frame's origin, 6 x n, base frame: rows 0-2 map dq to the linear
/// velocity of the tool origin, rows 3-5 to the angular velocity.
void geometric_jacobian(const ChainModel& model, ChainWorkspace& ws, const VecN& q, JacobianN& J);
JacobianN geometric_jacobian(const ChainModel& model, ChainWorkspace& ws, const VecN& q);

/// Inverse dynamics (recursive Newton-Euler): tau = M(q) qdd + C(q,dq) dq + G(q), armature included.
VecN inverse_dynamics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                      const VecN& qdd);
/// Gravity torque G(q).
VecN gravity_torque(const ChainModel& model, ChainWorkspace& ws, const VecN& q);
/// Coriolis and centrifugal torque C(q,dq) dq.
VecN coriolis_torque(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq);
/// C(q,dq) dq + G(q) in one pass.
VecN nonlinear_effects(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq);
/// Joint-space mass matrix M(q) by the composite rigid body algorithm (in base-frame coordinates),
/// n x n, symmetric positive definite, armature on the diagonal.
void mass_matrix(const ChainModel& model, ChainWorkspace& ws, const VecN& q, MatN& M);
MatN mass_matrix(const ChainModel& model, ChainWorkspace& ws, const VecN& q);
/// M(q) and C(q,dq) dq + G(q) in one call (the joint transforms of q are shared).
void mass_matrix_and_nonlinear_effects(const ChainModel& model, ChainWorkspace& ws, const VecN& q,
                                       const VecN& dq, MatN& M, VecN& nle);
/// Forward dynamics: qdd = M(q)^-1 (tau - C(q,dq) dq - G(q)), by CRBA, RNEA and an L D L'
/// factorisation of M (no square roots) in the workspace (fixed capacity, unrolled for the chain's n).
VecN forward_dynamics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                      const VecN& tau);

/// The same from M(q) and C(q,dq) dq + G(q) already computed at the state (by
/// mass_matrix_and_nonlinear_effects): the same bits as forward_dynamics there.
VecN forward_dynamics_from_terms(const ChainModel& model, ChainWorkspace& ws, const MatN& M, const VecN& nle,
                      const VecN& tau);
/// Inverse dynamics and its directional derivatives: tau = RNEA(q, dq, qdd) (armature and gravity
/// included, as inverse_dynamics) and, for the P directions given as the columns of dQ, dV, dA (each
/// n x P), dtau = d/de RNEA(q + dQ e, dq + dV e, qdd + dA e) at e = 0, n x P. dA with zero columns
/// means no acceleration direction (qdd held). Exact (forward-mode automatic differentiation by Jets
/// of width 8, columns taken 8 at a time; sin and cos of q by the C library, so tau may differ from
/// inverse_dynamics' in the last bits). `tau` (if not null) receives tau. dtau must not be one of
/// the inputs. The loops are the run-time ones whatever ChainModel::Options::kernels says. Wrong
/// sizes are a std::invalid_argument ("dV: expected 7 x 8 (joints x directions), got 7 x 9").
void inverse_dynamics_tangent(const ChainModel& model, const VecN& q, const VecN& dq, const VecN& qdd,
                              const TangentN& dQ, const TangentN& dV, const TangentN& dA, TangentN& dtau,
                              VecN* tau = nullptr);
/// Forward dynamics' directional derivatives at a state where qdd = FD(q, dq, tau) is known:
/// dqdd = M(q)^-1 (dU - d/de RNEA(q + dQ e, dq + dV e, qdd)), n x P, with M by the CRBA and its
/// L D L' factor in the workspace (ws is scratch). dU: the torque's directions (n x P). dqdd must not
/// be one of the inputs.
void forward_dynamics_tangent(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                              const VecN& qdd, const TangentN& dQ, const TangentN& dV, const TangentN& dU,
                              TangentN& dqdd);

/// Kinetic energy of the links' motion plus the armature's, 1/2 dq' M(q) dq [J], from the link
/// velocities (no mass matrix).
double kinetic_energy(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq);
/// Potential energy of gravity, zero at the base origin [J].
double potential_energy(const ChainModel& model, ChainWorkspace& ws, const VecN& q);

}  // namespace smctune
