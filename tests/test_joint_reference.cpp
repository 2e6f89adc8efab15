// Joint-space references (issue #20, item 4): waypoints and per-joint sinusoids for any arm, the
// UR5 and a URDF arm alike, through the same filter and limit checks as the Cartesian paths.
// Checked against
//  * the formulas evaluated here (the sinusoid; the quintic and linear blends at chosen points);
//  * the filter's frequency response (w / (s + w))^n in closed form, once its transient has died;
//  * the arms' own limits (a waypoint outside a joint's range named by field);
// and every mistake in a file named in one line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "error_of.hpp"
#include "smctune/arm.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/experiment.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/law.hpp"
#include "smctune/simulate.hpp"
#include "smctune/trajectory.hpp"
#include "smctune/urdf.hpp"

namespace smctune {
namespace {

using nlohmann::json;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

VecN panda_ready() {
  VecN q(7);
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  return q;
}

const ChainArmModel& panda() {
  static const ChainArmModel arm(load_urdf(shipped_catalogue().urdf_file("panda")));
  return arm;
}

ReferenceSpec sinusoid_spec(const VecN& q_start, double duration) {
  ReferenceSpec s;
  s.q_start = q_start;
  s.duration = duration;
  JointMotionSpec m;
  m.kind = JointMotionKind::sinusoid;
  const int n = static_cast<int>(q_start.size());
  m.amplitude = VecN::LinSpaced(n, 0.1, 0.25);
  m.frequency_hz = VecN::LinSpaced(n, 0.2, 0.5);
  m.phase = VecN::LinSpaced(n, -1.0, 1.0);
  s.joint_space = m;
  return s;
}

ReferenceSpec panda_waypoints(WaypointBlend blend) {
  ReferenceSpec s;
  s.q_start = panda_ready();
  s.duration = 5.0;
  JointMotionSpec m;
  m.kind = JointMotionKind::waypoints;
  m.blend = blend;
  VecN a = panda_ready(), b = panda_ready();
  a.array() += 0.2;
  b.array() -= 0.1;
  m.waypoints = {{1.0, a}, {2.5, b}};
  s.joint_space = m;
  return s;
}

/// The quintic rest-to-rest blend at s in [0, 1], written out.
double quintic(double s) { return 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5); }

}  // namespace

TEST(JointReference, ASinusoidIsTheFormulaStartsAtQStartAndItsToolPointsAreTheForwardKinematics) {
  const RobotModel ur5(resolve_robot_params("paper"));
  const ReferenceSpec s = sinusoid_spec(paper_initial_configuration(), 2.0);
  const Reference r = make_reference(ur5, s, Where("sine.json"));
  ASSERT_EQ(r.size(), 2001u);
  const JointMotionSpec& m = *s.joint_space;
  double worst = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    for (int j = 0; j < 6; ++j) {
      const double q = s.q_start[j] + m.amplitude[j] * (std::sin(2 * kPi * m.frequency_hz[j] * t + m.phase[j]) -
                                                        std::sin(m.phase[j]));
      worst = std::max(worst, std::abs(r.q_ik[k][j] - q));
    }
    ASSERT_LT((r.p_path[k] - tool_pose(ur5, Vec6(r.q_ik[k])).translation()).norm(), 1e-15) << k;
    ASSERT_LT((r.p_d[k] - tool_pose(ur5, Vec6(r.q[k])).translation()).norm(), 1e-15) << k;
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(r.q[0], s.q_start);
  EXPECT_EQ(r.dq[0], VecN::Zero(6));  // the filter starts at rest, as the plant does
}

