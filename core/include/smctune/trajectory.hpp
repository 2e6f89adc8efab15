#pragma once
// Reference trajectories: a Cartesian path of the tool point (circle or square in the x-z plane at
// fixed y, orientation held) -> closed-form IK with nearest-branch selection -> a critically damped
// state-variable low-pass filter in joint space, which yields consistent q_d, dq_d, qdd_d.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/joint_series.hpp"
#include "smctune/model.hpp"
#include "smctune/names.hpp"

namespace smctune {

class Where;
class ChainArmModel;

enum class PathShape { circle, square };
inline constexpr EnumName<PathShape> kPathShapes[] = {{PathShape::circle, "circle"}, {PathShape::square, "square"}};
constexpr const auto& enum_names(PathShape) { return kPathShapes; }
inline const char* to_string(PathShape shape) { return enum_name(shape); }

/// The path of the tool point (flange origin) and the held orientation. Defaults: PAPER-READING.md.
struct PathSpec {
  PathShape shape = PathShape::circle;
  /// Centre of the circle/square [m], base frame. If `centre_from_start` is true (default) the centre
  /// is FK(q_start).position + centre_offset, so the path starts at the initial tool point.
  bool centre_from_start = true;
  Vec3 centre_offset = Vec3(0.10, 0, 0);  ///< [m]
  Vec3 centre = Vec3::Zero();             ///< [m], used when centre_from_start is false
  double radius = 0.10;                   ///< circle radius [m], > 0
  double side = 0.20;                     ///< square side [m], > 0
  double period = 10.0;                   ///< time of one loop [s], > 0
  /// Where on the path t = 0 lies, as the angle from the centre in the x-z plane [rad], measured
  /// from +x towards +z. pi (default) is the point centre - (r, 0, 0), i.e. FK(q_start) with the
  /// default offset. For the square the same angle picks the point of the boundary in that direction.
  double start_angle = kPi;
  /// Direction of travel: +1 counter-clockwise seen from -y (x towards z), -1 the other way.
  int direction = 1;
  /// Orientation held along the path; if `orientation_from_start` (default) it is R(q_start).
  bool orientation_from_start = true;
  Mat3 orientation = Mat3::Identity();
  /// "Non-uniform" paths: an offset U(0, noise_amplitude) [m] added to the radius (circle) or along
  /// each edge's outward normal (square), drawn at knots every `noise_period` seconds from a
  /// generator seeded by `noise_seed`, linearly interpolated in between. 0 = uniform path.
  double noise_amplitude = 0.0;
  double noise_period = 0.05;  ///< [s], > 0
  std::uint64_t noise_seed = 1;
  /// Fit the path to the robot: make_reference multiplies centre_offset, radius, side and
  /// noise_amplitude by reach_scale(model) of the model it builds the reference for (scaled_path).
  /// The absolute `centre`, the period, start angle and noise period are not scaled. Default false:
  /// the lengths are used as given.
  bool scale_with_reach = false;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a reference's "path" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("shape", s.shape);
    a("centre_from_start", s.centre_from_start);
    a("centre_offset", s.centre_offset);
    a("centre", s.centre);
    a("radius", s.radius);
    a("side", s.side);
    a("period", s.period);
    a("start_angle", s.start_angle);
    a("direction", s.direction);
    a("orientation_from_start", s.orientation_from_start);
    a("orientation", s.orientation);
    a.group("noise", [&](auto& g) {
      g("amplitude", s.noise_amplitude);
      g("period", s.noise_period);
      g("seed", s.noise_seed);
    });
    a("scale_with_reach", s.scale_with_reach);
  }
};

/// The UR5's reach |a2| + |a3| = 0.425 + 0.39225 m (paper Table 1): the length scale_with_reach
/// measures other arms against.
inline constexpr double kUr5Reach = 0.425 + 0.39225;
/// (|a2| + |a3|) / kUr5Reach of `model`: 1 for the UR5 sets, e.g. 0.559 for the UR3, 1.449 for the UR10.
double reach_scale(const RobotModel& model);
/// The path make_reference follows: `path` itself if scale_with_reach is false, else `path` with
/// centre_offset, radius, side and noise_amplitude multiplied by reach_scale(model) (the flag stays
/// set). Throws InputError naming `at` (the path, e.g. "reference.path") and its scale_with_reach if
/// the robot's reach is 0 or a scaled length leaves the range ReferenceSpec::validate accepts.
PathSpec scaled_path(const PathSpec& path, const RobotModel& model, const Where& at);

