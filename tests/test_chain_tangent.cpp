// The tangent kernels (chain.hpp: inverse_dynamics_tangent, forward_dynamics_tangent) against
// independent references, never against the Jet path itself:
//  * central differences of the double kernels inverse_dynamics and forward_dynamics in each
//    direction, on the shipped Panda, the paper's UR5 (chain_from_dh) and a 5-joint chain with a
//    prismatic joint, general joint rotations and tilted axes (the three arms have every
//    JointRotation shape between them), at seeded random states, for P = 1, 7, 8, 9 and 27
//    directions (part of a Jet pass, one full pass, one pass and a bit, several passes);
//  * the value tau of the Jet path against inverse_dynamics;
//  * a pendulum by hand; sizes and their messages.
// Error measure (as test_chain.cpp): max |ours - reference| / max(1, max |reference|), per direction.
// Central differences at step h = 1e-5 (directions of entries in [-1, 1]), the best of the steps
// tried: worst over the arms (20 states per P and arm; the test prints them), inverse dynamics /
// forward dynamics: h = 1e-4: 3e-8 / 5e-7 (truncation, ~h^2); 1e-5: 8e-10 / 7e-9; 3e-6: 4e-9 /
// 3e-8; 1e-6: 8e-9 / 7e-8 (round-off, ~1/h). Tolerance 1e-7.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <ostream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/model.hpp"
#include "smctune/urdf.hpp"

