#include "smctune/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <nlohmann/json.hpp>

#include "smctune/arm.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/path_ik.hpp"

namespace smctune {
namespace {

using nlohmann::json;

constexpr int kMaxOrder = 6;
/// Upper bound on samples (and noise knots) so a mistyped dt cannot exhaust memory or time.
constexpr double kMaxSamples = 1e7;

// Small dynamic matrices with a fixed upper size: no heap allocation.
using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxOrder + 2, kMaxOrder + 2>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxOrder + 2, 1>;

std::string num(double x, const char* fmt = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

std::string vec3_str(const Vec3& p) {
  return "[" + num(p.x(), "%.4g") + ", " + num(p.y(), "%.4g") + ", " + num(p.z(), "%.4g") + "]";
}

/// Offsets U(0, amplitude) at knots t_j = j * period, linearly interpolated. Knots are drawn lazily
/// as time advances, so `at` must be called with non-decreasing t.
class PathNoise {
 public:
  explicit PathNoise(const PathSpec& path)
      : amplitude_(path.noise_amplitude), period_(path.noise_period), rng_(path.noise_seed) {
    if (amplitude_ > 0) {
      v0_ = amplitude_ * uniform01(rng_);
      v1_ = amplitude_ * uniform01(rng_);
    }
  }
  double at(double t) {
    if (!(amplitude_ > 0)) return 0.0;  // no draws at all for a uniform path
    while (static_cast<double>(j_ + 1) * period_ <= t) {
      ++j_;
      v0_ = v1_;
      v1_ = amplitude_ * uniform01(rng_);
    }
    const double s = std::clamp(t / period_ - static_cast<double>(j_), 0.0, 1.0);
    return v0_ + s * (v1_ - v0_);
  }

 private:
  double amplitude_, period_;
  std::mt19937_64 rng_;
  long long j_ = 0;  // t lies in [j_ period, (j_ + 1) period)
  double v0_ = 0, v1_ = 0;
};

/// exp(M) by scaling and squaring with a Taylor series (M is at most 8x8).
SmallMat expm(const SmallMat& M) {
  const double norm = M.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const SmallMat A = M * std::ldexp(1.0, -squarings);
  SmallMat E = SmallMat::Identity(M.rows(), M.cols());
  SmallMat term = E;
  for (int k = 1; k <= 24; ++k) {  // ||A|| <= 0.5: 0.5^25 / 25! is far below round-off
    term = (term * A) / static_cast<double>(k);
    E += term;
  }
  for (int i = 0; i < squarings; ++i) E = (E * E).eval();
  return E;
}

/// The filter (d/dt + w)^n y = w^n u in normalised derivative states x_j = y^(j) / w^j (which keeps
/// the state matrix w * (integer companion matrix) well scaled for any order), discretised exactly
/// for an input that is linear between samples:
///   x_{k+1} = Phi x_k + g0 u_k + g1 (u_{k+1} - u_k).
struct DiscreteFilter {
  int n = 0;
  double w = 0;
  SmallMat Phi;
  SmallVec g0, g1;

  DiscreteFilter(const FilterSpec& spec, double dt) : n(spec.order), w(2 * kPi * spec.cutoff_hz) {
    // Augmented system [x; v; s]: x' = A x + b v, v' = s / dt, s' = 0 with v(0) = u_k and
    // s = u_{k+1} - u_k, so v is the linearly interpolated input; exp of it over dt gives all three.
    SmallMat M = SmallMat::Zero(n + 2, n + 2);
    for (int j = 0; j + 1 < n; ++j) M(j, j + 1) = w;
    double binom = 1;  // C(n, j)
    for (int j = 0; j < n; ++j) {
      M(n - 1, j) = -w * binom;
      binom = binom * (n - j) / (j + 1);
    }
    M(n - 1, n) = w;
    M(n, n + 1) = 1 / dt;
    const SmallMat E = expm(M * dt);
    Phi = E.topLeftCorner(n, n);
    g0 = E.block(0, n, n, 1);
    g1 = E.block(0, n + 1, n, 1);
    // DC gain 1 exactly: a constant input at the state y = u must stay there (Phi e0 + g0 = e0),
    // so round-off in exp cannot make a held reference drift.
    g0 = -Phi.col(0);
    g0[0] += 1;
  }

  /// Runs `c` channels (c = C when C is fixed; C = Dynamic: up to kMaxJoints) of `count` samples
  /// each from rest at y0: sample k of channel j is entry k c + j of u, y, dy and ddy (flat and
  /// sample-major, as a JointSeries holds joint vectors).
  template <int C>
  void run(const double* u, int c, std::size_t count, const double* y0, double* y, double* dy, double* ddy) const {
    switch (n) {  // fixed-size state for each order: several times faster than dynamic sizes
      case 2: run_fixed<2, C>(u, c, count, y0, y, dy, ddy); break;
      case 3: run_fixed<3, C>(u, c, count, y0, y, dy, ddy); break;
      case 4: run_fixed<4, C>(u, c, count, y0, y, dy, ddy); break;
      case 5: run_fixed<5, C>(u, c, count, y0, y, dy, ddy); break;
      default: run_fixed<6, C>(u, c, count, y0, y, dy, ddy); break;
    }
  }

 private:
  template <int N, int C>
  void run_fixed(const double* u_data, int c, std::size_t count, const double* y0, double* y, double* dy,
                 double* ddy) const {
    constexpr int kMaxC = C == Eigen::Dynamic ? kMaxJoints : C;
    using V = Eigen::Matrix<double, C, 1, 0, kMaxC, 1>;
    const auto u = [&](std::size_t k) { return Eigen::Map<const V>(u_data + k * static_cast<std::size_t>(c), c); };
    const auto out = [&](double* v, std::size_t k) { return Eigen::Map<V>(v + k * static_cast<std::size_t>(c), c); };
    const Eigen::Matrix<double, N, N> A = Phi;
    const Eigen::Matrix<double, N, 1> b0 = g0, b1 = g1;
    using State = Eigen::Matrix<double, N, C, 0, N, kMaxC>;
    State X = State::Zero(N, c);  // row j: x_j per channel
    X.row(0) = Eigen::Map<const V>(y0, c).transpose();
    for (std::size_t k = 0; k < count; ++k) {
      out(y, k) = X.row(0).transpose();
      out(dy, k) = w * X.row(1).transpose();
      // order 2: y'' from the differential equation, y'' = w^2 (u - y) - 2 w y'
      if constexpr (N >= 3)
        out(ddy, k) = w * w * X.row(2).transpose();
      else
        out(ddy, k) = w * w * (u(k) - X.row(0).transpose() - 2 * X.row(1).transpose());
      if (k + 1 < count) X = A * X + b0 * u(k).transpose() + b1 * (u(k + 1) - u(k)).transpose();
    }
  }
};

std::size_t sample_count(double duration, double dt) {
  return static_cast<std::size_t>(std::llround(duration / dt)) + 1;
}

void check_positive(const Where& at, double v) {
  if (!std::isfinite(v)) at.fail("must be finite", v);
  if (!(v > 0)) at.fail("must be > 0", v);
}

/// Most waypoints of a joint-space reference: a mistyped file cannot exhaust memory.
constexpr std::size_t kMaxWaypoints = 100000;
constexpr double kMaxFrequencyHz = 1e4;

double joint_value(const VecN& v, int j) { return v.size() == 1 ? v[0] : v[j]; }

void check_values(const VecN& v, const Where& at, double lo, double hi) {
  for (Eigen::Index i = 0; i < v.size(); ++i) at[static_cast<std::size_t>(i)].check_range(v[i], lo, hi);
}

}  // namespace

void JointMotionSpec::validate(const Where& at) const {
  if (kind == JointMotionKind::waypoints) {
    const Where w = at / "waypoints";
    if (waypoints.empty()) w.fail("must list at least one waypoint", "[]");
    if (waypoints.size() > kMaxWaypoints)
      w.fail("must list at most " + std::to_string(kMaxWaypoints) + " waypoints", std::to_string(waypoints.size()));
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      const JointWaypoint& p = waypoints[i];
      (w[i] / "t").check_range(p.t, 0, kMaxDuration, true);
      if (i > 0 && !(p.t > waypoints[i - 1].t))
        (w[i] / "t").fail("must be later than waypoint " + std::to_string(i - 1) + "'s t = " + num(waypoints[i - 1].t), p.t);
      if (p.q.size() == 0) (w[i] / "q").fail("must have one value per joint", "[]");
      check_values(p.q, w[i] / "q", -kMaxJointAngle, kMaxJointAngle);
    }
  } else {
    check_values(amplitude, at / "amplitude", 0, kMaxJointAngle);
    check_values(frequency_hz, at / "frequency_hz", 0, kMaxFrequencyHz);
    check_values(phase, at / "phase", -kMaxJointAngle, kMaxJointAngle);
  }
}

void JointMotionSpec::check_joints(int joints, const Where& at) const {
  if (kind == JointMotionKind::waypoints) {
    for (std::size_t i = 0; i < waypoints.size(); ++i)
      if (waypoints[i].q.size() != joints)
        ((at / "waypoints")[i] / "q").fail("has " + std::to_string(waypoints[i].q.size()) + " values, the arm has " +
                                              std::to_string(joints) + " joints",
                                          format_values(waypoints[i].q));
  } else {
    for_joints(amplitude, joints, at / "amplitude");
    for_joints(frequency_hz, joints, at / "frequency_hz");
    for_joints(phase, joints, at / "phase");
  }
}

VecN JointMotionSpec::at(double t, const VecN& q_start) const {
  const int n = static_cast<int>(q_start.size());
  VecN q = q_start;
  if (kind == JointMotionKind::sinusoid) {
    for (int j = 0; j < n; ++j) {
      const double phi = joint_value(phase, j);
      q[j] += joint_value(amplitude, j) * (std::sin(2 * kPi * joint_value(frequency_hz, j) * t + phi) - std::sin(phi));
    }
    return q;
  }
  // the segment [t_a, t_b] holding t: from q_start at 0 to the first waypoint, then waypoint to waypoint
  const auto next = std::upper_bound(waypoints.begin(), waypoints.end(), t,
                                     [](double time, const JointWaypoint& p) { return time < p.t; });
  if (next == waypoints.end()) return waypoints.back().q;
  const double ta = next == waypoints.begin() ? 0.0 : std::prev(next)->t;
  const VecN& qa = next == waypoints.begin() ? q_start : std::prev(next)->q;
  const double s = (t - ta) / (next->t - ta);
  const double share = blend == WaypointBlend::linear ? s : s * s * s * (10 + s * (-15 + 6 * s));
  return qa + share * (next->q - qa);
}

void ReferenceSpec::validate(const Where& at) const {
  if (joint_space) joint_space->validate(at / "joint_space");
  const Where p = at / "path", f = at / "filter", g = at / "singularity";
  for (std::size_t k = 0; k < 3; ++k) {
    (p / "centre_offset")[k].check_range(path.centre_offset[static_cast<Eigen::Index>(k)], -kMaxLength, kMaxLength);
    (p / "centre")[k].check_range(path.centre[static_cast<Eigen::Index>(k)], -kMaxLength, kMaxLength);
  }
  (p / "radius").check_range(path.radius, 0, kMaxLength, true);
  (p / "side").check_range(path.side, 0, kMaxLength, true);
  check_positive(p / "period", path.period);
  if (!std::isfinite(path.start_angle)) (p / "start_angle").fail("must be finite", path.start_angle);
  if (path.direction != 1 && path.direction != -1) (p / "direction").fail("must be 1 or -1", std::to_string(path.direction));
  const Mat3& R = path.orientation;
  if (!R.allFinite()) (p / "orientation").fail("must be finite", format_matrix(R));
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9 || std::abs(R.determinant() - 1) > 1e-9)
    (p / "orientation").fail("must be a rotation matrix (orthonormal, det 1)", format_matrix(R));
  (p / "noise.amplitude").check_range(path.noise_amplitude, 0, kMaxLength);
  check_positive(p / "noise.period", path.noise_period);

