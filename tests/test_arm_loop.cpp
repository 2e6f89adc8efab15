// The closed loop on any arm (issue #20, item 3): the laws, the plant integrator, the loop's stages
// and simulate() instantiated for the generic chain kernels (ChainArm), checked against
//  * the UR fast path: the paper's UR5 run through the generic kernels (chain_from_dh) agrees with
//    the same run through the UR kernels, for every law and under a real loop;
//  * an independent loop on the Panda: KDL's dynamics from kdl_parser on the same URDF, a CTC law
//    and classical RK4 written here (nothing of ours but the reference samples);
//  * MuJoCo on the MJCF of the same URDF (chain_to_mjcf), the loop's second engine;
// and the experiment files of a URDF arm: read, recorded inline, read back without data files,
// and their mistakes named in one line.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <nlohmann/json.hpp>

#include "dh_robot.hpp"
#include "kdl_urdf.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/json_io.hpp"
#include "smctune/simulate.hpp"
#include "smctune/tuning.hpp"

namespace smctune {
namespace {

using nlohmann::json;

Experiment shortened(const std::string& name, double duration) {
  Experiment e = load_experiment(name);
  e.reference.duration = duration;
  e.sim.metrics.steady_after = std::min(e.sim.metrics.steady_after, duration / 2);
  return e;
}

/// The same prepared experiment with its models swapped for their generic-kernel twins (the
/// reference samples, built by the UR closed form, are kept: both loops track the same ones).
PreparedExperiment on_generic_kernels(PreparedExperiment px) {
  px.chain_plant.emplace(dh_robot(px.plant->params()));
  px.chain_controller_model.emplace(dh_robot(px.controller_model->params()));
  px.plant.reset();
  px.controller_model.reset();
  return px;
}

/// The one line an experiment document raises when read and prepared as `file` ("" if none).
std::string prepare_error(const json& doc, const std::string& file) {
  try {
    const PreparedExperiment px(experiment_from_json(doc, Where(file)), Where(file));
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    return msg;
  }
  return "";
}

double worst(const JointSeries& a, const JointSeries& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) d = std::max(d, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return d;
}

TEST(ArmLoop, TheUr5OnTheGenericKernelsRunsAsOnTheUrKernels) {
  // Each right-hand side differs by round-off (1e-15 relative, test_chain); over 2 s of closed loop
  // the states agree to 2.2e-16 rad for every law (measured), the sign-based ones included: no
  // sliding variable came close enough to zero for the round-off to flip its sign. Held to 1e-10.
  // a disturbance the UR5's wrist survives (circle-disturbed's 0.5 N m throws joint 6 past the speed
  // bound within 40 ms under every law)
  Experiment e = shortened("circle-uniform", 2.0);
  e.disturbance.enabled = true;
  e.disturbance.amplitude = 0.02;
  const PreparedExperiment ur(e, "circle-uniform");
  const PreparedExperiment generic = on_generic_kernels(ur);
  ASSERT_TRUE(generic.is_urdf());
  for (const LawDescriptor* law : laws()) {
    Trace a, b;
    const SimResult ra = simulate(ur, paper_gains(*law), a), rb = simulate(generic, paper_gains(*law), b);
    ASSERT_EQ(ra.status, RunStatus::completed) << law->name << ": " << ra.reason;
    ASSERT_EQ(rb.status, RunStatus::completed) << law->name << ": " << rb.reason;
    ASSERT_EQ(a.size(), 2001u);
    EXPECT_LE(worst(a.q, b.q), 1e-10) << law->name;
    EXPECT_LE(worst(a.tau, b.tau), 1e-8) << law->name;
    EXPECT_NEAR(ra.metrics.tool_rms, rb.metrics.tool_rms, 1e-12) << law->name;
    std::printf("  %-8s UR5 generic vs UR kernels: max |dq| %.2e rad, tool rms %.3e vs %.3e m\n", law->name,
                worst(a.q, b.q), ra.metrics.tool_rms, rb.metrics.tool_rms);
  }
}

TEST(ArmLoop, TheGenericKernelsRunTheRealLoopAsTheUrKernels) {
  // latency, encoder, difference velocities, rate limit and actuator lag: every stage of the loop
  Experiment e = shortened("circle-uniform-ur-e-series", 1.0);
  e.loop->torque_rate_limit = 2000;
  e.loop->actuator_time_constant = 2e-3;
  const PreparedExperiment ur(e, "e-series");
  const PreparedExperiment generic = on_generic_kernels(ur);
  Trace a, b;
  simulate(ur, paper_gains("smc-ierl"), a);
  simulate(generic, paper_gains("smc-ierl"), b);
  ASSERT_TRUE(a.real_loop && b.real_loop);
  ASSERT_EQ(a.size(), 501u);
  std::printf("  real loop, UR5 generic vs UR kernels: max |dq| %.2e rad, max |d tau_applied| %.2e N m\n",
              worst(a.q, b.q), worst(a.tau_applied, b.tau_applied));
  EXPECT_LE(worst(a.q, b.q), 1e-10);
  EXPECT_LE(worst(a.tau_applied, b.tau_applied), 1e-8);
}

// ---- an independent loop on the Panda ------------------------------------------------------------

/// CTC (the paper's eq. 33: v = qdd_d + Kp e + Kd de + Ki sum of e dt before the sample, tau = M v +
/// C dq + G clamped at the effort limits) on KDL's M, C dq, G, and classical RK4 with one step per
/// period on KDL's forward dynamics under the held torque. Returns q at every sample.
JointSeries kdl_ctc_loop(const PreparedExperiment& px, const UrdfRobot& robot, const std::string& file) {
  KDL::Tree tree;
  EXPECT_TRUE(kdl_parser::treeFromFile(file, tree));
  const KDL::Chain chain = kdl_chain(tree, robot.base, robot.tool);
  const KDL::Vector g(0, 0, -9.81);
  KDL::ChainDynParam dyn(chain, g);
  KDL::ChainFdSolver_RNE fd(chain, g);
  const int n = robot.chain.dof();
  const KDL::Wrenches none(chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray kq(n), kdq(n), ktau(n), out(n), kc(n), kg(n);
  KDL::JntSpaceInertiaMatrix H(n);
  auto qdd = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& tau) {
    kq.data = q;
    kdq.data = dq;
    ktau.data = tau;
    EXPECT_GE(fd.CartToJnt(kq, kdq, ktau, none, out), 0);
    return Eigen::VectorXd(out.data);
  };
  const Gains gains = paper_gains("ctc");
  const Eigen::VectorXd kp = gains.for_joints("Kp", n), kd = gains.for_joints("Kd", n), ki = gains.for_joints("Ki", n);
  const Reference& ref = px.reference;
  const double h = ref.dt;
  Eigen::VectorXd q = ref.q[0] - px.initial_error, dq = ref.dq[0], integral = Eigen::VectorXd::Zero(n);
  JointSeries qs;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    qs.push_back(q);
    if (k + 1 == ref.size()) break;
    const Eigen::VectorXd e = ref.q[k] - q, de = ref.dq[k] - dq;
    const Eigen::VectorXd v = ref.qdd[k] + kp.cwiseProduct(e) + kd.cwiseProduct(de) + ki.cwiseProduct(integral);
    integral += e * h;
    kq.data = q;
    kdq.data = dq;
    EXPECT_GE(dyn.JntToMass(kq, H), 0);
    EXPECT_GE(dyn.JntToCoriolis(kq, kdq, kc), 0);
    EXPECT_GE(dyn.JntToGravity(kq, kg), 0);
    const Eigen::VectorXd limit = robot.limits.effort;
    const Eigen::VectorXd tau = (H.data * v + kc.data + kg.data).cwiseMax(-limit).cwiseMin(limit);
    const Eigen::VectorXd k1q = dq, k1v = qdd(q, dq, tau);
    const Eigen::VectorXd k2q = dq + 0.5 * h * k1v, k2v = qdd(q + 0.5 * h * k1q, k2q, tau);
    const Eigen::VectorXd k3q = dq + 0.5 * h * k2v, k3v = qdd(q + 0.5 * h * k2q, k3q, tau);
    const Eigen::VectorXd k4q = dq + h * k3v, k4v = qdd(q + h * k3q, k4q, tau);
    q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  return qs;
}

TEST(ArmLoop, ThePandaLoopAgreesWithAnIndependentLoopOnKdl) {
  const std::string file = shipped_catalogue().urdf_file("panda");
  const PreparedExperiment px(shortened("panda-circle-uniform", 3.0), "panda-circle-uniform");
  ASSERT_TRUE(px.is_urdf());
  ASSERT_EQ(px.joints(), 7);
  Trace tr;
  const SimResult r = simulate(px, paper_gains("ctc"), tr);
  ASSERT_EQ(r.status, RunStatus::completed);
  const JointSeries theirs = kdl_ctc_loop(px, px.chain_plant->robot(), file);
  const double d = worst(tr.q, theirs);
  std::printf("  panda CTC, 3 s: max |q - q_kdl| = %.2e rad\n", d);
  EXPECT_LE(d, 1e-10);
  // and it tracks: the run is a control task, not a free fall
  EXPECT_LT(r.metrics.tool_steady_rms, 1e-3);
}

TEST(ArmLoop, ThePandaOnMujocoRunsAsOnOurEngine) {
  // MuJoCo 2.2.2 on the MJCF of the same URDF (torque motors), RK4 at 0.1 ms, against our RK4 at
  // 1 ms, every law, 2 s, with test_mujoco's UR5 bounds. Measured: joints within 1.0e-12 rad, tool RMS
  // within 1.4e-12 relative (the UR5: 1.1e-11 rad).
  for (const LawDescriptor* law : laws()) {
    const Experiment e = shortened("panda-circle-uniform-mujoco", 2.0);
    Experiment ours_e = e;
    ours_e.plant.engine = PlantEngine::smctune;
    const PreparedExperiment mj(e, "mujoco"), ours(ours_e, "ours");
    ASSERT_TRUE(mj.mujoco);
    Trace a, b;
    const SimResult ra = simulate(ours, paper_gains(*law), a), rb = simulate(mj, paper_gains(*law), b);
    ASSERT_EQ(rb.status, RunStatus::completed) << law->name << ": " << rb.reason;
    EXPECT_EQ(rb.rhs_evaluations, 10 * 2000);
    const double rel = std::abs(rb.metrics.tool_rms / ra.metrics.tool_rms - 1);
    std::printf("  %-8s panda on MuJoCo vs ours: max |dq| %.2e rad, tool RMS %.2e relative\n", law->name,
                worst(a.q, b.q), rel);
    EXPECT_LT(worst(a.q, b.q), 1e-9) << law->name;
    EXPECT_LT(rel, 1e-6) << law->name;
  }
}

TEST(ArmLoop, EveryShippedUrdfExperimentHasItsWholeReference) {
  // the full runs' references (issue #20: the IK before the filter within 1e-9 m and rad of the path
  // at every sample, joint limits kept, no step the speed limits forbid); make_reference itself
  // checks the filtered reference against the URDF's position and velocity limits
  int count = 0;
  for (const std::string& name : shipped_catalogue().names(DataKind::experiment)) {
    const Experiment e = load_experiment(name);
    if (!e.plant.is_urdf() || e.reference.joint_space) continue;  // joint-space: test_joint_reference.cpp
    const PreparedExperiment px(e, name);
    EXPECT_EQ(px.reference.size(), static_cast<std::size_t>(std::llround(e.reference.duration / e.reference.dt)) + 1) << name;
    ChainWorkspace ws;
    const Mat3 R0 = tool_pose(px.chain_controller_model->chain(), ws, e.reference.q_start).linear();
    double position = 0, orientation = 0;
    for (std::size_t k = 0; k < px.reference.size(); ++k) {
      const Pose T = tool_pose(px.chain_controller_model->chain(), ws, VecN(px.reference.q_ik[k]));
      position = std::max(position, (T.translation() - px.reference.p_path[k]).norm());
      orientation = std::max(orientation, Eigen::AngleAxisd(Mat3(T.linear().transpose() * R0)).angle());
    }
    // no step between samples faster than the joint's speed limit on the noise-free paths. The noisy
    // ones are themselves too fast for some arms before the filter (their knots every 50 ms move the
    // tool up to 0.4 m/s; the noisy square's also jump at the corners): printed, not bounded; the
    // filtered reference is held to the velocity limits by make_reference
    double share = 0;
    const ChainLimits& L = px.chain_controller_model->robot().limits;
    for (std::size_t k = 1; k < px.reference.size(); ++k)
      share = std::max(share, ((px.reference.q_ik[k] - px.reference.q_ik[k - 1]).cwiseAbs().array() /
                               (L.velocity.array() * e.reference.dt)).maxCoeff());
    std::printf("  %-28s IK: position %.1e m, orientation %.1e rad, largest step %.2f x the speed limit\n",
                name.c_str(), position, orientation, share);
    EXPECT_LE(position, 1e-9) << name;
    EXPECT_LE(orientation, 1e-9) << name;
    if (e.reference.path.noise_amplitude == 0) {
      EXPECT_LE(share, 1.0) << name;
    }
    ++count;
  }
  EXPECT_GE(count, 7);
}

TEST(ArmLoop, EveryLawRunsEveryPandaExperiment) {
  for (const char* name : {"panda-circle-uniform", "panda-circle-disturbed", "panda-circle-nonuniform",
                           "panda-square-nonuniform"}) {
    const PreparedExperiment px(shortened(name, 1.0), name);
    for (const LawDescriptor* law : laws()) {
      Trace tr;
      const SimResult r = simulate(px, paper_gains(*law), tr);
      EXPECT_EQ(r.status, RunStatus::completed) << name << " " << law->name << ": " << r.reason;
      EXPECT_EQ(tr.joints(), 7);
      EXPECT_EQ(r.metrics.joint_rms.size(), 7);
    }
  }
}

TEST(ArmLoop, ASwitchingGainsBoundFollowsTheArmsAuthority) {
  // SMC-IERL's K2 stops where the switching term alone saturates a joint: min_i tau_max_i / M_ii(q0),
  // here from KDL's mass matrix of the same URDF at the first scenario's start
  const JobConfig job = job_from_json(read_json_file(data_dir() + "/jobs/panda-smc-ierl.json"), Where("panda-smc-ierl.json"));
  const Experiment e = load_experiment("panda-circle-uniform");
  const UrdfRobot robot = e.controller_model.resolve_urdf("p");
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromFile(shipped_catalogue().urdf_file("panda"), tree));
  const KDL::Chain chain = kdl_chain(tree, robot.base, robot.tool);
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  KDL::JntArray q(7);
  q.data = e.reference.q_start;
  KDL::JntSpaceInertiaMatrix H(7);
  ASSERT_GE(dyn.JntToMass(q, H), 0);
  double authority = 1e300;
  for (int i = 0; i < 7; ++i) authority = std::min(authority, robot.limits.effort[i] / H(i, i));
  const Parameter& k2 = job.space.space().parameters()[static_cast<std::size_t>(job.space.space().index_of("K2"))];
  std::printf("  panda K2 upper bound %.6g rad/s^2 (%s)\n", k2.upper, k2.upper_reason.c_str());
  EXPECT_NEAR(k2.upper, authority, 1e-12 * authority);
  EXPECT_NE(k2.upper_reason.find("of panda at its first scenario's start"), std::string::npos) << k2.upper_reason;
  // a UR job keeps the stated bound (the default job does not move)
  const JobConfig ur = job_from_json(read_json_file(data_dir() + "/jobs/default.json"), Where("default.json"));
  EXPECT_EQ(ur.space.space().parameters()[static_cast<std::size_t>(ur.space.space().index_of("K2"))].upper, 200);
}

// ---- experiment files of a URDF arm ----------------------------------------------------------------

TEST(ArmLoop, AUrdfExperimentIsRecordedInlineAndReadsBackWithoutDataFiles) {
  const Experiment e = load_experiment("panda-circle-uniform");
  ASSERT_TRUE(e.plant.is_urdf());
  const json doc = to_json(e);
  ASSERT_TRUE(doc["plant"]["params"].is_object());
  EXPECT_EQ(doc["plant"]["params"]["name"], "panda");
  EXPECT_NE(doc["plant"]["params"]["urdf"].get<std::string>().find("<robot"), std::string::npos);
  // an empty catalogue: the recorded experiment needs no file
  const Catalogue none("/nonexistent");
  const Experiment back = experiment_from_json(doc, Where("recorded.json").within(none));
  EXPECT_EQ(to_json(back), doc);
  // the URDF was parsed once, when read, and copies share the arm
  ASSERT_TRUE(back.plant.urdf->parsed && back.controller_model.urdf->parsed);
  EXPECT_EQ(Experiment(back).plant.urdf->parsed, back.plant.urdf->parsed);
  EXPECT_EQ(back.plant.urdf->parsed->chain.dof(), 7);
  // the same bits from the recorded experiment
  Trace a, b;
  simulate(PreparedExperiment(shortened("panda-circle-uniform", 0.2), "a"), paper_gains("smc-ierl"), a);
  Experiment short_back = back;
  short_back.reference.duration = 0.2;
  short_back.sim.metrics.steady_after = 0.1;
  simulate(PreparedExperiment(short_back, "b"), paper_gains("smc-ierl"), b);
  EXPECT_EQ(a.q, b.q);
}

TEST(ArmLoop, APayloadOnAUrdfArmIsAPointMassAtTheToolAndFrictionOverridesArePerJoint) {
  // a point mass m at p = T_tool c adds m J_p' J_p to M and -m J_p' g to G, J_p = J_v - [R c]x J_w
  // the point's Jacobian from the tool's geometric Jacobian (hand formulas, no payload code)
  const Experiment e = load_experiment("panda-circle-uniform");
  ModelSpec with = e.plant;
  with.payload = Payload{2.5, Vec3(0.01, -0.02, 0.05)};
  with.friction = FrictionSpec{(VecN(7) << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7).finished(), VecN::Constant(1, 0.25), 0.05};
  const ChainArmModel bare(e.plant.resolve_urdf(Where("e.json", "plant")));
  const ChainArmModel loaded(with.resolve_urdf(Where("e.json", "plant")));
  ChainWorkspace ws;
  std::mt19937_64 rng(5);
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    VecN q(7);
    for (int i = 0; i < 7; ++i) q[i] = -1.5 + 3 * uniform01(rng);
    const Pose T = tool_pose(bare.chain(), ws, q);
    const JacobianN J = geometric_jacobian(bare.chain(), ws, q);
    const Vec3 r = T.linear() * with.payload->com;
    Mat3 skew;
    skew << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Jp = J.topRows(3) - skew * J.bottomRows(3);
    const double m = with.payload->mass;
    const MatN dM = mass_matrix(loaded.chain(), ws, q) - mass_matrix(bare.chain(), ws, q);
    const VecN dG = gravity_torque(loaded.chain(), ws, q) - gravity_torque(bare.chain(), ws, q);
    worst = std::max(worst, (dM - m * Jp.transpose() * Jp).cwiseAbs().maxCoeff());
    worst = std::max(worst, (dG + m * Jp.transpose() * bare.chain().gravity()).cwiseAbs().maxCoeff() / 100);
  }
  std::printf("  panda + 2.5 kg point payload against m J_p'J_p and -m J_p'g: %.1e\n", worst);
  EXPECT_LT(worst, 1e-12);
  // friction: the override's values per joint, one number for every joint, its coulomb_velocity
  const VecN dq = VecN::LinSpaced(7, -0.3, 0.3);
  const VecN f = loaded.friction_torque(dq);
  for (int i = 0; i < 7; ++i)
    EXPECT_DOUBLE_EQ(f[i], 0.1 * (i + 1) * dq[i] + 0.25 * std::tanh(dq[i] / 0.05)) << i;
  // and the loop runs the loaded arm
  Experiment run = shortened("panda-circle-uniform", 0.2);
  run.plant = with;
  Trace tr;
  EXPECT_EQ(simulate(PreparedExperiment(run, "payload"), paper_gains("ctc"), tr).status, RunStatus::completed);
}

