// The generic chain kernels (chain.hpp) against independent references, never against themselves:
//  * the UR kernels (kinematics.hpp, dynamics.hpp) on every parameter set in data/robots/ (listed
//    from the folder), bare and with a payload and armature, through chain_from_dh;
//  * Orocos KDL on random non-UR chains built directly as KDL segments (arbitrary axes, origins and
//    inertial frames, revolute and prismatic joints, armature, a tilted gravity) for N = 1, 2, 7, 12;
//  * hand computations (a pendulum and a slider), finite differences (the Jacobian, M's symmetry and
//    definiteness, dq'(dM/dt)dq = 2 dq'C dq, G = dU/dq) and energy conservation of a free swing;
//  * validation messages, and no heap allocation per call (global operator new counted, as in
//    test_no_alloc.cpp).
// Error measure (as issue #20 states it): max |ours - reference| / max(1, max |reference|) per
// quantity; tolerance kTol = 1e-12 unless a test says otherwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "kdl_chain.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/files.hpp"
#include "smctune/chain.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/urdf.hpp"

#include "alloc_counter.hpp"  // every C++ allocation of this binary counted

namespace smctune {
namespace {

constexpr double kTol = 1e-12;

template <class A, class B>
double rel_err(const Eigen::MatrixBase<A>& ours, const Eigen::MatrixBase<B>& ref) {
  return (ours - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}
double rel_err(double ours, double ref) { return std::abs(ours - ref) / std::max(1.0, std::abs(ref)); }

double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
Vec3 uniform3(std::mt19937_64& rng, double lo, double hi) {
  return Vec3(uniform(rng, lo, hi), uniform(rng, lo, hi), uniform(rng, lo, hi));
}
VecN uniformN(std::mt19937_64& rng, int n, double lo, double hi) {
  VecN v(n);
  for (int i = 0; i < n; ++i) v[i] = uniform(rng, lo, hi);
  return v;
}

/// Worst error of one quantity over many states, reported and checked at the end.
class Worst {
 public:
  explicit Worst(std::string what, double tol = kTol) : what_(std::move(what)), tol_(tol) {}
  void record(double err, const std::string& state) {
    if (std::isnan(err) || err > err_) {
      if (!std::isnan(err_)) {
        err_ = err;
        state_ = state;
      }
    }
  }
  void check(const std::string& label) const {
    std::printf("[ chain    ] %-28s %-34s worst %.3e (tol %.0e)\n", label.c_str(), what_.c_str(), err_, tol_);
    EXPECT_LE(err_, tol_) << label << ": " << what_ << " at " << state_;
  }

 private:
  std::string what_, state_;
  double tol_, err_ = 0;
};

std::string describe(const char* name, const VecN& v) {
  std::ostringstream os;
  os.precision(17);
  os << name << " = [" << v.transpose() << "] ";
  return os.str();
}

// ---- agreement with the UR kernels -------------------------------------------------------------

struct UrCase {
  std::string label;  // test name: the set's name, non-alphanumerics as '_', "_loaded" when loaded
  std::string set;
  bool loaded;  // payload 2 kg at (0.01, -0.02, 0.05) in frame 6, armature 0.1 on every joint
};
void PrintTo(const UrCase& c, std::ostream* os) { *os << c.label; }

std::vector<UrCase> shipped_cases() {
  const std::vector<std::string> names = file_stems(data_dir() + "/robots");  // the JSON (DH) sets
  std::vector<UrCase> cases;
  for (bool loaded : {false, true})
    for (const std::string& n : names) {
      std::string label = n;
      for (char& ch : label)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      cases.push_back({label + (loaded ? "_loaded" : ""), n, loaded});
    }
  return cases;
}

class UrAgreement : public ::testing::TestWithParam<UrCase> {};

TEST_P(UrAgreement, GenericKernelAgreesWithTheUrKernelAtRandomStates) {
  const UrCase& cs = GetParam();
  RobotParams params = resolve_robot_params(cs.set);
  if (cs.loaded) {
    params.payload.mass = 2.0;
    params.payload.com = Vec3(0.01, -0.02, 0.05);
    params.armature.setConstant(0.1);
  }
  const RobotModel ur(params);
  Workspace uws;
  for (ChainKernels kernels : {ChainKernels::fixed_size, ChainKernels::run_time}) {
    const ChainModel chain(chain_from_dh(params), {kernels});  // (automatic = fixed_size at n = 6)
    ASSERT_EQ(chain.dof(), 6);
    ChainWorkspace ws;
    ChainFrames frames;
    LinkFrames ur_frames;
    Worst e_links("link frames 1..6"), e_tool("tool pose"), e_jac("Jacobian"), e_id("inverse dynamics"),
        e_g("gravity torque"), e_c("C dq"), e_nle("C dq + G"), e_m("mass matrix"), e_mn("M and nle in one call"),
        e_fd("forward dynamics"), e_ke("kinetic energy"), e_pe("potential energy");
    std::mt19937_64 rng(20261217);
    constexpr int kStates = 200;
    for (int s = 0; s < kStates; ++s) {
      Vec6 q, dq, qdd, tau;
      for (int i = 0; i < kDof; ++i) {
        q[i] = uniform(rng, -kPi, kPi);
        dq[i] = uniform(rng, -3, 3);
        qdd[i] = uniform(rng, -10, 10);
        tau[i] = uniform(rng, -50, 50);
      }
      const VecN qn = q, dqn = dq, qddn = qdd, taun = tau;
      const std::string state = describe("q", qn) + describe("dq", dqn) + describe("qdd", qddn) + describe("tau", taun);
      // link frame k is DH frame k-1 turned by q_k about its z axis (the UR frames, independently)
      forward_kinematics(ur, q, ur_frames);
      forward_kinematics(chain, ws, qn, frames);
      for (int k = 0; k < kDof; ++k) {
        const Pose before = k == 0 ? Pose::Identity() : ur_frames.frames[static_cast<std::size_t>(k - 1)];
        const Pose expected = before * Eigen::AngleAxisd(q[k], Vec3::UnitZ());
        e_links.record(rel_err(frames.links[static_cast<std::size_t>(k)].matrix(), expected.matrix()), state);
      }
      e_tool.record(rel_err(frames.tool.matrix(), ur_frames.tool().matrix()), state);
      e_tool.record(rel_err(tool_pose(chain, ws, qn).matrix(), tool_pose(ur, q).matrix()), state);
      e_jac.record(rel_err(geometric_jacobian(chain, ws, qn), geometric_jacobian(ur, q)), state);
      e_id.record(rel_err(inverse_dynamics(chain, ws, qn, dqn, qddn), inverse_dynamics(ur, uws, q, dq, qdd)), state);
      e_g.record(rel_err(gravity_torque(chain, ws, qn), gravity_torque(ur, uws, q)), state);
      e_c.record(rel_err(coriolis_torque(chain, ws, qn, dqn), coriolis_torque(ur, uws, q, dq)), state);
      e_nle.record(rel_err(nonlinear_effects(chain, ws, qn, dqn), nonlinear_effects(ur, uws, q, dq)), state);
      const Mat6 M_ur = mass_matrix(ur, uws, q);
      e_m.record(rel_err(mass_matrix(chain, ws, qn), M_ur), state);
      MatN M;
      VecN nle;
      mass_matrix_and_nonlinear_effects(chain, ws, qn, dqn, M, nle);
      e_mn.record(std::max(rel_err(M, M_ur), rel_err(nle, nonlinear_effects(ur, uws, q, dq))), state);
      e_fd.record(rel_err(forward_dynamics(chain, ws, qn, dqn, taun), forward_dynamics(ur, uws, q, dq, tau)), state);
      e_ke.record(rel_err(kinetic_energy(chain, ws, qn, dqn), kinetic_energy(ur, uws, q, dq)), state);
      e_pe.record(rel_err(potential_energy(chain, ws, qn), potential_energy(ur, q)), state);
    }
    const std::string label = cs.label + (kernels == ChainKernels::fixed_size ? " fixed" : " run_time");
    for (const Worst* w : {&e_links, &e_tool, &e_jac, &e_id, &e_g, &e_c, &e_nle, &e_m, &e_mn, &e_fd, &e_ke, &e_pe})
      w->check(label);
  }
}

// test names: chain/UrAgreement.GenericKernelAgreesWithTheUrKernelAtRandomStates/<set>[_loaded]
INSTANTIATE_TEST_SUITE_P(chain, UrAgreement, ::testing::ValuesIn(shipped_cases()),
                         [](const ::testing::TestParamInfo<UrCase>& p) { return p.param.label; });

// ---- agreement with KDL on non-UR chains ---------------------------------------------------------

/// One joint of a random chain, drawn once and then written both as a Chain and as KDL segments.
struct JointDraw {
  bool prismatic = false;
  Vec3 xyz, rpy;      // joint origin
  Vec3 axis;          // unit, joint frame
  double armature = 0;
  double mass = 0;
  Vec3 com, inertial_rpy;  // inertial origin
  Mat3 inertia;            // about the CoM, inertial frame (full, not diagonal)
};

struct ChainDraw {
  std::vector<JointDraw> joints;
  Vec3 tool_xyz, tool_rpy;
  Vec3 gravity;
};

/// A random rigid body's inertia about its CoM: principal moments obeying the triangle inequality,
/// principal axes turned by a random rotation (so every product of inertia is non-zero).
Mat3 random_inertia(std::mt19937_64& rng) {
  const double a = uniform(rng, 0.01, 0.1), b = uniform(rng, 0.01, 0.1);
  const double c = uniform(rng, std::abs(a - b) + 0.002, a + b - 0.002);
  const Mat3 P = rpy_rotation(uniform(rng, -kPi, kPi), uniform(rng, -1.5, 1.5), uniform(rng, -kPi, kPi));
  return P * Vec3(a, b, c).asDiagonal() * P.transpose();
}

/// n joints; the joints at `prismatic` are prismatic. Axes: e_z, e_x and random unit vectors in turn.
/// With `right_angles`, DH-like origins instead: joint k's rpy is (k pi/2, 0, 0) about e_z, except
/// every fifth joint (random rpy, axis e_z) and every seventh (random rpy and axis), so that the
/// model has joints of every JointRotation shape (chain.ShapesOfJointRotationsAreClassified).
ChainDraw random_chain(int n, std::vector<int> prismatic, std::uint64_t seed, bool right_angles = false) {
  std::mt19937_64 rng(seed);
  ChainDraw d;
  for (int k = 0; k < n; ++k) {
    JointDraw j;
    j.prismatic = std::find(prismatic.begin(), prismatic.end(), k) != prismatic.end();
    j.xyz = uniform3(rng, -0.3, 0.3);
    j.rpy = Vec3(uniform(rng, -kPi, kPi), uniform(rng, -1.5, 1.5), uniform(rng, -kPi, kPi));
    if (k % 3 == 0) j.axis = Vec3::UnitZ();
    else if (k % 3 == 1) j.axis = Vec3::UnitX();
    else j.axis = uniform3(rng, -1, 1).normalized();
    if (right_angles && k % 7 == 6) {
      j.axis = uniform3(rng, -1, 1).normalized();
    } else if (right_angles) {
      j.axis = Vec3::UnitZ();
      if (k % 7 != 4) j.rpy = Vec3((k % 4) * kPi / 2, 0, 0);
    }
    j.armature = k % 2 == 0 ? uniform(rng, 0, 0.2) : 0.0;
    j.mass = uniform(rng, 0.3, 5);
    j.com = uniform3(rng, -0.15, 0.15);
    j.inertial_rpy = Vec3(uniform(rng, -kPi, kPi), uniform(rng, -1.5, 1.5), uniform(rng, -kPi, kPi));
    j.inertia = random_inertia(rng);
    d.joints.push_back(j);
  }
  d.tool_xyz = uniform3(rng, -0.2, 0.2);
  d.tool_rpy = Vec3(uniform(rng, -kPi, kPi), uniform(rng, -1.5, 1.5), uniform(rng, -kPi, kPi));
  d.gravity = Vec3(0.8, -1.3, -9.6);
  return d;
}

Chain to_chain(const ChainDraw& d) {
  Chain c;
  c.name = "random";
  for (std::size_t k = 0; k < d.joints.size(); ++k) {
    const JointDraw& j = d.joints[k];
    ChainJoint J;
    J.name = "j" + std::to_string(k + 1);
    J.link = "l" + std::to_string(k + 1);
    J.type = j.prismatic ? JointType::prismatic : JointType::revolute;
    J.origin.linear() = rpy_rotation(j.rpy.x(), j.rpy.y(), j.rpy.z());
    J.origin.translation() = j.xyz;
    J.axis = j.axis;
    J.armature = j.armature;
    J.inertial.mass = j.mass;
    J.inertial.com = j.com;
    J.inertial.rotation = rpy_rotation(j.inertial_rpy.x(), j.inertial_rpy.y(), j.inertial_rpy.z());
    J.inertial.inertia = j.inertia;
    c.joints.push_back(J);
  }
  c.tool.linear() = rpy_rotation(d.tool_rpy.x(), d.tool_rpy.y(), d.tool_rpy.z());
  c.tool.translation() = d.tool_xyz;
  c.gravity = d.gravity;
  return c;
}

KDL::Vector kv(const Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }
KDL::Rotation krpy(const Vec3& rpy) { return KDL::Rotation::RPY(rpy.x(), rpy.y(), rpy.z()); }

/// The same chain in KDL's own terms: per joint a segment whose joint (RotAxis / TransAxis) sits at
/// the origin's translation with the axis expressed in the parent frame, and whose tip frame is the
/// whole origin (the link frame at q = 0); the inertial is placed by KDL's own Frame * inertia. The
/// tool is a last fixed segment. (Conventions pinned down by chain.KdlJointAxisConventions.)
KDL::Chain to_kdl(const ChainDraw& d) {
  KDL::Chain c;
  for (std::size_t k = 0; k < d.joints.size(); ++k) {
    const JointDraw& j = d.joints[k];
    const KDL::Rotation R0 = krpy(j.rpy);
    const KDL::Joint joint("j" + std::to_string(k + 1), kv(j.xyz), R0 * kv(j.axis),
                           j.prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis, 1, 0, j.armature);
    const KDL::RigidBodyInertia at_com(
        j.mass, KDL::Vector::Zero(),
        KDL::RotationalInertia(j.inertia(0, 0), j.inertia(1, 1), j.inertia(2, 2), j.inertia(0, 1),
                               j.inertia(0, 2), j.inertia(1, 2)));
    const KDL::RigidBodyInertia body = KDL::Frame(krpy(j.inertial_rpy), kv(j.com)) * at_com;
    c.addSegment(KDL::Segment("l" + std::to_string(k + 1), joint, KDL::Frame(R0, kv(j.xyz)), body));
  }
  c.addSegment(KDL::Segment("tool", KDL::Joint(KDL::Joint::Fixed), KDL::Frame(krpy(d.tool_rpy), kv(d.tool_xyz))));
  return c;
}

using kdl::from_kdl;  // kdl_chain.hpp

TEST(chain, KdlJointAxisConventions) {
  // KDL's RotAxis joint at `origin` with `axis` (parent frame) is x -> Rot(axis, q) x + origin;
  // TransAxis is x -> x + origin + q axis. The KDL chains of this file rely on it.
  const Vec3 o(0.1, -0.2, 0.3), a = Vec3(0.3, -0.4, 0.5).normalized();
  const double q = 0.7;
  const Pose rot = from_kdl(KDL::Joint(kv(o), kv(a), KDL::Joint::RotAxis).pose(q));
  Pose expected = Pose::Identity();
  expected.linear() = Eigen::AngleAxisd(q, a).toRotationMatrix();
  expected.translation() = o;
  EXPECT_LT((rot.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  const Pose slide = from_kdl(KDL::Joint(kv(o), kv(a), KDL::Joint::TransAxis).pose(q));
  EXPECT_LT((slide.matrix() - Pose(Eigen::Translation3d(o + q * a)).matrix()).cwiseAbs().maxCoeff(), 1e-15);
  // a Segment's tip frame is its pose at q = 0 in the parent frame (KDL keeps joint.pose(0)^-1 f_tip),
  // so a segment with the joint at o and tip (R0, o) is the URDF link frame (Rot(R0 a, q) R0, o)
  const Mat3 R0 = rpy_rotation(0.4, 0.1, -0.8);
  KDL::Rotation kR0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) kR0(r, c) = R0(r, c);
  const KDL::Segment seg(KDL::Joint(kv(o), kR0 * kv(a), KDL::Joint::RotAxis), KDL::Frame(kR0, kv(o)));
  Pose link = Pose::Identity();
  link.linear() = R0 * Eigen::AngleAxisd(q, a).toRotationMatrix();
  link.translation() = o;
  EXPECT_LT((from_kdl(seg.pose(q)).matrix() - link.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  // KDL's RPY is rpy_rotation's (the URDF convention)
  const Pose r = from_kdl(KDL::Frame(KDL::Rotation::RPY(0.3, -0.2, 1.1)));
  EXPECT_LT((r.linear() - rpy_rotation(0.3, -0.2, 1.1)).cwiseAbs().maxCoeff(), 1e-15);
}

struct KdlCase {
  std::string label;
  int n;
  std::vector<int> prismatic;
  std::uint64_t seed;
  ChainKernels kernels;
  bool right_angles = false;  // random_chain's DH-like origins
};
void PrintTo(const KdlCase& c, std::ostream* os) { *os << c.label; }

class KdlAgreement : public ::testing::TestWithParam<KdlCase> {};

TEST_P(KdlAgreement, GenericKernelAgreesWithKdlOnARandomChain) {
  const KdlCase& cs = GetParam();
  const ChainDraw draw = random_chain(cs.n, cs.prismatic, cs.seed, cs.right_angles);
  const ChainModel model(to_chain(draw), {cs.kernels});
  ChainWorkspace ws;
  const KDL::Chain kc = to_kdl(draw);
  ASSERT_EQ(kc.getNrOfJoints(), static_cast<unsigned>(cs.n));
  const KDL::Vector g = kv(draw.gravity);
  KDL::ChainDynParam dyn(kc, g);
  KDL::ChainIdSolver_RNE id(kc, g);
  KDL::ChainFdSolver_RNE fd(kc, g);
  KDL::ChainFkSolverPos_recursive fk(kc);
  KDL::ChainJntToJacSolver jac(kc);
  const auto un = static_cast<unsigned>(cs.n);
  KDL::JntArray kq(un), kdq(un), kqdd(un), ktau(un), kout(un);
  KDL::JntSpaceInertiaMatrix H(un);
  KDL::Jacobian kJ(un);
  KDL::Wrenches none(kc.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::Frame F;
  auto from = [&](const KDL::JntArray& a) { return VecN(a.data); };

  Worst e_links("link frames"), e_tool("tool pose"), e_jac("Jacobian"), e_id("inverse dynamics"),
      e_g("gravity torque"), e_c("C dq"), e_nle("C dq + G"), e_m("mass matrix"), e_fd("forward dynamics"),
      e_ke("kinetic energy 1/2 dq' M_kdl dq");
  std::mt19937_64 rng(cs.seed + 1);
  ChainFrames frames;
  constexpr int kStates = 100;
  for (int s = 0; s < kStates; ++s) {
    VecN q(cs.n), dq = uniformN(rng, cs.n, -2, 2), qdd = uniformN(rng, cs.n, -5, 5), tau = uniformN(rng, cs.n, -20, 20);
    for (int i = 0; i < cs.n; ++i)
      q[i] = draw.joints[static_cast<std::size_t>(i)].prismatic ? uniform(rng, -0.5, 0.5) : uniform(rng, -kPi, kPi);
    const std::string state = describe("q", q) + describe("dq", dq) + describe("qdd", qdd) + describe("tau", tau);
    kq.data = q;
    kdq.data = dq;
    kqdd.data = qdd;

    forward_kinematics(model, ws, q, frames);
    for (int k = 0; k < cs.n; ++k) {
      ASSERT_GE(fk.JntToCart(kq, F, k + 1), 0);
      e_links.record(rel_err(frames.links[static_cast<std::size_t>(k)].matrix(), from_kdl(F).matrix()), state);
    }
    ASSERT_GE(fk.JntToCart(kq, F), 0);
    e_tool.record(rel_err(tool_pose(model, ws, q).matrix(), from_kdl(F).matrix()), state);
    e_tool.record(rel_err(frames.tool.matrix(), from_kdl(F).matrix()), state);
    ASSERT_GE(jac.JntToJac(kq, kJ), 0);
    e_jac.record(rel_err(geometric_jacobian(model, ws, q), JacobianN(kJ.data)), state);

    ASSERT_GE(id.CartToJnt(kq, kdq, kqdd, none, kout), 0);
    e_id.record(rel_err(inverse_dynamics(model, ws, q, dq, qdd), from(kout)), state);
    ASSERT_GE(dyn.JntToGravity(kq, kout), 0);
    const VecN G_kdl = from(kout);
    e_g.record(rel_err(gravity_torque(model, ws, q), G_kdl), state);
    ASSERT_GE(dyn.JntToCoriolis(kq, kdq, kout), 0);
    const VecN C_kdl = from(kout);
    e_c.record(rel_err(coriolis_torque(model, ws, q, dq), C_kdl), state);
    e_nle.record(rel_err(nonlinear_effects(model, ws, q, dq), VecN(C_kdl + G_kdl)), state);
    ASSERT_GE(dyn.JntToMass(kq, H), 0);
    const MatN M_kdl = H.data;
    e_m.record(rel_err(mass_matrix(model, ws, q), M_kdl), state);
    ktau.data = tau;
    ASSERT_GE(fd.CartToJnt(kq, kdq, ktau, none, kout), 0);
    e_fd.record(rel_err(forward_dynamics(model, ws, q, dq, tau), from(kout)), state);
    e_ke.record(rel_err(kinetic_energy(model, ws, q, dq), 0.5 * dq.dot(M_kdl * dq)), state);
  }
  for (const Worst* w : {&e_links, &e_tool, &e_jac, &e_id, &e_g, &e_c, &e_nle, &e_m, &e_fd, &e_ke}) w->check(cs.label);
}

std::vector<KdlCase> kdl_cases() {
  std::vector<KdlCase> out;
  for (ChainKernels k : {ChainKernels::fixed_size, ChainKernels::run_time}) {  // automatic is one of them
    const std::string tail = k == ChainKernels::fixed_size ? "_fixed" : "_run_time";
    out.push_back({"n1_revolute" + tail, 1, {}, 101, k});
    out.push_back({"n1_prismatic" + tail, 1, {0}, 102, k});
    out.push_back({"n2" + tail, 2, {1}, 103, k});
    out.push_back({"n7" + tail, 7, {}, 104, k});
    out.push_back({"n7_prismatic" + tail, 7, {3}, 105, k});
    out.push_back({"n12" + tail, 12, {2, 9}, 106, k});
    // every JointRotation shape (Rx(0), Rx(pi/2), Rx(pi), Rx(3 pi/2), general) and a prismatic joint
    out.push_back({"n12_right_angles" + tail, 12, {9}, 107, k, true});
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(chain, KdlAgreement, ::testing::ValuesIn(kdl_cases()),
                         [](const ::testing::TestParamInfo<KdlCase>& p) { return p.param.label; });

// ---- hand computations ---------------------------------------------------------------------------

TEST(chain, PendulumMassMatrixAndGravityTorque) {
  // One revolute joint about the base y axis (axis x in a joint frame turned Rz(pi/2)), a link with
  // its CoM l below the axis and principal moments (Ia, Ib, Ic) in an inertial frame turned Rz(pi/2)
  // from the link frame, whose y axis is then the joint axis (reversed): M = m l^2 + Ib + armature.
  // The CoM is at origin + (-l sin q, 0, -l cos q) (q = 0 hanging down): U = m g (z0 - l cos q),
  // G = dU/dq = m g l sin q.
  const double m = 2.5, l = 0.4, Ia = 0.03, Ib = 0.05, Ic = 0.07, arm = 0.02, g = 9.81;
  Chain c;
  c.name = "pendulum";
  ChainJoint J;
  J.origin.linear() = rpy_rotation(0, 0, kPi / 2);
  J.origin.translation() = Vec3(0.1, 0.2, 0.3);
  J.axis = Vec3::UnitX();  // base frame: Rz(pi/2) e_x = e_y
  J.armature = arm;
  J.inertial.mass = m;
  J.inertial.com = Vec3(0, 0, -l);
  J.inertial.rotation = rpy_rotation(0, 0, kPi / 2);  // inertial y = link -x
  J.inertial.inertia = Vec3(Ia, Ib, Ic).asDiagonal();
  c.joints.push_back(J);
  c.gravity = Vec3(0, 0, -g);
  const ChainModel model(c);
  ChainWorkspace ws;
  for (double q : {0.0, 0.3, -1.2, 2.5}) {
    VecN qn(1), dq(1), tau(1);
    qn << q;
    dq << 1.7;
    tau << 0.9;
    const double M = m * l * l + Ib + arm;
    const double U = m * g * (0.3 - l * std::cos(q));
    const double G = m * g * l * std::sin(q);
    EXPECT_NEAR(mass_matrix(model, ws, qn)(0, 0), M, 1e-15);
    EXPECT_NEAR(gravity_torque(model, ws, qn)[0], G, 1e-14);
    EXPECT_NEAR(coriolis_torque(model, ws, qn, dq)[0], 0.0, 1e-15);  // one joint: no Coriolis
    EXPECT_NEAR(forward_dynamics(model, ws, qn, dq, tau)[0], (0.9 - G) / M, 1e-14);
    EXPECT_NEAR(kinetic_energy(model, ws, qn, dq), 0.5 * M * 1.7 * 1.7, 1e-15);
    EXPECT_NEAR(potential_energy(model, ws, qn), U, 1e-14);
    const Pose T = tool_pose(model, ws, qn);
    EXPECT_LT((T.translation() - Vec3(0.1, 0.2, 0.3)).norm(), 1e-15);
    const JacobianN Jq = geometric_jacobian(model, ws, qn);
    EXPECT_LT((Jq.col(0) - (Eigen::Matrix<double, 6, 1>() << 0, 0, 0, 0, 1, 0).finished()).norm(), 1e-15);
  }
}

TEST(chain, VerticalSliderCarriesItsWeight) {
  // A prismatic joint along the base z axis: M = m + armature, G = m g, Jacobian (e_z; 0).
  const double m = 3.0, arm = 0.5, g = 9.81;
  Chain c;
  ChainJoint J;
  J.type = JointType::prismatic;
  J.inertial.mass = m;
  J.inertial.com = Vec3(0.1, 0, 0.2);
  J.inertial.inertia = Vec3(0.1, 0.1, 0.1).asDiagonal();
  J.armature = arm;
  c.joints.push_back(J);
  c.tool.translation() = Vec3(0, 0, 0.05);
  const ChainModel model(c);
  ChainWorkspace ws;
  VecN q(1), dq(1), tau(1);
  q << 0.25;
  dq << -0.4;
  tau << 50;
  EXPECT_NEAR(mass_matrix(model, ws, q)(0, 0), m + arm, 1e-15);
  EXPECT_NEAR(gravity_torque(model, ws, q)[0], m * g, 1e-14);
  EXPECT_NEAR(forward_dynamics(model, ws, q, dq, tau)[0], (50 - m * g) / (m + arm), 1e-14);
  EXPECT_NEAR(potential_energy(model, ws, q), m * g * (0.25 + 0.2), 1e-14);
  EXPECT_NEAR(kinetic_energy(model, ws, q, dq), 0.5 * (m + arm) * 0.16, 1e-15);
  EXPECT_NEAR(tool_pose(model, ws, q).translation().z(), 0.3, 1e-15);
  const JacobianN Jq = geometric_jacobian(model, ws, q);
  EXPECT_LT((Jq.col(0) - (Eigen::Matrix<double, 6, 1>() << 0, 0, 1, 0, 0, 0).finished()).norm(), 1e-15);
}

// ---- finite differences and physics ------------------------------------------------------------

/// A 7-joint chain with a prismatic joint, as the KDL cases draw it.
ChainModel seven(ChainKernels kernels = ChainKernels::automatic) {
  return ChainModel(to_chain(random_chain(7, {4}, 777)), {kernels});
}

TEST(chain, JacobianEqualsFiniteDifferencesOfTheToolPose) {
  // central differences, step 1e-6: truncation ~1e-12, round-off ~1e-10; tolerance 1e-8
  const ChainModel model = seven();
  ChainWorkspace ws;
  std::mt19937_64 rng(7);
  const double h = 1e-6;
  for (int s = 0; s < 50; ++s) {
    const VecN q = uniformN(rng, 7, -kPi, kPi);
    const JacobianN J = geometric_jacobian(model, ws, q);
    for (int k = 0; k < 7; ++k) {
      VecN qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      const Pose Tp = tool_pose(model, ws, qp), Tm = tool_pose(model, ws, qm);
      const Vec3 v = (Tp.translation() - Tm.translation()) / (2 * h);
      const Eigen::AngleAxisd turn(Tp.linear() * Tm.linear().transpose());  // about 2h w
      const Vec3 w = turn.angle() * turn.axis() / (2 * h);
      EXPECT_LT((J.col(k).head<3>() - v).norm(), 1e-8) << "joint " << k;
      EXPECT_LT((J.col(k).tail<3>() - w).norm(), 1e-8) << "joint " << k;
    }
  }
}

TEST(chain, MassMatrixIsSymmetricPositiveDefinite) {
  for (int n : {1, 2, 7, 12}) {
    const ChainModel model(to_chain(random_chain(n, n > 2 ? std::vector<int>{1} : std::vector<int>{}, 50 + n)));
    ChainWorkspace ws;
    std::mt19937_64 rng(n);
    for (int s = 0; s < 100; ++s) {
      const MatN M = mass_matrix(model, ws, uniformN(rng, n, -kPi, kPi));
      EXPECT_EQ((M - M.transpose()).cwiseAbs().maxCoeff(), 0.0);
      const VecN e = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
      EXPECT_GT(e.minCoeff(), 0.0) << "n = " << n;
    }
  }
}

TEST(chain, PowerOfCoriolisMatchesTheRateOfTheMassMatrix) {
  // dM/dt - 2C is skew: dq'(dM/dt)dq = 2 dq' (C dq), dM/dt by central differences along dq.
  // Relative tolerance 1e-7 (step 1e-6: truncation 1e-12, round-off 1e-10 of |M| ~ 10).
  const ChainModel model = seven();
  ChainWorkspace ws;
  std::mt19937_64 rng(11);
  const double h = 1e-6;
  for (int s = 0; s < 50; ++s) {
    const VecN q = uniformN(rng, 7, -kPi, kPi), dq = uniformN(rng, 7, -2, 2);
    const MatN Mdot = (mass_matrix(model, ws, VecN(q + h * dq)) - mass_matrix(model, ws, VecN(q - h * dq))) / (2 * h);
    const double lhs = dq.dot(Mdot * dq), rhs = 2 * dq.dot(coriolis_torque(model, ws, q, dq));
    EXPECT_LT(std::abs(lhs - rhs), 1e-7 * std::max(1.0, std::abs(rhs))) << lhs << " vs " << rhs;
  }
}

TEST(chain, GravityTorqueIsTheGradientOfThePotentialEnergy) {
  const ChainModel model = seven();
  ChainWorkspace ws;
  std::mt19937_64 rng(13);
  const double h = 1e-6;
  for (int s = 0; s < 50; ++s) {
    const VecN q = uniformN(rng, 7, -kPi, kPi);
    const VecN G = gravity_torque(model, ws, q);
    for (int k = 0; k < 7; ++k) {
      VecN qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      const double dU = (potential_energy(model, ws, qp) - potential_energy(model, ws, qm)) / (2 * h);
      EXPECT_NEAR(G[k], dU, 1e-7 * std::max(1.0, G.cwiseAbs().maxCoeff()));
    }
  }
}

/// Total energy after integrating the unforced chain for `duration` with RK4 steps of `dt`.
double energy_drift(const ChainModel& model, double dt, double duration) {
  ChainWorkspace ws;
  const int n = model.dof();
  VecN q = VecN::Zero(n), dq(n);
  for (int i = 0; i < n; ++i) {
    q[i] = 0.3 * std::sin(1.0 + i);
    dq[i] = 0.5 * std::cos(2.0 + i);
  }
  const VecN zero = VecN::Zero(n);
  auto energy = [&] { return kinetic_energy(model, ws, q, dq) + potential_energy(model, ws, q); };
  const double E0 = energy();
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int s = 0; s < steps; ++s) {
    const VecN k1q = dq, k1v = forward_dynamics(model, ws, q, dq, zero);
    const VecN k2q = dq + 0.5 * dt * k1v, k2v = forward_dynamics(model, ws, VecN(q + 0.5 * dt * k1q), k2q, zero);
    const VecN k3q = dq + 0.5 * dt * k2v, k3v = forward_dynamics(model, ws, VecN(q + 0.5 * dt * k2q), k3q, zero);
    const VecN k4q = dq + dt * k3v, k4v = forward_dynamics(model, ws, VecN(q + dt * k3q), k4q, zero);
    q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    dq += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  return std::abs(energy() - E0) / std::max(1.0, std::abs(E0));
}

TEST(chain, AFreeSwingConservesEnergyAtFourthOrder) {
  // 7 joints (one prismatic), tilted gravity, 1 s: the relative energy error at dt = 1e-3 is below
  // 1e-8, and halving the step divides it by about 16 (fourth order).
  const ChainModel model = seven();
  const double e1 = energy_drift(model, 1e-3, 1.0), e2 = energy_drift(model, 5e-4, 1.0);
  std::printf("[ chain    ] energy drift over 1 s: %.3e at dt = 1e-3, %.3e at dt = 5e-4 (ratio %.1f)\n", e1, e2, e1 / e2);
  EXPECT_LT(e1, 1e-8);
  EXPECT_GT(e1 / e2, 10.0);
  EXPECT_LT(e1 / e2, 24.0);
}

TEST(chain, ShapesOfJointRotationsAreClassified) {
  // the KDL case n12_right_angles covers every shape: check that its model has them where expected
  using chain_detail::JointRotation;
  const ChainModel m(to_chain(random_chain(12, {9}, 107, true)));
  const JointRotation expected[] = {JointRotation::rx0,     JointRotation::rx90,   JointRotation::rx180,
                                    JointRotation::rx270,   JointRotation::general, JointRotation::rx90,
                                    JointRotation::general, JointRotation::general, JointRotation::rx0,
                                    JointRotation::general, JointRotation::rx180,  JointRotation::general};
  for (int k = 0; k < 12; ++k)
    EXPECT_EQ(static_cast<int>(m.joint(k).rotation), static_cast<int>(expected[k])) << "joint " << k + 1;
  // joint 7's random axis turns kernel frame 7, so joint 8's F is general; joint 10 is prismatic
  // the shipped Panda: joint 1 at rpy 0, joints 2 and 5 at -pi/2, the others at pi/2 (6e-17 snapped)
  const ChainModel panda(load_urdf(data_dir() + "/robots/panda.urdf").chain);
  const JointRotation panda_expected[] = {JointRotation::rx0,   JointRotation::rx270, JointRotation::rx90,
                                          JointRotation::rx90,  JointRotation::rx270, JointRotation::rx90,
                                          JointRotation::rx90};
  for (int k = 0; k < 7; ++k)
    EXPECT_EQ(static_cast<int>(panda.joint(k).rotation), static_cast<int>(panda_expected[k])) << "Panda joint " << k + 1;
}

TEST(chain, FixedSizeAndRunTimeLoopsGiveTheSameBits) {
  // the claim of ChainKernels (the same arithmetic in both forms), not an accuracy check
  for (int n : {2, 7, 12, -12}) {  // -12: the 12 joints of every JointRotation shape
    const Chain c = n > 0 ? to_chain(random_chain(n, {1}, 300 + n)) : to_chain(random_chain(12, {9}, 107, true));
    n = std::abs(n);
    const ChainModel a(c, {ChainKernels::fixed_size}), b(c, {ChainKernels::run_time});
    ChainWorkspace ws;
    std::mt19937_64 rng(n);
    for (int s = 0; s < 20; ++s) {
      const VecN q = uniformN(rng, n, -kPi, kPi), dq = uniformN(rng, n, -2, 2), x = uniformN(rng, n, -5, 5);
      EXPECT_EQ(inverse_dynamics(a, ws, q, dq, x), inverse_dynamics(b, ws, q, dq, x));
      EXPECT_EQ(mass_matrix(a, ws, q), mass_matrix(b, ws, q));
      EXPECT_EQ(forward_dynamics(a, ws, q, dq, x), forward_dynamics(b, ws, q, dq, x));
      EXPECT_EQ(kinetic_energy(a, ws, q, dq), kinetic_energy(b, ws, q, dq));
    }
  }
}

// ---- validation ----------------------------------------------------------------------------------

/// The InputError message of model construction, or "" if none.
std::string rejection(const Chain& c) {
  try {
    const ChainModel m(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

Chain valid_chain() { return to_chain(random_chain(3, {}, 5)); }

TEST(chain, RejectsANonUnitAxisNamingTheJointAndTheValue) {
  Chain c = valid_chain();
  c.joints[1].axis = Vec3(0, 0, 2);
  const std::string msg = rejection(c);
  EXPECT_EQ(msg, "random: joint j2.axis: must be a unit vector (|axis| = 1 within 1e-9) (got [0, 0, 2])");
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(chain, RejectsANegativeMassNamingTheLinkAndTheValue) {
  Chain c = valid_chain();
  c.joints[2].inertial.mass = -1.5;
  EXPECT_EQ(rejection(c), "random: link l3.inertial.mass: must be in (0, 10000] (got -1.5)");
}

TEST(chain, RejectsAnInertiaBreakingTheTriangleInequality) {
  // principal moments 0.01, 0.02, 0.05: 0.05 > 0.01 + 0.02 (positive definite, not a rigid body)
  Chain c = valid_chain();
  c.joints[0].inertial.inertia = Vec3(0.01, 0.02, 0.05).asDiagonal();
  const std::string msg = rejection(c);
  EXPECT_EQ(msg.rfind("random: link l1.inertial.inertia: breaks the triangle inequality of principal moments [", 0), 0u) << msg;
  EXPECT_NE(msg.find("(got [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.05]])"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(chain, RejectsTheRestOfTheRules) {
  auto msg = [](auto edit) {
    Chain c = valid_chain();
    edit(c);
    return rejection(c);
  };
  EXPECT_EQ(msg([](Chain& c) { c.joints.clear(); }), "random: joints: a chain has 1 to 12 joints (got 0)");
  EXPECT_EQ(msg([](Chain& c) {
              const ChainJoint j = c.joints[0];
              c.joints.resize(13, j);
            }), "random: joints: a chain has 1 to 12 joints (got 13)");
  EXPECT_NE(msg([](Chain& c) { c.joints[0].inertial.inertia(0, 0) = -0.1; }).find("link l1.inertial.inertia: must be positive definite"), std::string::npos);
  EXPECT_NE(msg([](Chain& c) { c.joints[1].origin.linear()(0, 0) = 1.1; }).find("joint j2.origin.rotation: must be a rotation"), std::string::npos);
  EXPECT_NE(msg([](Chain& c) { c.joints[1].inertial.rotation = -Mat3::Identity(); }).find("link l2.inertial.rotation: must be a rotation"), std::string::npos);
  EXPECT_EQ(msg([](Chain& c) { c.joints[2].armature = -0.1; }), "random: joint j3.armature: must be in [0, 10000] (got -0.1)");
  EXPECT_EQ(msg([](Chain& c) { c.gravity.y() = NAN; }), "random: gravity[1]: must be in [-1000, 1000] (got nan)");
  EXPECT_EQ(msg([](Chain& c) { c.joints[0].name.clear(); c.joints[0].axis.setZero(); }),
            "random: joint 1.axis: must be a unit vector (|axis| = 1 within 1e-9) (got [0, 0, 0])");
  EXPECT_EQ(msg([](Chain&) {}), "");
}

TEST(chain, AVectorOfTheWrongSizeIsAnInvalidArgument) {
  const ChainModel model(valid_chain());
  ChainWorkspace ws;
  try {
    gravity_torque(model, ws, VecN::Zero(6));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "gravity_torque: q: expected 3 joint values, got 6");
  }
  EXPECT_THROW(forward_dynamics(model, ws, VecN::Zero(3), VecN::Zero(3), VecN::Zero(2)), std::invalid_argument);
}

TEST(chain, ChainFromDhKeepsTheParameterSetsNamesAndArmature) {
  RobotParams p = resolve_robot_params("paper");
  p.armature << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const Chain c = chain_from_dh(p);
  ASSERT_EQ(c.dof(), 6);
  EXPECT_EQ(c.name, "paper");
  EXPECT_EQ(c.joints[3].name, "joint4");
  EXPECT_EQ(c.joints[3].link, "link4");
  EXPECT_EQ(c.joints[3].armature, 0.4);
  EXPECT_EQ(c.gravity, p.gravity);
}

// ---- no allocation per call ----------------------------------------------------------------------

TEST(chain, TheCounterCountsAllocations) {
  const long before = g_allocations.load();
  const Chain c = valid_chain();  // a vector of joints with names: allocates
  EXPECT_GT(g_allocations.load() - before, 0);
  EXPECT_EQ(c.dof(), 3);
}

TEST(chain, NoKernelAllocates) {
  for (int n : {6, 7, 12})
    for (ChainKernels kernels : {ChainKernels::automatic, ChainKernels::fixed_size, ChainKernels::run_time}) {
      const ChainModel model(to_chain(random_chain(n, {1}, 900 + n)), {kernels});
      ChainWorkspace ws;
      ChainFrames frames;
      JacobianN J;
      MatN M;
      VecN nle;
      std::mt19937_64 rng(3);
      const VecN q = uniformN(rng, n, -1, 1), dq = uniformN(rng, n, -1, 1), qdd = uniformN(rng, n, -1, 1);
      VecN sink = VecN::Zero(n);
      double energy = 0;
      const long before = g_allocations.load();
      for (int k = 0; k < 100; ++k) {
        forward_kinematics(model, ws, q, frames);
        sink[0] += frames.tool.translation().x() + tool_pose(model, ws, q).translation().y();
        geometric_jacobian(model, ws, q, J);
        sink[0] += J(0, 0);
        sink += inverse_dynamics(model, ws, q, dq, qdd) + gravity_torque(model, ws, q) +
                coriolis_torque(model, ws, q, dq) + nonlinear_effects(model, ws, q, dq);
        mass_matrix(model, ws, q, M);
        mass_matrix_and_nonlinear_effects(model, ws, q, dq, M, nle);
        sink += M.col(0) + nle + forward_dynamics(model, ws, q, dq, sink * 0);
        energy += kinetic_energy(model, ws, q, dq) + potential_energy(model, ws, q);
      }
      EXPECT_EQ(g_allocations.load() - before, 0) << "n = " << n;
      EXPECT_TRUE(sink.allFinite() && std::isfinite(energy));
    }
}

}  // namespace
}  // namespace smctune