/// State-variable filter: transfer function (w / (s + w))^order, w = 2 pi cutoff_hz, per joint.
struct FilterSpec {
  double cutoff_hz = 3.0;  ///< > 0
  int order = 3;           ///< 2..6; order >= 3 makes qdd_d continuous

  static constexpr bool kHasFields = true;  ///< fields.hpp: a reference's "filter" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("cutoff_hz", s.cutoff_hz);
    a("order", s.order);
  }
};

inline constexpr double kMaxDuration = 3600.0;  ///< longest run [s]

/// How a joint-space reference moves: through waypoints, or in sinusoids.
enum class JointMotionKind { waypoints, sinusoid };
inline constexpr EnumName<JointMotionKind> kJointMotionKinds[] = {{JointMotionKind::waypoints, "waypoints"},
                                                                  {JointMotionKind::sinusoid, "sinusoid"}};
constexpr const auto& enum_names(JointMotionKind) { return kJointMotionKinds; }

/// How a waypoint reference moves from one waypoint to the next.
enum class WaypointBlend {
  linear,   ///< constant speed between waypoints (the filter rounds the corners)
  quintic,  ///< rest to rest: q - q_a = (q_b - q_a)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t_a) / (t_b - t_a)
};
inline constexpr EnumName<WaypointBlend> kWaypointBlends[] = {{WaypointBlend::linear, "linear"},
                                                              {WaypointBlend::quintic, "quintic"}};
constexpr const auto& enum_names(WaypointBlend) { return kWaypointBlends; }

/// One waypoint: the joint configuration `q` [rad or m] reached at time `t` [s].
struct JointWaypoint {
  double t = 0;
  VecN q;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("t", s.t);
    a.required("q", s.q);
  }
};

/// A reference given in joint space, for any arm (docs/SIMULATION.md, "Joint-space references"):
/// the joint signal that the Cartesian path's inverse kinematics would otherwise give, before the
/// same filter and limit checks. It starts at ReferenceSpec::q_start at t = 0.
///   waypoints: from q_start to each waypoint in turn (`blend`), then held at the last one;
///   sinusoid:  q_j(t) = q_start_j + amplitude_j (sin(2 pi frequency_hz_j t + phase_j) - sin(phase_j)).
/// The per-joint settings hold one value (every joint) or one per joint.
struct JointMotionSpec {
  JointMotionKind kind = JointMotionKind::sinusoid;
  std::vector<JointWaypoint> waypoints;  ///< times strictly increasing, all > 0; kind waypoints only
  WaypointBlend blend = WaypointBlend::quintic;
  VecN amplitude = VecN::Constant(1, 0.1);     ///< [rad or m], >= 0
  VecN frequency_hz = VecN::Constant(1, 0.1);  ///< [Hz], >= 0
  VecN phase = VecN::Zero(1);                  ///< [rad]

  static constexpr bool kHasFields = true;  ///< fields.hpp: a reference's "joint_space" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("kind", s.kind);
    const bool waypoints = s.kind == JointMotionKind::waypoints;
    constexpr const char* listed = "is for \"kind\": \"waypoints\"";
    a("waypoints", only_if(waypoints, s.waypoints, listed));
    a("blend", only_if(waypoints, s.blend, listed));
    auto amplitude = per_joint(s.amplitude), frequency = per_joint(s.frequency_hz), phase = per_joint(s.phase);
    constexpr const char* sinusoid = "is for \"kind\": \"sinusoid\"";
    a("amplitude", only_if(!waypoints, amplitude, sinusoid));
    a("frequency_hz", only_if(!waypoints, frequency, sinusoid));
    a("phase", only_if(!waypoints, phase, sinusoid));
  }
  /// Every constraint that does not depend on the arm; `at` is "reference.joint_space".
  void validate(const Where& at) const;
  /// The sizes against an arm of `joints` joints (waypoints' q: `joints` values; per-joint
  /// settings: 1 or `joints`).
  void check_joints(int joints, const Where& at) const;
  /// The signal at time t [s], starting at q_start (one value per joint of the arm; the spec
  /// validated and its sizes checked against that arm).
  VecN at(double t, const VecN& q_start) const;
};