namespace smctune {
namespace {

constexpr double kStep = 1e-5;      // central differences
constexpr double kFdTol = 1e-7;     // against central differences
constexpr double kValueTol = 1e-12; // tau of the Jet path against inverse_dynamics

template <class A, class B>
double rel_err(const Eigen::MatrixBase<A>& ours, const Eigen::MatrixBase<B>& ref) {
  return (ours - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}

double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

/// n x P directions of entries in [-1, 1].
TangentN directions(std::mt19937_64& rng, int n, int P) {
  TangentN D(n, P);
  for (int c = 0; c < P; ++c)
    for (int i = 0; i < n; ++i) D(i, c) = uniform(rng, -1, 1);
  return D;
}

/// 5 joints: a general origin rotation with a tilted axis, a prismatic joint along z, Rx(pi) and
/// Rx(pi/2) origins about z (shapes rx180, rx90), a general one again; full inertias in turned
/// inertial frames, armature, a tilted gravity.
Chain mixed_chain() {
  Chain c;
  c.name = "mixed";
  const Vec3 rpy[] = {{0.3, -0.7, 1.1}, {-0.4, 0.2, 0.9}, {kPi, 0, 0}, {kPi / 2, 0, 0}, {1.3, 0.5, -2.1}};
  const Vec3 axis[] = {Vec3(0.3, -0.5, 0.8).normalized(), Vec3::UnitZ(), Vec3::UnitZ(), Vec3::UnitZ(),
                       Vec3(-0.6, 0.1, 0.4).normalized()};
  for (int k = 0; k < 5; ++k) {
    ChainJoint J;
    J.type = k == 1 ? JointType::prismatic : JointType::revolute;
    J.origin.linear() = rpy_rotation(rpy[k].x(), rpy[k].y(), rpy[k].z());
    J.origin.translation() = Vec3(0.05 * k, -0.12, 0.2 + 0.03 * k);
    J.axis = axis[k];
    J.armature = 0.02 * (k + 1);
    J.inertial.mass = 1.5 + 0.4 * k;
    J.inertial.com = Vec3(0.04, -0.03 * k, 0.1);
    J.inertial.rotation = rpy_rotation(0.2 * k, -0.3, 0.5);
    J.inertial.inertia = Vec3(0.02, 0.03, 0.04).asDiagonal();
    c.joints.push_back(J);
  }
  c.gravity = Vec3(0.8, -1.3, -9.6);
  return c;
}

struct Arm {
  std::string label;
  Chain chain;
};
void PrintTo(const Arm& a, std::ostream* os) { *os << a.label; }

std::vector<Arm> arms() {
  return {{"panda", load_urdf(data_dir() + "/robots/panda.urdf").chain},
          {"ur5", chain_from_dh(resolve_robot_params("paper"))},
          {"mixed", mixed_chain()}};
}

/// Worst error of one quantity over the states, printed and checked at the end.
struct Worst {
  const char* what;
  double tol, err = 0;
  void record(double e) { err = std::isnan(e) ? e : std::max(err, e); }
  void check(const std::string& label) const {
    std::printf("[ tangent  ] %-6s %-44s worst %.3e (tol %.0e)\n", label.c_str(), what, err, tol);
    EXPECT_LE(err, tol) << label << ": " << what;
  }
};

class Arms : public ::testing::TestWithParam<Arm> {};

TEST_P(Arms, TangentsEqualCentralDifferencesOfTheDoubleKernels) {
  const ChainModel model(GetParam().chain);
  const int n = model.dof();
  ChainWorkspace ws;
  std::mt19937_64 rng(20261218);
  Worst e_id{"inverse dynamics, q dq qdd directions", kFdTol}, e_held{"inverse dynamics, qdd held", kFdTol},
      e_tau{"tau of the Jet path vs inverse_dynamics", kValueTol}, e_fd{"forward dynamics", kFdTol};
  for (int P : {1, 7, 8, 9, 27})
    for (int s = 0; s < 20; ++s) {
      VecN q(n), dq(n), qdd(n), tau(n);
      for (int i = 0; i < n; ++i) {
        q[i] = model.joint(i).prismatic != 0 ? uniform(rng, -0.3, 0.3) : uniform(rng, -kPi, kPi);
        dq[i] = uniform(rng, -2, 2);
        qdd[i] = uniform(rng, -5, 5);
        tau[i] = uniform(rng, -20, 20);
      }
      const TangentN dQ = directions(rng, n, P), dV = directions(rng, n, P), dA = directions(rng, n, P),
                     dU = directions(rng, n, P);
      TangentN dtau, dtau_held, dqdd;
      VecN tau_jet;
      inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, dA, dtau, &tau_jet);
      inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, TangentN(), dtau_held);
      ASSERT_EQ(dtau.rows(), n);
      ASSERT_EQ(dtau.cols(), P);
      e_tau.record(rel_err(tau_jet, inverse_dynamics(model, ws, q, dq, qdd)));
      const VecN acc = forward_dynamics(model, ws, q, dq, tau);
      forward_dynamics_tangent(model, ws, q, dq, acc, dQ, dV, dU, dqdd);
      ASSERT_EQ(dqdd.cols(), P);
      for (int c = 0; c < P; ++c) {
        auto at = [&](double h) {  // the state moved by h along direction c
          return std::make_tuple(VecN(q + h * dQ.col(c)), VecN(dq + h * dV.col(c)), VecN(qdd + h * dA.col(c)),
                                 VecN(tau + h * dU.col(c)));
        };
        const auto [qp, dqp, qddp, taup] = at(kStep);
        const auto [qm, dqm, qddm, taum] = at(-kStep);
        const VecN id = (inverse_dynamics(model, ws, qp, dqp, qddp) - inverse_dynamics(model, ws, qm, dqm, qddm)) / (2 * kStep);
        const VecN held = (inverse_dynamics(model, ws, qp, dqp, qdd) - inverse_dynamics(model, ws, qm, dqm, qdd)) / (2 * kStep);
        const VecN fd = (forward_dynamics(model, ws, qp, dqp, taup) - forward_dynamics(model, ws, qm, dqm, taum)) / (2 * kStep);
        e_id.record(rel_err(dtau.col(c), id));
        e_held.record(rel_err(dtau_held.col(c), held));
        e_fd.record(rel_err(dqdd.col(c), fd));
      }
    }
  for (const Worst* w : {&e_id, &e_held, &e_tau, &e_fd}) w->check(GetParam().label);
}

TEST_P(Arms, EveryJetPassGivesTheSameDerivativesAsAPassOfItsOwn) {
  // a direction's derivatives do not depend on the other columns of its pass, nor on the pass it
  // falls in: column 19 of 27 (third pass) alone gives the same bits
  const ChainModel model(GetParam().chain);
  const int n = model.dof();
  std::mt19937_64 rng(5);
  VecN q(n), dq(n), qdd(n);
  for (int i = 0; i < n; ++i) {
    q[i] = uniform(rng, -0.3, 0.3);
    dq[i] = uniform(rng, -2, 2);
    qdd[i] = uniform(rng, -5, 5);
  }
  const TangentN dQ = directions(rng, n, 27), dV = directions(rng, n, 27), dA = directions(rng, n, 27);
  TangentN all, one;
  inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, dA, all);
  inverse_dynamics_tangent(model, q, dq, qdd, dQ.col(19), dV.col(19), dA.col(19), one);
  EXPECT_EQ(all.col(19), one.col(0));
}