  check_positive(f / "cutoff_hz", filter.cutoff_hz);
  if (filter.order < 2 || filter.order > kMaxOrder) (f / "order").fail("must be an integer in 2..6", std::to_string(filter.order));

  for (std::size_t i = 0; i < static_cast<std::size_t>(q_start.size()); ++i)
    (at / "q_start")[i].check_range(q_start[static_cast<Eigen::Index>(i)], -kMaxJointAngle, kMaxJointAngle);
  (at / "duration").check_range(duration, 0, kMaxDuration, true);
  check_positive(at / "dt", dt);
  if (dt > duration) (at / "dt").fail("must not exceed duration " + num(duration), dt);
  if (duration / dt > kMaxSamples) (at / "dt").fail("gives more than 1e7 samples over duration " + num(duration), dt);
  if (path.noise_amplitude > 0 && duration / path.noise_period > kMaxSamples)
    (p / "noise.period").fail("gives more than 1e7 noise knots over duration " + num(duration), path.noise_period);

  for (const auto& [name, v] : {std::pair{"min_shoulder_distance", min_shoulder_distance},
                                {"min_sin_elbow", min_sin_elbow}, {"min_sin_wrist", min_sin_wrist}}) {
    if (!std::isfinite(v)) (g / name).fail("must be finite", v);
    if (v < 0) (g / name).fail("must be >= 0", v);
  }
}