/// What a reference needs. `validate` throws InputError naming `source` and the field.
struct ReferenceSpec {
  /// A joint-space reference instead of the Cartesian path (then "path" and "singularity" are not
  /// used and may not be given).
  std::optional<JointMotionSpec> joint_space;
  PathSpec path;
  FilterSpec filter;
  /// Joint configuration at t = 0, one value per joint of the arm; selects the IK branch [rad].
  /// Default: the paper's initial angles read as CoppeliaSim joint angles, (0, 11pi/18, 5pi/6,
  /// -pi/2, pi/2, 0) in DH (docs/MODEL.md); a URDF arm's experiment gives its own.
  VecN q_start = paper_initial_configuration();
  double duration = 10.0;       ///< [s], in (0, kMaxDuration]
  double dt = 1e-3;             ///< sample time (the control period) [s], > 0
  /// A path is rejected if a singularity measure (kinematics.hpp) drops below these along it.
  double min_shoulder_distance = 0.01;  ///< [m]
  double min_sin_elbow = 0.02;
  double min_sin_wrist = 0.02;

  static constexpr bool kHasFields = true;  ///< fields.hpp: an experiment's "reference" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("joint_space", s.joint_space);
    constexpr const char* cartesian = "is for a Cartesian path: this reference has a \"joint_space\"";
    a("path", only_if(!s.joint_space, s.path, cartesian));
    a("filter", s.filter);
    a("q_start", s.q_start);
    a("duration", s.duration);
    a("dt", s.dt);
    if (!s.joint_space)
      a.group("singularity", [&](auto& g) {
        g("min_shoulder_distance", s.min_shoulder_distance);
        g("min_sin_elbow", s.min_sin_elbow);
        g("min_sin_wrist", s.min_sin_wrist);
      });
    else
      a("singularity", only_if(false, s.min_shoulder_distance, cartesian));
  }
  /// Every constraint, the path's and the filter's included; `at` is where the spec sits in the
  /// file ("reference"), for field names ("reference.path.radius").
  void validate(const Where& at) const;
};

/// Sampled reference, N = round(duration / dt) + 1 samples at t_k = k dt.
struct Reference {
  double dt = 1e-3;
  std::vector<double> t;
  std::vector<Vec3> p_path;        ///< the Cartesian path before IK and filtering
  JointSeries q_ik;                ///< IK of the path (nearest branch, unwrapped), unfiltered
  JointSeries q, dq, qdd;          ///< filtered joint reference
  std::vector<Vec3> p_d;           ///< FK(q) of the filtered reference: the tool point tracked
  Mat3 orientation = Mat3::Identity();
  std::size_t size() const { return t.size(); }
};

/// Builds the reference along scaled_path(spec.path, model, source). Throws InputError (naming
/// `source`, the time and the joint) if the path leaves the workspace, comes closer to a singularity
/// than the spec allows, or if the filtered reference breaks a joint position or velocity limit of
/// `model`.
Reference make_reference(const RobotModel& model, const ReferenceSpec& spec, const Where& at);
/// The same on a URDF arm: the path (lengths as given: scale_with_reach is an InputError, and so
/// is an orientation not held from the start) solved by path_ik (path_ik.hpp) from q_start, then
/// the same filter and limit checks (the arm's URDF limits).
Reference make_reference(const ChainArmModel& model, const ReferenceSpec& spec, const Where& at);

/// The joint-space filter of make_reference applied to one sampled signal: (w / (s + w))^order,
/// w = 2 pi cutoff_hz, started at rest at y0 (all derivatives zero), input u[k] at t_k = k dt
/// linearly interpolated between samples, integrated exactly. Returns y, y', y'' at every t_k.
struct FilteredSignal {
  std::vector<double> y, dy, ddy;
};
FilteredSignal filter_signal(const FilterSpec& filter, double dt, const std::vector<double>& u,
                             double y0);

/// The Cartesian path alone (position at time t), for tests and plots; the lengths as given in
/// `path` (scaled_path gives those make_reference follows).
Vec3 path_point(const PathSpec& path, const Vec3& centre, double t, double noise_offset);

}  // namespace smctune
