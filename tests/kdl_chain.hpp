#pragma once
// Builds an Orocos KDL chain from a smctune parameter set, independently of RobotModel, so that the
// test suite (test_kdl.cpp) and the benchmarks (bench/bench_dynamics.cpp) can compare smctune's
// kinematics and dynamics against a second implementation. Header-only; used by tests and bench.
//
// KDL conventions this relies on (KDL 1.5.1, checked against /usr/include/kdl and by test_kdl):
//  * Segment::pose(q) = joint.pose(q) * f_tip. With Joint::RotZ and f_tip = Frame::DH(a, alpha, d, 0)
//    = Tz(d) Tx(a) Rx(alpha), a segment is the standard-DH A_i = Rz(q) Tz(d) Tx(a) Rx(alpha), and
//    the segment's tip frame is DH frame i.
//  * A segment's RigidBodyInertia is expressed in its tip frame, about the tip origin (the
//    recursions multiply it with twists expressed in the tip frame). RigidBodyInertia(m, c, Ic)
//    takes c = vector from that reference point to the CoM and Ic = rotational inertia about the
//    CoM (it applies the parallel-axis shift itself). This is exactly how smctune stores link i
//    (CoM and inertia about the CoM, frame-i axes), so no conversion is needed.
//  * The joint's scalar inertia (Joint(type, scale, offset, inertia)) is smctune's armature. KDL
//    1.5.1 adds it in ChainIdSolver_RNE, ChainDynParam::JntToMass and hence ChainFdSolver_RNE;
//    test_kdl asserts that on a probe chain (test kdl.JointInertiaIsIncluded).
//  * The payload is a point mass in frame 6: it gets its own fixed segment (Joint::None) with an
//    identity f_tip, so KDL composes it with link 6 itself rather than us merging it by hand.
//  * All solvers keep a reference to the chain: KdlArm owns the chain and its solvers together
//    and is neither copyable nor movable.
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

#include "smctune/model.hpp"
#include "smctune/types.hpp"

namespace smctune::kdl {

inline KDL::Vector to_kdl(const Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

/// Rotational inertia tensor (symmetric 3x3) in KDL's argument order Ixx, Iyy, Izz, Ixy, Ixz, Iyz;
/// the products are the tensor's off-diagonal entries as stored (no sign change).
inline KDL::RotationalInertia to_kdl_inertia(const Mat3& I) {
  return KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
}

/// Six revolute segments (DH frames 1..6) plus a fixed payload segment: 7 segments, 6 joints.
inline KDL::Chain make_chain(const RobotParams& p) {
  KDL::Chain chain;
  for (int i = 0; i < kDof; ++i) {
    const LinkParams& L = p.links[i];
    const KDL::Joint joint(KDL::Joint::RotZ, /*scale=*/1.0, /*offset=*/0.0,
                           /*inertia=*/p.armature[i]);
    const KDL::Frame f_tip = KDL::Frame::DH(L.a, L.alpha, L.d, 0.0);
    const KDL::RigidBodyInertia body(L.mass, to_kdl(L.com), to_kdl_inertia(L.inertia));
    chain.addSegment(KDL::Segment("link" + std::to_string(i + 1), joint, f_tip, body));
  }
  const KDL::RigidBodyInertia payload(p.payload.mass, to_kdl(p.payload.com),
                                      KDL::RotationalInertia::Zero());
  chain.addSegment(KDL::Segment("payload", KDL::Joint(KDL::Joint::None), KDL::Frame::Identity(),
                                payload));
  return chain;
}

inline void to_kdl(const Vec6& v, KDL::JntArray& out) { out.data = v; }  // out sized 6: no alloc
inline KDL::JntArray to_jnt(const Vec6& v) {
  KDL::JntArray a(kDof);
  a.data = v;
  return a;
}
inline Vec6 from_kdl(const KDL::JntArray& a) { return a.data.head<kDof>(); }
inline Mat6 from_kdl(const KDL::JntSpaceInertiaMatrix& H) { return H.data.topLeftCorner<kDof, kDof>(); }
/// KDL::Jacobian rows: linear velocity (0-2) then angular velocity (3-5), as smctune's.
inline Jacobian from_kdl(const KDL::Jacobian& J) { return J.data.leftCols<kDof>(); }
inline Pose from_kdl(const KDL::Frame& F) {
  Pose T = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = F.M(r, c);
    T.translation()[r] = F.p(r);
  }
  return T;
}

/// A KDL chain built from `params` with one instance of every solver the cross-check uses, and
/// preallocated in/out arrays. Not thread-safe (KDL solvers keep scratch); one per thread.
struct KdlArm {
  KDL::Chain chain;  // first: the solvers below hold references to it
  KDL::Vector gravity;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE id;
  KDL::ChainFdSolver_RNE fd;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::Wrenches no_wrench;  // zero external wrench per segment
  KDL::JntArray q{kDof}, dq{kDof}, qdd{kDof}, tau{kDof};
  KDL::JntSpaceInertiaMatrix H{kDof};
  KDL::Jacobian J{kDof};
  KDL::Frame frame;

  explicit KdlArm(const RobotParams& params)
      : chain(make_chain(params)),
        gravity(to_kdl(params.gravity)),
        dyn(chain, gravity),
        id(chain, gravity),
        fd(chain, gravity),
        fk(chain),
        jac(chain),
        no_wrench(chain.getNrOfSegments(), KDL::Wrench::Zero()) {}
  KdlArm(const KdlArm&) = delete;
  KdlArm& operator=(const KdlArm&) = delete;
};

}  // namespace smctune::kdl