double reach_scale(const RobotModel& model) {
  const RobotParams& p = model.params();
  return (std::abs(p.links[1].a) + std::abs(p.links[2].a)) / kUr5Reach;
}

PathSpec scaled_path(const PathSpec& path, const RobotModel& model, const Where& at) {
  if (!path.scale_with_reach) return path;
  const Where flag = at / "scale_with_reach";
  const double k = reach_scale(model);
  if (!(k > 0))
    flag.fail("needs an arm whose reach |a2| + |a3| is > 0 (" + model.name() + ")", k * kUr5Reach);
  PathSpec s = path;
  s.centre_offset *= k;
  s.radius *= k;
  s.side *= k;
  s.noise_amplitude *= k;
  // the same bounds as ReferenceSpec::validate, reported against the flag that broke them
  const auto bound = [&](const std::string& what, double v) {
    if (!(std::abs(v) <= kMaxLength))
      flag.fail("scales " + what + " by " + num(k) + " (" + model.name() + ") beyond " + num(kMaxLength) + " m", v);
  };
  for (int i = 0; i < 3; ++i) bound("centre_offset[" + std::to_string(i) + "]", s.centre_offset[i]);
  bound("radius", s.radius);
  bound("side", s.side);
  bound("noise.amplitude", s.noise_amplitude);
  return s;
}

