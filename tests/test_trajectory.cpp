// Reference trajectories: the Cartesian paths (circle, square, noise), the joint-space filter against
// its analytic step and ramp responses, the consistency of q_d, dq_d, qdd_d (finite differences),
// the IK/FK round trip along the path, and every rejection with its message.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "error_of.hpp"
#include "smctune/experiment.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/fields.hpp"
#include "smctune/trajectory.hpp"

using namespace smctune;
using nlohmann::json;

namespace {


Vec6 paper_q0() {
  Vec6 q;
  q << 0, 11 * kPi / 18, 5 * kPi / 6, -kPi / 2, kPi / 2, 0;
  return q;
}

ReferenceSpec paper_spec() {
  ReferenceSpec s;
  s.q_start = paper_q0();
  return s;
}


bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string fmt(double x) {  // as make_reference prints times
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

const std::regex kNamesATime("at t = [0-9.]+ s");

/// 4th-order central difference of component i of `v` at sample k.
template <class V>
double central_diff(const V& v, std::size_t k, int i, double h) {
  return (-v[k + 2][i] + 8 * v[k + 1][i] - 8 * v[k - 1][i] + v[k - 2][i]) / (12 * h);
}

void expect_same_spec(const ReferenceSpec& a, const ReferenceSpec& b) {
  EXPECT_EQ(a.path.shape, b.path.shape);
  EXPECT_EQ(a.path.centre_from_start, b.path.centre_from_start);
  EXPECT_EQ(a.path.centre_offset, b.path.centre_offset);
  EXPECT_EQ(a.path.centre, b.path.centre);
  EXPECT_EQ(a.path.radius, b.path.radius);
  EXPECT_EQ(a.path.side, b.path.side);
  EXPECT_EQ(a.path.period, b.path.period);
  EXPECT_EQ(a.path.start_angle, b.path.start_angle);
  EXPECT_EQ(a.path.direction, b.path.direction);
  EXPECT_EQ(a.path.orientation_from_start, b.path.orientation_from_start);
  EXPECT_EQ(a.path.orientation, b.path.orientation);
  EXPECT_EQ(a.path.noise_amplitude, b.path.noise_amplitude);
  EXPECT_EQ(a.path.noise_period, b.path.noise_period);
  EXPECT_EQ(a.path.noise_seed, b.path.noise_seed);
  EXPECT_EQ(a.path.scale_with_reach, b.path.scale_with_reach);
  EXPECT_EQ(a.filter.cutoff_hz, b.filter.cutoff_hz);
  EXPECT_EQ(a.filter.order, b.filter.order);
  EXPECT_EQ(a.q_start, b.q_start);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.min_shoulder_distance, b.min_shoulder_distance);
  EXPECT_EQ(a.min_sin_elbow, b.min_sin_elbow);
  EXPECT_EQ(a.min_sin_wrist, b.min_sin_wrist);
}

class Trajectory : public ::testing::Test {
 protected:
  RobotModel model{resolve_robot_params("paper")};
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Paths

TEST(PathPoint, CirclePointsLieAtTheRadiusFromTheCentreAtFixedY) {
  PathSpec p;
  p.radius = 0.13;
  p.period = 7;
  p.start_angle = 0.4;
  const Vec3 c(0.3, -0.12, 0.25);
  for (int k = 0; k <= 1000; ++k) {
    const double t = 0.0137 * k;
    const Vec3 x = path_point(p, c, t, 0.0);
    EXPECT_NEAR((x - c).norm(), 0.13, 1e-14) << "t = " << t;
    EXPECT_EQ(x.y(), c.y());
    // the angle advances at 2 pi / period from start_angle
    const double th = std::atan2(x.z() - c.z(), x.x() - c.x());
    EXPECT_NEAR(std::remainder(th - (0.4 + 2 * kPi * t / 7), 2 * kPi), 0, 1e-12);
  }
  // a noise offset adds to the radius
  EXPECT_NEAR((path_point(p, c, 1.0, 0.015) - c).norm(), 0.145, 1e-14);
}

TEST(PathPoint, DirectionPlusOneTurnsFromXTowardsZ) {
  const Vec3 c(0.3, -0.1, 0.2);
  for (PathShape shape : {PathShape::circle, PathShape::square}) {
    PathSpec p;
    p.shape = shape;
    p.start_angle = 0;  // starts at +x of the centre; +1 moves towards +z, -1 towards -z
    EXPECT_GT(path_point(p, c, 0.1, 0).z(), c.z()) << to_string(shape);
    p.direction = -1;
    EXPECT_LT(path_point(p, c, 0.1, 0).z(), c.z()) << to_string(shape);
    // default start angle pi: the point centre - (half size, 0, 0)
    p.start_angle = kPi;
    const double half = shape == PathShape::circle ? p.radius : p.side / 2;
    EXPECT_LT((path_point(p, c, 0, 0) - (c - Vec3(half, 0, 0))).norm(), 1e-15);
  }
}

TEST(PathPoint, SquarePointsLieOnTheBoundaryAndCoverThePerimeterAtConstantSpeed) {
  PathSpec p;
  p.shape = PathShape::square;
  p.side = 0.2;
  p.period = 8;
  p.start_angle = 2.0;  // on the top edge, away from the corners
  const Vec3 c(0.3, -0.12, 0.25);
  const double h = 0.1, step = 1e-3, speed = 4 * p.side / p.period;
  const int n = 8000;  // one period
  int per_edge[4] = {0, 0, 0, 0};
  int short_steps = 0;
  Vec3 prev = path_point(p, c, 0, 0);
  // the start point is where the ray at start_angle meets the boundary
  EXPECT_NEAR(std::atan2(prev.z() - c.z(), prev.x() - c.x()), 2.0, 1e-14);
  double length = 0;
  for (int k = 1; k <= n; ++k) {
    const Vec3 x = path_point(p, c, k * step, 0);
    const double dx = x.x() - c.x(), dz = x.z() - c.z();
    EXPECT_EQ(x.y(), c.y());
    EXPECT_NEAR(std::max(std::abs(dx), std::abs(dz)), h, 1e-14) << "k = " << k;
    if (std::abs(dx - h) < 1e-12) ++per_edge[0];
    if (std::abs(dz - h) < 1e-12) ++per_edge[1];
    if (std::abs(dx + h) < 1e-12) ++per_edge[2];
    if (std::abs(dz + h) < 1e-12) ++per_edge[3];
    const double d = (x - prev).norm();
    length += d;
    if (std::abs(d - speed * step) > 1e-12) {
      ++short_steps;  // only a step that turns a corner is shorter than speed * step
      EXPECT_LT(d, speed * step);
      EXPECT_GT(d, speed * step / std::sqrt(2.0) - 1e-12);
    }
    prev = x;
  }
  EXPECT_LE(short_steps, 4);
  EXPECT_NEAR(length, 4 * p.side, 4 * speed * step);
  for (int e = 0; e < 4; ++e) EXPECT_NEAR(per_edge[e], n / 4, 2) << "edge " << e;
  EXPECT_LT((path_point(p, c, p.period, 0) - path_point(p, c, 0, 0)).norm(), 1e-14);
}

TEST(PathPoint, SquareNoiseMovesThePointAlongTheOutwardNormal) {
  PathSpec p;
  p.shape = PathShape::square;
  const Vec3 c(0.3, -0.1, 0.2);
  for (int k = 0; k < 100; ++k) {
    const double t = 0.1 * k + 0.013;
    const Vec3 a = path_point(p, c, t, 0), b = path_point(p, c, t, 0.017);
    const Vec3 d = b - a;
    EXPECT_NEAR(d.norm(), 0.017, 1e-14);
    // outward: the offset points away from the centre along x or z alone
    EXPECT_GT(d.dot(a - c), 0);
    EXPECT_NEAR(std::min(std::abs(d.x()), std::abs(d.z())), 0, 1e-15);
  }
}

// ---------------------------------------------------------------------------------------------
// Filter

TEST(Filter, DcGainIsOne) {
  for (int order = 2; order <= 6; ++order) {
    const FilterSpec f{2.0, order};
    // at rest at the input: stays there
    const FilteredSignal held = filter_signal(f, 1e-3, std::vector<double>(1000, 0.7), 0.7);
    for (std::size_t k = 0; k < held.y.size(); ++k) {
      EXPECT_NEAR(held.y[k], 0.7, 1e-14);
      EXPECT_NEAR(held.dy[k], 0, 1e-12);
      EXPECT_NEAR(held.ddy[k], 0, 1e-10);
    }
    // from zero: settles at the input
    const FilteredSignal step = filter_signal(f, 1e-3, std::vector<double>(20001, 0.7), 0);
    EXPECT_NEAR(step.y.back(), 0.7, 1e-12) << "order " << order;
  }
}

TEST(Filter, StepResponseMatchesTheCriticallyDampedAnalyticResponse) {
  // y = 1 - e^{-wt} sum_{m<n} (wt)^m / m!, y' = w (wt)^{n-1} / (n-1)! e^{-wt},
  // y'' = w^2 e^{-wt} [(wt)^{n-2} / (n-2)! - (wt)^{n-1} / (n-1)!]
  const double dt = 1e-3, fc = 3.0, w = 2 * kPi * fc;
  for (int order : {2, 3, 4, 6}) {
    const FilteredSignal r = filter_signal({fc, order}, dt, std::vector<double>(2001, 1.0), 0.0);
    double fact_n1 = 1;  // (n-1)!
    for (int m = 2; m < order; ++m) fact_n1 *= m;
    for (std::size_t k = 0; k < r.y.size(); ++k) {
      const double x = w * dt * static_cast<double>(k), e = std::exp(-x);
      double sum = 0, term = 1;
      for (int m = 0; m < order; ++m) {
        sum += term;
        term *= x / (m + 1);
      }
      const double y = 1 - e * sum;
      const double dy = w * std::pow(x, order - 1) / fact_n1 * e;
      const double ddy = w * w * e *
                         (std::pow(x, order - 2) * (order - 1) / fact_n1 - std::pow(x, order - 1) / fact_n1);
      ASSERT_NEAR(r.y[k], y, 1e-9) << "order " << order << " k " << k;
      ASSERT_NEAR(r.dy[k], dy, 1e-8) << "order " << order << " k " << k;
      ASSERT_NEAR(r.ddy[k], ddy, 1e-6) << "order " << order << " k " << k;
    }
  }
  // the two responses the brief names explicitly, at 1e-6
  const FilteredSignal r2 = filter_signal({fc, 2}, dt, std::vector<double>(1001, 1.0), 0.0);
  const FilteredSignal r3 = filter_signal({fc, 3}, dt, std::vector<double>(1001, 1.0), 0.0);
  for (std::size_t k = 0; k < r2.y.size(); ++k) {
    const double x = w * dt * static_cast<double>(k);
    EXPECT_NEAR(r2.y[k], 1 - (1 + x) * std::exp(-x), 1e-6);
    EXPECT_NEAR(r3.y[k], 1 - (1 + x + x * x / 2) * std::exp(-x), 1e-6);
  }
}

TEST(Filter, RampIsFollowedWithTheLagOfOrderOverOmega) {
  // The input is linearly interpolated between samples, so a sampled ramp is a true ramp and the
  // output settles at exactly t - n / w (a zero-order hold would add dt / 2 of lag).
  const double dt = 1e-2, fc = 2.0, w = 2 * kPi * fc;
  std::vector<double> u(1001);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] = dt * static_cast<double>(k);
  for (int order = 2; order <= 6; ++order) {
    const FilteredSignal r = filter_signal({fc, order}, dt, u, 0.0);
    EXPECT_NEAR(r.y.back(), u.back() - order / w, 1e-10) << "order " << order;
    EXPECT_NEAR(r.dy.back(), 1, 1e-10);
    EXPECT_NEAR(r.ddy.back(), 0, 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
// The reference

TEST_F(Trajectory, PaperCircleIsAcceptedAndStaysOnOneIkBranch) {
  const ReferenceSpec s = paper_spec();
  const Reference r = make_reference(model, s, "test");
  ASSERT_EQ(r.size(), 10001u);
  EXPECT_DOUBLE_EQ(r.t.back(), 10.0);
  // the path starts at the initial tool point, so the first IK solution is q_start itself
  EXPECT_LT((r.q_ik[0] - s.q_start).norm(), 1e-6);
  EXPECT_EQ(r.q[0], r.q_ik[0]);
  EXPECT_EQ(r.dq[0], Vec6::Zero());
  const auto& L = model.params().links;
  auto shoulder_side = [&](const Vec6& q) {  // signed x1-component of the wrist point
    return L[1].a * std::cos(q[1]) + L[2].a * std::cos(q[1] + q[2]) +
           L[4].d * std::sin(q[1] + q[2] + q[3]);
  };
  const double s3 = std::sin(r.q_ik[0][2]), s5 = std::sin(r.q_ik[0][4]);
  const double sh = shoulder_side(r.q_ik[0]);
  double max_step = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    ASSERT_TRUE(r.q[k].allFinite() && r.dq[k].allFinite() && r.qdd[k].allFinite());
    EXPECT_GT(std::sin(r.q_ik[k][2]) * s3, 0) << "elbow branch changes at k = " << k;
    EXPECT_GT(std::sin(r.q_ik[k][4]) * s5, 0) << "wrist branch changes at k = " << k;
    EXPECT_GT(shoulder_side(r.q_ik[k]) * sh, 0) << "shoulder branch changes at k = " << k;
    if (k > 0) max_step = std::max(max_step, (r.q_ik[k] - r.q_ik[k - 1]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_step, 1e-3);  // continuous: about 0.3 rad/s * 1 ms
  // The filtered tool point follows the path delayed by the filter's lag n / w (0.16 s, about
  // 1 cm along a 0.1 Hz circle); after the start transient it is the delayed path to 1 mm.
  const double w = 2 * kPi * s.filter.cutoff_hz;
  const std::size_t lag = static_cast<std::size_t>(std::lround(s.filter.order / w / s.dt));
  double dev = 0, dev_delayed = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    dev = std::max(dev, (r.p_d[k] - r.p_path[k]).norm());
    if (k >= 1000) dev_delayed = std::max(dev_delayed, (r.p_d[k] - r.p_path[k - lag]).norm());
  }
  EXPECT_LT(dev, 0.015);
  EXPECT_GT(dev, 0.005);
  EXPECT_LT(dev_delayed, 1e-3);
}

TEST_F(Trajectory, FilteredCircleRunsSlightlyInsideTheCommandedRadius) {
  // docs/SIMULATION.md: besides the lag, the joint-space filter pulls the tool point up to about
  // 0.25 mm inside r = 0.10 m once the start transient is over (t > 1 s)
  const ReferenceSpec s = paper_spec();
  const Reference r = make_reference(model, s, "test");
  const Vec3 c = tool_pose(model, s.q_start).translation() + s.path.centre_offset;
  double inside_max = 0, outside_max = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] <= 1.0) continue;
    const Vec3 d = r.p_d[k] - c;
    const double shrink = s.path.radius - std::hypot(d.x(), d.z());
    inside_max = std::max(inside_max, shrink);
    outside_max = std::max(outside_max, -shrink);
  }
  EXPECT_GT(inside_max, 0.20e-3);
  EXPECT_LT(inside_max, 0.30e-3);
  EXPECT_EQ(outside_max, 0.0);  // never outside
}

TEST_F(Trajectory, PaperSquareUniformAndNonUniformIsAccepted) {
  ReferenceSpec s = paper_spec();
  s.path.shape = PathShape::square;
  EXPECT_EQ(make_reference(model, s, "test").size(), 10001u);
  s.path.noise_amplitude = 0.02;
  EXPECT_EQ(make_reference(model, s, "test").size(), 10001u);
}

TEST_F(Trajectory, IkOfThePathReproducesThePathAndTheOrientation) {
  for (PathShape shape : {PathShape::circle, PathShape::square}) {
    ReferenceSpec s = paper_spec();
    s.path.shape = shape;
    s.path.noise_amplitude = 0.01;
    const Reference r = make_reference(model, s, "test");
    const Mat3 R0 = tool_pose(model, s.q_start).linear();
    EXPECT_LT((r.orientation - R0).norm(), 1e-15);
    for (std::size_t k = 0; k < r.size(); ++k) {
      const Pose T = tool_pose(model, r.q_ik[k]);
      ASSERT_LT((T.translation() - r.p_path[k]).norm(), 1e-9) << to_string(shape) << " k " << k;
      ASSERT_LT((T.linear() - r.orientation).norm(), 1e-9) << to_string(shape) << " k " << k;
      ASSERT_LT((tool_pose(model, r.q[k]).translation() - r.p_d[k]).norm(), 1e-15);
    }
  }
}

TEST_F(Trajectory, VelocityAndAccelerationAreTheDerivativesOfTheReference) {
  for (int order : {2, 3, 5}) {
    ReferenceSpec s = paper_spec();
    s.filter.order = order;
    s.duration = 4;
    const Reference r = make_reference(model, s, "test");
    double err_dq = 0, err_qdd = 0;
    for (std::size_t k = 2; k + 2 < r.size(); ++k)
      for (int i = 0; i < kDof; ++i) {
        err_dq = std::max(err_dq, std::abs(central_diff(r.q, k, i, s.dt) - r.dq[k][i]));
        err_qdd = std::max(err_qdd, std::abs(central_diff(r.dq, k, i, s.dt) - r.qdd[k][i]));
      }
    EXPECT_LT(err_dq, 1e-6) << "order " << order;
    // order 2: qdd is continuous but has kinks at the samples (it follows the piecewise linear
    // input directly), which limits the difference quotient of dq to about w^2 u'' dt^2 / 12
    EXPECT_LT(err_qdd, order == 2 ? 2e-5 : 1e-6) << "order " << order;
  }
}

TEST_F(Trajectory, NoiseIsSeededBoundedAndPiecewiseLinear) {
  ReferenceSpec s = paper_spec();
  s.path.noise_amplitude = 0.02;
  s.path.noise_seed = 42;
  const Reference a = make_reference(model, s, "test");
  const Reference b = make_reference(model, s, "test");
  const Vec3 c = tool_pose(model, s.q_start).translation() + s.path.centre_offset;
  std::vector<double> offset(a.size());
  double lo = 1, hi = -1;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.q[k], b.q[k]);  // same seed: bit-identical
    ASSERT_EQ(a.p_path[k], b.p_path[k]);
    const Vec3 d = a.p_path[k] - c;
    EXPECT_EQ(d.y(), 0);
    offset[k] = std::hypot(d.x(), d.z()) - s.path.radius;
    lo = std::min(lo, offset[k]);
    hi = std::max(hi, offset[k]);
  }
  EXPECT_GE(lo, -1e-12);
  EXPECT_LE(hi, 0.02 + 1e-12);
  EXPECT_GT(hi - lo, 0.015);  // 200 knots of U(0, 0.02) span most of the range
  // linear between knots (every 50 samples): the second difference vanishes except at knots
  int kinks = 0;
  for (std::size_t k = 1; k + 1 < offset.size(); ++k)
    if (std::abs(offset[k + 1] - 2 * offset[k] + offset[k - 1]) > 1e-12) ++kinks;
  EXPECT_LE(kinks, 201);
  EXPECT_GT(kinks, 150);

  s.path.noise_seed = 43;
  const Reference other = make_reference(model, s, "test");
  double diff = 0;
  for (std::size_t k = 0; k < a.size(); ++k) diff = std::max(diff, (other.p_path[k] - a.p_path[k]).norm());
  EXPECT_GT(diff, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Rejections of the path

TEST_F(Trajectory, HugeRadiusLeavesTheWorkspaceAndNamesTheTime) {
  ReferenceSpec s = paper_spec();
  s.path.radius = 2.0;
  s.path.centre_offset = Vec3(2.0, 0, 0);
  const std::string msg = error_of([&] { make_reference(model, s, "exp.json"); });
  EXPECT_TRUE(contains(msg, "exp.json: reference: the path leaves the workspace at t = ")) << msg;
  EXPECT_TRUE(std::regex_search(msg, kNamesATime)) << msg;
  EXPECT_TRUE(contains(msg, "(p = [")) << msg;
}

TEST_F(Trajectory, PathThroughTheWristSingularityIsRejected) {
  // Arm turned out of the x-z plane with q5 near zero: along the circle q5 sweeps through zero.
  ReferenceSpec s = paper_spec();
  s.q_start[0] = 0.6;
  s.q_start[4] = -0.1;
  const std::string msg = error_of([&] { make_reference(model, s, "exp.json"); });
  EXPECT_TRUE(contains(msg, "exp.json: reference: ")) << msg;
  EXPECT_TRUE(contains(msg, "wrist singularity (joint 5")) << msg;
  EXPECT_TRUE(std::regex_search(msg, kNamesATime)) << msg;
  // the rejection is real: with the check off, |sin q5| does come close to zero
  s.min_sin_wrist = 0;
  double min_sin = 1;
  try {
    const Reference r = make_reference(model, s, "exp.json");
    for (std::size_t k = 0; k < r.q_ik.size(); ++k) min_sin = std::min(min_sin, std::abs(std::sin(r.q_ik[k][4])));
  } catch (const InputError&) {
    min_sin = 0;  // stopped at the singularity itself (q6 undetermined) or beyond: also fine
  }
  EXPECT_LT(min_sin, 0.02);
}

TEST_F(Trajectory, WristThresholdAboveTheStartValueTriggersAtTheStart) {
  ReferenceSpec s = paper_spec();
  s.q_start[4] = kPi / 2 - 0.1;  // |sin q5| = 0.995 at the start
  s.min_sin_wrist = 0.999;
  const std::string msg = error_of([&] { make_reference(model, s, "x"); });
  EXPECT_TRUE(contains(msg, "wrist singularity (joint 5") && contains(msg, "at t = 0 s")) << msg;
}

TEST_F(Trajectory, PathThroughTheShoulderSingularityIsRejected) {
  ReferenceSpec s = paper_spec();
  s.path.radius = 0.5;  // the wrist point passes over the base axis
  const std::string msg = error_of([&] { make_reference(model, s, "exp.json"); });
  EXPECT_TRUE(contains(msg, "shoulder singularity")) << msg;
  EXPECT_TRUE(std::regex_search(msg, kNamesATime)) << msg;
}

TEST_F(Trajectory, JointPositionLimitIsRejectedNamingTheJointOneBasedAndTheTime) {
  const ReferenceSpec s = paper_spec();
  const Reference free = make_reference(model, s, "test");
  // joint 2 (index 1) moves between about 1.67 and 2.34 rad on the default circle
  RobotParams p = resolve_robot_params("paper");
  p.position_max[1] = 2.2;
  const RobotModel tight(p);
  std::size_t first = 0;
  while (free.q[first][1] <= 2.2) ++first;
  const std::string msg = error_of([&] { make_reference(tight, s, "exp.json"); });
  EXPECT_TRUE(contains(msg, "exp.json: reference: joint 2 leaves its position range at t = " +
                                fmt(free.t[first]) + " s"))
      << msg;
  EXPECT_TRUE(contains(msg, "range [-3.14159, 2.2]")) << msg;
}

TEST_F(Trajectory, JointVelocityLimitIsRejected) {
  ReferenceSpec s = paper_spec();
  s.path.period = 0.5;
  s.filter.cutoff_hz = 10;
  s.duration = 2;
  const std::string msg = error_of([&] { make_reference(model, s, "exp.json"); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("joint [1-6] exceeds its velocity limit at t = "
                                                "[0-9.]+ s \\(dq = -?[0-9.]+ rad/s, limit 3.14159")))
      << msg;
}

// ---------------------------------------------------------------------------------------------
// The spec and its JSON form

TEST(ReferenceSpec, DefaultsAreValid) { EXPECT_NO_THROW(ReferenceSpec().validate(Where("x", "reference"))); }

TEST(ReferenceSpec, BadValuesAreRejectedNamingTheField) {
  auto check = [](const std::function<void(ReferenceSpec&)>& edit, const std::string& field) {
    ReferenceSpec s;
    edit(s);
    const std::string msg = error_of([&] { s.validate(Where("exp.json", "reference")); });
    EXPECT_TRUE(contains(msg, "exp.json: " + field + ": ")) << field << ": " << msg;
  };
  check([](ReferenceSpec& s) { s.path.radius = 0; }, "reference.path.radius");
  check([](ReferenceSpec& s) { s.path.radius = -0.1; }, "reference.path.radius");
  check([](ReferenceSpec& s) { s.path.side = 0; }, "reference.path.side");
  check([](ReferenceSpec& s) { s.path.period = std::nan(""); }, "reference.path.period");
  check([](ReferenceSpec& s) { s.path.direction = 0; }, "reference.path.direction");
  check([](ReferenceSpec& s) { s.path.orientation(0, 0) = 1.1; }, "reference.path.orientation");
  check([](ReferenceSpec& s) { s.path.orientation = -Mat3::Identity(); }, "reference.path.orientation");
  check([](ReferenceSpec& s) { s.path.noise_amplitude = -0.01; }, "reference.path.noise.amplitude");
  check([](ReferenceSpec& s) { s.path.noise_period = 0; }, "reference.path.noise.period");
  check([](ReferenceSpec& s) { s.filter.order = 7; }, "reference.filter.order");
  check([](ReferenceSpec& s) { s.filter.order = 1; }, "reference.filter.order");
  check([](ReferenceSpec& s) { s.filter.cutoff_hz = 0; }, "reference.filter.cutoff_hz");
  check([](ReferenceSpec& s) { s.duration = 0; }, "reference.duration");
  check([](ReferenceSpec& s) { s.dt = -1e-3; }, "reference.dt");
  check([](ReferenceSpec& s) { s.dt = 20; }, "reference.dt");
  check([](ReferenceSpec& s) { s.dt = 1e-12; }, "reference.dt");  // too many samples
  check([](ReferenceSpec& s) { s.q_start[3] = INFINITY; }, "reference.q_start[3]");
  check([](ReferenceSpec& s) { s.min_sin_wrist = -1; }, "reference.singularity.min_sin_wrist");
  // the message shows the value
  ReferenceSpec s;
  s.filter.order = 7;
  EXPECT_TRUE(contains(error_of([&] { s.validate(Where("x", "reference")); }), "(got 7)"));
}

TEST(ReferenceSpec, JsonRejectsUnknownKeysAndShapes) {
  auto msg_of = [](const std::string& text) {
    return error_of([&] { read_config(json::parse(text), Where("exp.json", "reference"), ReferenceSpec{}); });
  };
  std::string m = msg_of(R"({"duraton": 5})");
  EXPECT_TRUE(contains(m, "exp.json: reference.duraton: unknown key")) << m;
  m = msg_of(R"({"path": {"radius": 0.1, "raduis": 0.2}})");
  EXPECT_TRUE(contains(m, "reference.path.raduis: unknown key")) << m;
  m = msg_of(R"({"path": {"noise": {"seeds": 3}}})");
  EXPECT_TRUE(contains(m, "reference.path.noise.seeds: unknown key")) << m;
  m = msg_of(R"({"singularity": {"min_sin_knee": 0.1}})");
  EXPECT_TRUE(contains(m, "reference.singularity.min_sin_knee: unknown key")) << m;
  m = msg_of(R"({"path": {"shape": "triangle"}})");
  EXPECT_TRUE(contains(m, "reference.path.shape: must be \"circle\" or \"square\"")) << m;
  EXPECT_TRUE(contains(m, "\"triangle\"")) << m;
  m = msg_of(R"({"path": {"radius": -1}})");
  EXPECT_TRUE(contains(m, "reference.path.radius: must be in (0, 100]")) << m;
  m = msg_of(R"({"filter": {"order": 7}})");
  EXPECT_TRUE(contains(m, "reference.filter.order: must be an integer in 2..6")) << m;
  m = msg_of(R"({"path": {"direction": 2}})");
  EXPECT_TRUE(contains(m, "reference.path.direction")) << m;
  m = msg_of(R"({"path": {"noise": {"seed": -3}}})");
  EXPECT_TRUE(contains(m, "reference.path.noise.seed")) << m;
  m = msg_of(R"({"q_start": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13]})");
  EXPECT_TRUE(contains(m, "reference.q_start: must be an array of at most 12 numbers")) << m;
  // the spec holds any arm's joints; the experiment checks them against its arm
  m = error_of([] {
    experiment_from_json(json::parse(R"({"name": "x", "reference": {"q_start": [1, 2, 3]}})"), Where("exp.json"));
  });
  EXPECT_TRUE(contains(m, "exp.json: reference.q_start: must have 6 values, one per joint of the arm")) << m;
}

TEST(ReferenceSpec, JsonKeepsTheBaseForMissingKeys) {
  ReferenceSpec base = paper_spec();
  base.path.radius = 0.07;
  const ReferenceSpec s = read_config(
      json::parse(R"({"path": {"shape": "square", "noise": {"amplitude": 0.02}}, "dt": 0.002})"),
      Where("exp.json", "reference"), base);
  EXPECT_EQ(s.path.shape, PathShape::square);
  EXPECT_EQ(s.path.noise_amplitude, 0.02);
  EXPECT_EQ(s.dt, 0.002);
  EXPECT_EQ(s.path.radius, 0.07);
  EXPECT_EQ(s.q_start, base.q_start);
  EXPECT_EQ(s.path.noise_period, base.path.noise_period);
}

TEST(ReferenceSpec, JsonRoundTripIsExact) {
  ReferenceSpec s;
  s.path.shape = PathShape::square;
  s.path.centre_from_start = false;
  s.path.centre_offset = Vec3(0.01, -0.02, 0.03);
  s.path.centre = Vec3(0.3, -0.1, 0.2 / 3);
  s.path.radius = 0.123;
  s.path.side = 0.17;
  s.path.period = 7.5;
  s.path.start_angle = 1.0 / 3;
  s.path.direction = -1;
  s.path.orientation_from_start = false;
  s.path.orientation = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  s.path.noise_amplitude = 0.015;
  s.path.noise_period = 0.07;
  s.path.noise_seed = 0xFEDCBA9876543210ULL;  // above 2^63
  s.path.scale_with_reach = true;
  s.filter = {4.5, 5};
  s.q_start = paper_q0();
  s.duration = 3.3;
  s.dt = 2e-3;
  s.min_shoulder_distance = 0.02;
  s.min_sin_elbow = 0.03;
  s.min_sin_wrist = 0.04;
  const json j = to_json_fields(s);
  const auto read = [](const json& doc, const char* file) { return read_config(doc, Where(file, "reference"), ReferenceSpec{}); };
  expect_same_spec(read(j, "mem"), s);
  expect_same_spec(read(json::parse(j.dump()), "text"), s);
  expect_same_spec(read(to_json_fields(ReferenceSpec{}), "mem"), ReferenceSpec{});
  EXPECT_EQ(to_json_fields(read(j, "mem")), j);
}

// ---------------------------------------------------------------------------------------------
// Paths fitted to the arm: scale_with_reach

TEST(ScaleWithReach, ReachScaleIsTheArmsReachOverTheUr5s) {
  const auto k = [](const char* set) { return reach_scale(RobotModel(resolve_robot_params(set))); };
  EXPECT_EQ(k("paper"), 1.0);
  EXPECT_EQ(k("ur-official"), 1.0);
  EXPECT_DOUBLE_EQ(k("ur3"), (0.24365 + 0.21325) / (0.425 + 0.39225));
  EXPECT_DOUBLE_EQ(k("ur5e"), (0.425 + 0.3922) / (0.425 + 0.39225));
  EXPECT_DOUBLE_EQ(k("ur10"), (0.612 + 0.5723) / (0.425 + 0.39225));
  EXPECT_DOUBLE_EQ(k("ur10e"), (0.6127 + 0.57155) / (0.425 + 0.39225));
  EXPECT_NEAR(k("ur3"), 0.559, 1e-3);  // the figures in the header's comment
  EXPECT_NEAR(k("ur10"), 1.449, 1e-3);
}

TEST(ScaleWithReach, MultipliesTheFourLengthsAndNothingElse) {
  const RobotModel ur10(resolve_robot_params("ur10"));
  const double k = reach_scale(ur10);
  PathSpec p;
  p.centre_offset = Vec3(0.1, -0.02, 0.03);
  p.centre = Vec3(0.3, 0.2, 0.1);
  p.radius = 0.11;
  p.side = 0.17;
  p.noise_amplitude = 0.02;
  p.period = 7;
  p.start_angle = 1;
  p.direction = -1;
  p.noise_period = 0.04;
  p.noise_seed = 9;
  p.orientation_from_start = false;
  p.orientation = Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  p.scale_with_reach = true;
  const PathSpec s = scaled_path(p, ur10, Where("x", "reference.path"));
  EXPECT_EQ(s.centre_offset, Vec3(p.centre_offset * k));
  EXPECT_EQ(s.radius, p.radius * k);
  EXPECT_EQ(s.side, p.side * k);
  EXPECT_EQ(s.noise_amplitude, p.noise_amplitude * k);
  EXPECT_TRUE(s.scale_with_reach);
  // everything else as given
  PathSpec same = s;
  same.centre_offset = p.centre_offset;
  same.radius = p.radius;
  same.side = p.side;
  same.noise_amplitude = p.noise_amplitude;
  ReferenceSpec a, b;
  a.path = same;
  b.path = p;
  expect_same_spec(a, b);
  // without the flag the path is returned as it is
  p.scale_with_reach = false;
  a.path = scaled_path(p, ur10, Where("x", "reference.path"));
  b.path = p;
  expect_same_spec(a, b);
}

TEST(ScaleWithReach, TheReferenceIsThePathWithTheLengthsScaledByHand) {
  // make_reference with the flag follows, bit for bit, the path whose lengths were multiplied by
  // reach_scale in the file; the circle's radius about FK(q_start) + k centre_offset is k r.
  for (const char* set : {"ur3", "ur10"}) {
    SCOPED_TRACE(set);
    const RobotModel model(resolve_robot_params(set));
    const double k = reach_scale(model);
    ReferenceSpec flagged = paper_spec();
    flagged.duration = 2;
    flagged.path.noise_amplitude = 0.02;
    flagged.path.scale_with_reach = true;
    ReferenceSpec by_hand = flagged;
    by_hand.path.scale_with_reach = false;
    by_hand.path.centre_offset *= k;
    by_hand.path.radius *= k;
    by_hand.path.side *= k;
    by_hand.path.noise_amplitude *= k;
    const Reference rf = make_reference(model, flagged, "flagged");
    const Reference rh = make_reference(model, by_hand, "by hand");
    ASSERT_EQ(rf.size(), rh.size());
    for (std::size_t i = 0; i < rf.size(); ++i) {
      ASSERT_EQ(rf.p_path[i], rh.p_path[i]) << "sample " << i;
      ASSERT_EQ(rf.q[i], rh.q[i]) << "sample " << i;
    }
    // uniform: every point at k r from the scaled centre, the first at the initial tool point
    ReferenceSpec uniform = flagged;
    uniform.path.noise_amplitude = 0;
    const Reference ru = make_reference(model, uniform, "uniform");
    const Vec3 p0 = tool_pose(model, uniform.q_start).translation();
    const Vec3 centre = p0 + k * uniform.path.centre_offset;
    EXPECT_LT((ru.p_path[0] - p0).norm(), 1e-12);
    for (const Vec3& p : ru.p_path) EXPECT_NEAR((p - centre).norm(), k * uniform.path.radius, 1e-12);
  }
}

TEST(ScaleWithReach, IsReadFromJsonAndMustBeABoolean) {
  const ReferenceSpec s =
      read_config(json::parse(R"({"path": {"scale_with_reach": true}})"), Where("exp.json", "reference"), ReferenceSpec{});
  EXPECT_TRUE(s.path.scale_with_reach);
  EXPECT_FALSE(ReferenceSpec{}.path.scale_with_reach) << "off by default: existing files unchanged";
  const std::string m = error_of([] {
    read_config(json::parse(R"({"path": {"scale_with_reach": 1}})"), Where("exp.json", "reference"), ReferenceSpec{});
  });
  EXPECT_TRUE(contains(m, "exp.json: reference.path.scale_with_reach: must be true or false (got 1)")) << m;
}

TEST(ScaleWithReach, AnArmWithoutReachOrAScaledLengthOutOfRangeIsRejected) {
  RobotParams flat = resolve_robot_params("paper");
  flat.name = "flat";
  flat.links[1].a = 0;
  flat.links[2].a = 0;
  ReferenceSpec s = paper_spec();
  s.path.scale_with_reach = true;
  std::string m = error_of([&] { make_reference(RobotModel(flat), s, "exp.json"); });
  EXPECT_TRUE(contains(m, "exp.json: reference.path.scale_with_reach: needs an arm whose reach "
                          "|a2| + |a3| is > 0 (flat) (got 0)")) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  // radius 90 m is accepted as given, but not once multiplied by the UR10's 1.449
  s.path.radius = 90;
  m = error_of([&] { scaled_path(s.path, RobotModel(resolve_robot_params("ur10")), Where("exp.json", "reference.path")); });
  EXPECT_TRUE(contains(m, "exp.json: reference.path.scale_with_reach: scales radius by 1.44913 (ur10) "
                          "beyond 100 m (got 130.42")) << m;
}