// test names: chain_tangent/Arms.<test>/<arm>
INSTANTIATE_TEST_SUITE_P(chain_tangent, Arms, ::testing::ValuesIn(arms()),
                         [](const ::testing::TestParamInfo<Arm>& p) { return p.param.label; });

TEST(chain_tangent, TheMixedChainHasTheShapesItIsMeantToCover) {
  using chain_detail::JointRotation;
  const ChainModel m(mixed_chain());
  const JointRotation expected[] = {JointRotation::general, JointRotation::general, JointRotation::rx180,
                                    JointRotation::rx90, JointRotation::general};
  for (int k = 0; k < 5; ++k)
    EXPECT_EQ(static_cast<int>(m.joint(k).rotation), static_cast<int>(expected[k])) << "joint " << k + 1;
  EXPECT_EQ(m.joint(1).prismatic, 1.0);
}

TEST(chain_tangent, PendulumDerivativesByHand) {
  // One revolute joint about the base z axis, gravity along -y, the CoM at distance l along the link's
  // x axis: its height is l sin q, so tau = M qdd + m g l cos q with M = m l^2 + I_zz + armature,
  // dtau/dq = -m g l sin q, dtau/ddq = 0, dtau/dqdd = M; and qdd = (tau - m g l cos q) / M, so
  // dqdd/dq = m g l sin q / M, dqdd/ddq = 0, dqdd/dtau = 1 / M.
  const double m = 2.5, l = 0.4, Izz = 0.04, arm = 0.02, g = 9.81;
  Chain c;
  c.name = "pendulum";
  ChainJoint J;
  J.armature = arm;
  J.inertial.mass = m;
  J.inertial.com = Vec3(l, 0, 0);
  J.inertial.inertia = Vec3(0.02, 0.03, Izz).asDiagonal();
  c.joints.push_back(J);
  c.gravity = Vec3(0, -g, 0);
  const ChainModel model(c);
  ChainWorkspace ws;
  const double M = m * l * l + Izz + arm;
  TangentN dQ(1, 4), dV(1, 4), dA(1, 4), dU(1, 4);  // unit directions, then a combination
  dQ << 1, 0, 0, 0.5;
  dV << 0, 1, 0, 2;
  dA << 0, 0, 1, -1;
  dU << 0, 0, 1, 3;
  for (double qv : {0.0, 0.7, -2.2, 3.0}) {
    VecN q(1), dq(1), qdd(1);
    q << qv;
    dq << 1.3;
    qdd << -0.8;
    const double dq_tau = -m * g * l * std::sin(qv);
    TangentN dtau;
    VecN tau;
    inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, dA, dtau, &tau);
    EXPECT_NEAR(tau[0], M * -0.8 + m * g * l * std::cos(qv), 1e-13);
    EXPECT_NEAR(dtau(0, 0), dq_tau, 1e-13);
    EXPECT_NEAR(dtau(0, 1), 0.0, 1e-13);
    EXPECT_NEAR(dtau(0, 2), M, 1e-14);
    EXPECT_NEAR(dtau(0, 3), 0.5 * dq_tau - M, 1e-13);
    // forward dynamics at tau = 1.1: qdd = (1.1 - m g l cos q) / M
    VecN torque(1);
    torque << 1.1;
    const VecN acc = forward_dynamics(model, ws, q, dq, torque);
    EXPECT_NEAR(acc[0], (1.1 - m * g * l * std::cos(qv)) / M, 1e-13);
    TangentN dqdd;
    forward_dynamics_tangent(model, ws, q, dq, acc, dQ, dV, dU, dqdd);
    EXPECT_NEAR(dqdd(0, 0), -dq_tau / M, 1e-13);
    EXPECT_NEAR(dqdd(0, 1), 0.0, 1e-13);
    EXPECT_NEAR(dqdd(0, 2), 1 / M, 1e-14);
    EXPECT_NEAR(dqdd(0, 3), (-0.5 * dq_tau + 3) / M, 1e-13);
  }
}