Vec3 path_point(const PathSpec& path, const Vec3& centre, double t, double noise_offset) {
  const double phase = static_cast<double>(path.direction) * t / path.period;  // loops travelled
  double dx = 0, dz = 0;
  if (path.shape == PathShape::circle) {
    const double th = path.start_angle + 2 * kPi * phase;
    const double r = path.radius + noise_offset;
    dx = r * std::cos(th);
    dz = r * std::sin(th);
  } else {
    // Arc length s along the boundary, counter-clockwise (x towards z) from the corner (h, -h):
    // right edge [0, a), top [a, 2a), left [2a, 3a), bottom [3a, 4a), a = side.
    const double a = path.side, h = a / 2, perimeter = 4 * a;
    const double c = std::cos(path.start_angle), sn = std::sin(path.start_angle);
    const double m = std::max(std::abs(c), std::abs(sn));
    const double u = h * c / m, v = h * sn / m;  // where the ray from the centre meets the boundary
    double s0;
    if (std::abs(c) >= std::abs(sn))
      s0 = c > 0 ? v + h : 2 * a + (h - v);
    else
      s0 = sn > 0 ? a + (h - u) : 3 * a + (u + h);
    double s = std::fmod(s0 + perimeter * phase, perimeter);
    if (s < 0) s += perimeter;
    if (s >= perimeter) s -= perimeter;
    const int edge = std::min(3, static_cast<int>(s / a));
    const double l = s - edge * a, o = noise_offset;  // o: along the edge's outward normal
    switch (edge) {
      case 0: dx = h + o; dz = -h + l; break;
      case 1: dx = h - l; dz = h + o; break;
      case 2: dx = -h - o; dz = h - l; break;
      default: dx = -h + l; dz = -h - o; break;
    }
  }
  return Vec3(centre.x() + dx, centre.y(), centre.z() + dz);
}