TEST(JointReference, TheFilteredSinusoidSettlesOnTheFiltersFrequencyResponse) {
  // (w / (s + w))^n at w_s = 2 pi f: gain (1 + (f / fc)^2)^(-n/2), phase -n atan(f / fc); the
  // constant part -A sin(phase) passes with gain 1. The transient decays as (wt)^2 e^(-wt) (order 3,
  // fc = 3 Hz: below 1e-20 after 3 s); the linear interpolation of the input between samples costs
  // about (w_s dt)^2 / 12 relative.
  const ReferenceSpec s = sinusoid_spec(panda_ready(), 5.0);
  const Reference r = make_reference(panda(), s, Where("sine.json"));
  const JointMotionSpec& m = *s.joint_space;
  const double fc = s.filter.cutoff_hz;
  const int order = s.filter.order;
  double worst = 0;
  for (std::size_t k = 3000; k < r.size(); ++k) {
    const double t = r.t[k];
    for (int j = 0; j < 7; ++j) {
      const double x = m.frequency_hz[j] / fc, ws = 2 * kPi * m.frequency_hz[j];
      const double gain = std::pow(1 + x * x, -order / 2.0), lag = order * std::atan(x);
      const double q = s.q_start[j] - m.amplitude[j] * std::sin(m.phase[j]) +
                       m.amplitude[j] * gain * std::sin(ws * t + m.phase[j] - lag);
      const double dq = m.amplitude[j] * gain * ws * std::cos(ws * t + m.phase[j] - lag);
      worst = std::max({worst, std::abs(r.q[k][j] - q) / m.amplitude[j], std::abs(r.dq[k][j] - dq) / (m.amplitude[j] * ws)});
    }
  }
  std::printf("  sinusoid through the filter against its frequency response: %.2e relative\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST(JointReference, WaypointsAreReachedAtTheirTimesRestToRestAndTheLastIsHeld) {
  const ReferenceSpec s = panda_waypoints(WaypointBlend::quintic);
  const Reference r = make_reference(panda(), s, Where("wp.json"));
  const VecN& a = s.joint_space->waypoints[0].q;
  const VecN& b = s.joint_space->waypoints[1].q;
  const VecN& q0 = s.q_start;
  // t = 0.25 and 0.5 s on the first segment (0 to 1 s), 1.75 s (the middle of 1 to 2.5 s)
  EXPECT_LT((r.q_ik[250] - (q0 + quintic(0.25) * (a - q0))).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.q_ik[500] - (q0 + a) / 2).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.q_ik[1000] - a).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.q_ik[1750] - (a + b) / 2).cwiseAbs().maxCoeff(), 1e-15);
  for (std::size_t k = 2500; k < r.size(); ++k) ASSERT_EQ(r.q_ik[k], b) << k;
  // rest at each waypoint: the central difference of the blend there is O(dt^2) of the jerk
  for (std::size_t k : {1000u, 2500u})
    EXPECT_LT(((r.q_ik[k + 1] - r.q_ik[k - 1]) / 2e-3).cwiseAbs().maxCoeff(), 1e-5) << k;
  // the filtered reference settles on the last waypoint (2.5 s after it: (wt)^2 e^(-wt) ~ 1e-17)
  EXPECT_LT((r.q[r.size() - 1] - b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(r.dq[r.size() - 1].cwiseAbs().maxCoeff(), 1e-10);

  const Reference lin = make_reference(panda(), panda_waypoints(WaypointBlend::linear), Where("wp.json"));
  EXPECT_LT((lin.q_ik[250] - (q0 + 0.25 * (a - q0))).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((lin.q_ik[1375] - (a + 0.25 * (b - a))).cwiseAbs().maxCoeff(), 1e-15);
  // constant speed on a segment: (a - q0) / 1 s
  EXPECT_LT(((lin.q_ik[601] - lin.q_ik[599]) / 2e-3 - (a - q0)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(JointReference, ADhSetWithoutTheUrStructureRunsAJointSpaceReference) {
  // the Cartesian paths need the UR closed form; a joint-space reference needs no inverse kinematics
  RobotParams p = resolve_robot_params("paper");
  p.name = "offset-shoulder";
  p.links[1].d = 0.05;
  const RobotModel other(p);
  ASSERT_FALSE(has_ur_structure(other));
  const Reference r = make_reference(other, sinusoid_spec(paper_initial_configuration(), 1.0), Where("x.json"));
  EXPECT_EQ(r.size(), 1001u);
  ReferenceSpec cartesian;
  EXPECT_THROW(make_reference(other, cartesian, Where("x.json")), InputError);
}

TEST(JointReference, EveryShippedJointSpaceExperimentRunsEveryLawAndReadsBackAsItself) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(data_dir() + "/experiments")) {
    const json doc = read_json_file(entry.path().string());
    if (!doc["reference"].contains("joint_space")) continue;
    ++count;
    const std::string name = entry.path().stem().string();
    SCOPED_TRACE(name);
    Experiment e = load_experiment(name);
    EXPECT_EQ(to_json(experiment_from_json(parse_json(to_json(e).dump(), "again.json"), "again.json")), to_json(e));
    EXPECT_FALSE(to_json(e)["reference"].contains("path"));
    EXPECT_FALSE(to_json(e)["reference"].contains("singularity"));
    EXPECT_NO_THROW(PreparedExperiment(e, name)) << "the whole reference is within the arm's limits";
    e.reference.duration = 1.0;
    e.sim.metrics.steady_after = 0.5;
    const PreparedExperiment px(e, name);
    for (const LawDescriptor* law : laws()) {
      Trace tr;
      const SimResult r = simulate(px, paper_gains(*law), tr);
      EXPECT_EQ(r.status, RunStatus::completed) << law->name << ": " << r.reason;
      EXPECT_TRUE(std::isfinite(r.metrics.tool_rms)) << law->name;
    }
  }
  EXPECT_GE(count, 3);
}

TEST(JointReference, MistakesAreNamedInOneLine) {
  // the reference of a shipped experiment (its q_start kept) replaced by `reference`
  const auto msg_of = [](const std::string& reference, const std::string& base = "panda-joint-waypoints") {
    json doc = read_json_file(data_dir() + "/experiments/" + base + ".json");
    const json q_start = doc["reference"].value("q_start", json());
    doc["reference"] = json::parse(reference);
    if (!q_start.is_null()) doc["reference"]["q_start"] = q_start;
    const std::string m = error_of([&] { PreparedExperiment(experiment_from_json(doc, Where("wp.json")), "wp.json"); });
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  };
  const std::string q7 = "[0, -0.5, 0, -2, 0, 1.5, 0.7]";
  std::string m = msg_of(R"({"joint_space": {"kind": "sinusoid"}, "path": {"radius": 0.1}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.path: is for a Cartesian path: this reference has a \"joint_space\"")) << m;
  m = msg_of(R"({"joint_space": {"kind": "sinusoid"}, "singularity": {"min_sin_elbow": 0.1}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.singularity: is for a Cartesian path")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "amplitude": 0.1, "waypoints": [{"t": 1, "q": )" + q7 + "}]}}");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.amplitude: is for \"kind\": \"sinusoid\"")) << m;
  m = msg_of(R"({"joint_space": {"kind": "sinusoid", "blend": "linear"}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.blend: is for \"kind\": \"waypoints\"")) << m;
  m = msg_of(R"({"joint_space": {"kind": "spline"}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.kind: must be \"waypoints\" or \"sinusoid\"")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints"}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints: must list at least one waypoint")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "waypoints": [{"q": )" + q7 + "}]}}");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints[0].t: is required")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "waypoints": [{"t": 0, "q": )" + q7 + "}]}}");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints[0].t: must be in (0, 3600] (got 0)")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "waypoints": [{"t": 2, "q": )" + q7 + R"(}, {"t": 2, "q": )" + q7 + "}]}}");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints[1].t: must be later than waypoint 0's t = 2 (got 2)")) << m;
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "waypoints": [{"t": 1, "q": [0, 0, 0, 0, 0, 0]}]}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints[0].q: has 6 values, the arm has 7 joints")) << m;
  // joint 4 of the Panda lies in [-3.0718, -0.0698] rad
  m = msg_of(R"({"joint_space": {"kind": "waypoints", "waypoints": [{"t": 1, "q": [0, -0.5, 0, 0.5, 0, 1.5, 0.7]}]}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.waypoints[0].q[3]: must be in [-3.0718, -0.0698] (got 0.5)")) << m;
  m = msg_of(R"({"joint_space": {"kind": "sinusoid", "amplitude": [0.1, 0.2]}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.amplitude: has 2 values, the arm has 7 joints")) << m;
  m = msg_of(R"({"joint_space": {"kind": "sinusoid", "amplitude": -0.1}})");
  EXPECT_TRUE(contains(m, "wp.json: reference.joint_space.amplitude[0]: must be in [0, 1000] (got -0.1)")) << m;
  // a swing that leaves a joint's range is found after the filter, with the time and the joint
  m = msg_of(R"({"joint_space": {"kind": "sinusoid", "amplitude": 2.5, "frequency_hz": 0.1}})");
  EXPECT_TRUE(contains(m, "wp.json: reference: joint ") && contains(m, "leaves its position range at t = ")) << m;
  // too fast for the UR5's pi rad/s
  m = msg_of(R"({"joint_space": {"kind": "sinusoid", "amplitude": 0.5, "frequency_hz": 2}})", "joint-sinusoid");
  EXPECT_TRUE(contains(m, "wp.json: reference: joint 1 exceeds its velocity limit at t = ")) << m;
}

}  // namespace smctune