TEST(ArmLoop, AUrdfArmsMistakesAreOneLineNamingTheField) {
  const std::string file = "exp.json";
  const json base = to_json(load_experiment("panda-circle-uniform"));
  const auto message = [&](const std::function<void(json&)>& edit) {
    json doc = base;
    edit(doc);
    return prepare_error(doc, file);
  };
  EXPECT_EQ(message([](json& d) { d["reference"]["q_start"] = json::array({0, 0, 0, 0, 0, 0}); }),
            "exp.json: reference.q_start: must have 7 values, one per joint of the arm (got [0, 0, 0, 0, 0, 0])");
  EXPECT_EQ(message([](json& d) { d["initial_error"] = json::array({0.1, 0.1}); }),
            "exp.json: initial_error: has 2 values, the arm has 7 joints (got [0.1, 0.1])");
  EXPECT_EQ(message([](json& d) { d["controller_model"]["params"] = "paper"; }),
            "exp.json: controller_model.params: must be a URDF arm, as the plant is (got \"paper\")");
  EXPECT_EQ(message([](json& d) { d["plant"]["friction"] = {{"viscous", {0.1, 0.2}}}; }),
            "exp.json: plant.friction.viscous: has 2 values, the arm has 7 joints (got [0.1, 0.2])");
  EXPECT_EQ(message([](json& d) { d["plant"]["payload"] = {{"mass", -1}, {"com", {0, 0, 0}}}; }),
            "exp.json: plant.payload.mass: must be in [0, 10000] (got -1)");
  EXPECT_EQ(message([](json& d) { d["loop"] = {{"position_noise", json::array({1e-4, 1e-4})}}; }),
            "exp.json: loop.position_noise: has 2 values, the arm has 7 joints (got [0.0001, 0.0001])");
  const std::string bad_urdf = message([](json& d) { d["plant"]["params"]["urdf"] = "<robot name='x'>"; });
  EXPECT_EQ(bad_urdf.rfind("exp.json: plant.params: ", 0),
            0u) << bad_urdf;
  // a path fitted to the UR5's reach, and an orientation the numerical IK does not hold
  json doc = base;
  doc["reference"]["path"]["scale_with_reach"] = true;
  EXPECT_EQ(prepare_error(doc, file),
            "exp.json: reference.path.scale_with_reach: applies to UR parameter sets only (give a URDF arm's "
            "lengths as they are) (got true)");
  // gains with another arm's joint count
  Gains six = paper_gains("smc-erl");
  six.set("K1", (Vec6() << 1, 2, 3, 4, 5, 6).finished());
  const PreparedExperiment px(shortened("panda-circle-uniform", 0.1), "p");
  Trace tr;
  EXPECT_THROW(simulate(px, six, tr), InputError);
}

}  // namespace
}  // namespace smctune