FilteredSignal filter_signal(const FilterSpec& filter, double dt, const std::vector<double>& u,
                             double y0) {
  if (filter.order < 2 || filter.order > kMaxOrder || !(filter.cutoff_hz > 0) || !(dt > 0))
    throw InputError("filter_signal: order must be in 2..6, cutoff_hz and dt > 0");
  const DiscreteFilter f(filter, dt);
  FilteredSignal out;
  out.y.resize(u.size());
  out.dy.resize(u.size());
  out.ddy.resize(u.size());
  f.run<1>(u.data(), 1, u.size(), &y0, out.y.data(), out.dy.data(), out.ddy.data());
  return out;
}

namespace {

/// The filtered reference at sample k within the joints' position range and velocity limit;
/// joints are named 1..n in messages (`where`: "<file>: <path>: ").
void check_limits(const VecN& position_min, const VecN& position_max, const VecN& velocity_limit, const Reference& ref,
                  std::size_t k, const std::string& where) {
  for (int i = 0; i < position_min.size(); ++i) {
    const double q = ref.q[k][i], dq = ref.dq[k][i];
    const std::string joint = "joint " + std::to_string(i + 1);
    if (q < position_min[i] || q > position_max[i])
      throw InputError(where + joint + " leaves its position range at t = " + num(ref.t[k]) + " s (q = " + num(q) +
                       " rad, range [" + num(position_min[i]) + ", " + num(position_max[i]) + "])");
    if (std::abs(dq) > velocity_limit[i])
      throw InputError(where + joint + " exceeds its velocity limit at t = " + num(ref.t[k]) + " s (dq = " + num(dq) +
                       " rad/s, limit " + num(velocity_limit[i]) + " rad/s)");
  }
}

/// The samples of a reference of `joints` joints, before the IK fills q_ik.
Reference sampled_reference(const ReferenceSpec& spec, int joints, const Mat3& orientation) {
  const std::size_t N = sample_count(spec.duration, spec.dt);
  Reference ref;
  ref.dt = spec.dt;
  ref.orientation = orientation;
  ref.t.resize(N);
  ref.p_path.resize(N);
  ref.q_ik = JointSeries(N, joints);
  ref.q = JointSeries(N, joints);
  ref.dq = JointSeries(N, joints);
  ref.qdd = JointSeries(N, joints);
  ref.p_d.resize(N);
  return ref;
}

/// A joint-space reference's signal into q_ik and its tool points into p_path, after the
/// waypoints are checked against the joints' position ranges.
template <class Tool>
void sample_joint_space(Reference& ref, const ReferenceSpec& spec, const VecN& position_min, const VecN& position_max,
                        const Where& at, Tool&& tool) {
  const JointMotionSpec& motion = *spec.joint_space;
  const int n = static_cast<int>(spec.q_start.size());
  motion.check_joints(n, at);
  for (std::size_t i = 0; i < motion.waypoints.size(); ++i)
    for (int j = 0; j < n; ++j)
      ((at / "waypoints")[i] / "q")[static_cast<std::size_t>(j)]
          .check_range(motion.waypoints[i].q[j], position_min[j], position_max[j]);
  for (std::size_t k = 0; k < ref.size(); ++k) {
    ref.t[k] = static_cast<double>(k) * spec.dt;
    ref.q_ik[k] = motion.at(ref.t[k], spec.q_start);
    ref.p_path[k] = tool(ref.q_ik[k]);
  }
}

/// Joint-space filter, each joint from rest at q_ik[0]; the input is linearly interpolated between
/// samples (smoother than a hold, and no half-sample delay) and the filter integrated exactly.
/// Then the limits at every sample, and the tool point tracked, p_d = tool(q).
template <int C, class Tool>
void filter_reference(Reference& ref, const ReferenceSpec& spec, const VecN& position_min, const VecN& position_max,
                      const VecN& velocity_limit, const std::string& where, Tool&& tool) {
  const DiscreteFilter filter(spec.filter, spec.dt);
  const std::size_t N = ref.size();
  filter.run<C>(ref.q_ik.data(), ref.q_ik.joints(), N, ref.q_ik.data(), ref.q.data(), ref.dq.data(), ref.qdd.data());
  for (std::size_t k = 0; k < N; ++k) {
    check_limits(position_min, position_max, velocity_limit, ref, k, where);
    ref.p_d[k] = tool(ref.q[k]);
  }
}

}  // namespace