TEST(chain_tangent, NoDirectionsGiveTauAndAnEmptyTangent) {
  const ChainModel model(mixed_chain());
  ChainWorkspace ws;
  const VecN q = VecN::Constant(5, 0.3), dq = VecN::Constant(5, -0.5), qdd = VecN::Constant(5, 1.2);
  TangentN dtau;
  VecN tau;
  inverse_dynamics_tangent(model, q, dq, qdd, TangentN(5, 0), TangentN(5, 0), TangentN(), dtau, &tau);
  EXPECT_EQ(dtau.rows(), 5);
  EXPECT_EQ(dtau.cols(), 0);
  EXPECT_LE(rel_err(tau, inverse_dynamics(model, ws, q, dq, qdd)), kValueTol);
}

TEST(chain_tangent, WrongSizesAreInvalidArgumentsNamingBothSizes) {
  const ChainModel model(load_urdf(data_dir() + "/robots/panda.urdf").chain);
  ChainWorkspace ws;
  const VecN x = VecN::Zero(7);
  const TangentN D = TangentN::Zero(7, 8);
  TangentN out;
  auto message = [](auto call) {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_EQ(message([&] { inverse_dynamics_tangent(model, VecN::Zero(6), x, x, D, D, D, out); }),
            "inverse_dynamics_tangent: q: expected 7 joint values, got 6");
  EXPECT_EQ(message([&] { inverse_dynamics_tangent(model, x, x, x, TangentN::Zero(6, 8), D, D, out); }),
            "inverse_dynamics_tangent: dQ: expected 7 x 8 (joints x directions), got 6 x 8");
  EXPECT_EQ(message([&] { inverse_dynamics_tangent(model, x, x, x, D, TangentN::Zero(7, 9), D, out); }),
            "inverse_dynamics_tangent: dV: expected 7 x 8 (joints x directions), got 7 x 9");
  EXPECT_EQ(message([&] { inverse_dynamics_tangent(model, x, x, x, D, D, TangentN::Zero(7, 1), out); }),
            "inverse_dynamics_tangent: dA: expected 7 x 8 (joints x directions), got 7 x 1");
  EXPECT_EQ(message([&] { forward_dynamics_tangent(model, ws, x, x, VecN::Zero(8), D, D, D, out); }),
            "forward_dynamics_tangent: qdd: expected 7 joint values, got 8");
  EXPECT_EQ(message([&] { forward_dynamics_tangent(model, ws, x, x, x, D, D, TangentN::Zero(7, 7), out); }),
            "forward_dynamics_tangent: dU: expected 7 x 8 (joints x directions), got 7 x 7");
}

}  // namespace
}  // namespace smctune