Reference make_reference(const RobotModel& model, const ReferenceSpec& spec, const Where& at) {
  spec.validate(at / "reference");
  if (spec.q_start.size() != kDof)
    (at / "reference" / "q_start")
        .fail("must have " + std::to_string(kDof) + " values, one per joint of " + model.name(), format_values(spec.q_start));
  const std::string where = at.file() + ": " + (at / "reference").path() + ": ";
  const RobotParams& P = model.params();
  const auto tool = [&](const auto& q) { return Vec3(tool_pose(model, Vec6(q)).translation()); };
  const Vec6 q_start = spec.q_start;
  const Pose T0 = tool_pose(model, q_start);
  if (spec.joint_space) {
    Reference ref = sampled_reference(spec, kDof, T0.linear());
    sample_joint_space(ref, spec, P.position_min, P.position_max, at / "reference" / "joint_space", tool);
    filter_reference<kDof>(ref, spec, P.position_min, P.position_max, P.velocity_limit, where, tool);
    return ref;
  }
  const PathSpec path = scaled_path(spec.path, model, at / "reference" / "path");  // fitted to the arm
  const Vec3 centre = path.centre_from_start ? Vec3(T0.translation() + path.centre_offset)
                                             : path.centre;
  Reference ref = sampled_reference(spec, kDof, path.orientation_from_start ? Mat3(T0.linear()) : path.orientation);

  // Cartesian path -> IK, nearest branch to the previous sample (q_start for the first).
  PathNoise noise(path);
  Pose target = Pose::Identity();
  target.linear() = ref.orientation;
  Vec6 q_prev = q_start;
  IkOptions ik_options;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const double t = static_cast<double>(k) * spec.dt;
    ref.t[k] = t;
    const Vec3 p = path_point(path, centre, t, noise.at(t));
    ref.p_path[k] = p;
    target.translation() = p;
    ik_options.q6_hint = q_prev[5];  // q6 is free at a wrist singularity: keep it continuous
    const IkSolutions sol = inverse_kinematics(model, target, ik_options);
    Vec6 q;
    if (nearest_solution(sol, q_prev, q) < 0)
      throw InputError(where + "the path leaves the workspace at t = " + num(t) + " s (p = " +
                       vec3_str(p) + " m)");
    const SingularityMeasures m = singularity_measures(model, q);
    const auto when = [&] { return " at t = " + num(t) + " s (p = " + vec3_str(p) + " m)"; };
    if (m.wrist < spec.min_sin_wrist)
      throw InputError(where + "the path passes near the wrist singularity (joint 5, |sin q5| = " +
                       num(m.wrist, "%.3g") + " < min_sin_wrist " + num(spec.min_sin_wrist) + ")" +
                       when());
    if (m.elbow < spec.min_sin_elbow)
      throw InputError(where + "the path passes near the elbow singularity (joint 3, |sin q3| = " +
                       num(m.elbow, "%.3g") + " < min_sin_elbow " + num(spec.min_sin_elbow) + ")" +
                       when());
    if (m.shoulder < spec.min_shoulder_distance)
      throw InputError(where +
                       "the path passes near the shoulder singularity (wrist point " +
                       num(m.shoulder, "%.3g") + " m from the base axis < min_shoulder_distance " +
                       num(spec.min_shoulder_distance) + " m)" + when());
    ref.q_ik[k] = q;
    q_prev = q;
  }
  filter_reference<kDof>(ref, spec, P.position_min, P.position_max, P.velocity_limit, where, tool);
  return ref;
}

Reference make_reference(const ChainArmModel& model, const ReferenceSpec& spec, const Where& at) {
  spec.validate(at / "reference");
  const Where r = at / "reference";
  const int n = model.dof();
  if (spec.q_start.size() != n)
    (r / "q_start").fail("must have " + std::to_string(n) + " values, one per joint of " + model.name(),
                         format_values(spec.q_start));
  const std::string where = at.file() + ": " + r.path() + ": ";
  const ChainLimits& L = model.robot().limits;
  ChainWorkspace ws;
  const auto tool = [&](const auto& q) { return tool_position(model, ws, VecN(q)); };
  const Pose T0 = tool_pose(model.chain(), ws, spec.q_start);
  if (spec.joint_space) {
    Reference ref = sampled_reference(spec, n, T0.linear());
    sample_joint_space(ref, spec, L.position_min, L.position_max, r / "joint_space", tool);
    filter_reference<Eigen::Dynamic>(ref, spec, L.position_min, L.position_max, L.velocity, where, tool);
    return ref;
  }
  if (spec.path.scale_with_reach)
    (r / "path" / "scale_with_reach").fail("applies to UR parameter sets only (give a URDF arm's lengths as they are)", "true");
  if (!spec.path.orientation_from_start)
    (r / "path" / "orientation_from_start")
        .fail("must be true on a URDF arm: its numerical inverse kinematics holds the start orientation", "false");
  const PathSpec& path = spec.path;
  const Vec3 centre = path.centre_from_start ? Vec3(T0.translation() + path.centre_offset) : path.centre;
  Reference ref = sampled_reference(spec, n, T0.linear());
  PathNoise noise(path);
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const double t = static_cast<double>(k) * spec.dt;
    ref.t[k] = t;
    ref.p_path[k] = path_point(path, centre, t, noise.at(t));
  }
  // As on a UR arm, the joint speeds are checked after the filter: a path may itself jump (a noisy
  // path's first knot off the start, the noisy square's corners), which the filter smooths.
  PathIkOptions ik_options;
  ik_options.max_speed_share = std::numeric_limits<double>::infinity();
  const PathIkResult ik = path_ik(model.chain(), model.robot().limits, spec.q_start, ref.p_path, spec.dt, r, ik_options);
  for (std::size_t k = 0; k < ref.size(); ++k) ref.q_ik[k] = ik.q[k];
  filter_reference<Eigen::Dynamic>(ref, spec, L.position_min, L.position_max, L.velocity, where, tool);
  return ref;
}

}  // namespace smctune
