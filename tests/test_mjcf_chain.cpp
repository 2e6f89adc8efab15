// chain_to_mjcf (docs/CHAIN.md "MJCF of a chain"): the MJCF of every shipped URDF arm (the Panda,
// the iiwa 14, the Gen3) and of the paper's UR5 as a Chain (chain_from_dh) compiles in MuJoCo 2.2.2,
// and at 200 seeded states per arm, as loaded and with armature and friction added, MuJoCo's mass
// matrix (mj_fullM after mj_forward), bias forces (qfrc_bias = C dq + G), forward dynamics (qacc,
// the torque in qfrc_applied, the motors at ctrl 0), passive forces (-damping dq), link frames and
// tool site agree with the chain kernels to 1e-7 (issue #20's bar for MuJoCo). Error measure:
// max |MuJoCo - kernel| / max(1, max |kernel|) per quantity. MuJoCo's friction loss is a
// constraint, not the kernels' model, so it is disabled for the comparison (its value is checked in
// the model). Also: one torque motor per joint and no servo, a filter actuator with a lag, hostile
// names escaped, friction, armature, ranges, gravity and the options landing in mjModel.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dh_robot.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/mjcf_chain.hpp"
#include "smctune/mujoco.hpp"
#include "smctune/urdf.hpp"

namespace smctune {
namespace {

constexpr double kTol = 1e-7;  // issue #20: MuJoCo against the kernels
constexpr int kStates = 200;   // per case (the issue asks for >= 100)

template <class A, class B>
double rel_err(const Eigen::MatrixBase<A>& mujoco, const Eigen::MatrixBase<B>& kernel) {
  return (mujoco - kernel).cwiseAbs().maxCoeff() / std::max(1.0, kernel.cwiseAbs().maxCoeff());
}
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

// ---- the arms ----------------------------------------------------------------------------------

/// The paper's UR5 as a UrdfRobot (dh_robot.hpp).
UrdfRobot ur5_paper() { return dh_robot(resolve_robot_params("paper")); }

struct Arm {
  std::string label;
  UrdfRobot robot;
};

std::vector<Arm> arms() {
  std::vector<Arm> out;
  for (const char* name : {"panda", "iiwa14", "gen3"})
    out.push_back({name, load_urdf(data_dir() + "/robots/" + name + ".urdf")});
  out.push_back({"ur5 (paper, DH)", ur5_paper()});
  return out;
}

/// The arm with armature and friction on every joint (the shipped URDFs have none, or little).
UrdfRobot with_armature_and_friction(UrdfRobot r) {
  for (int k = 0; k < r.chain.dof(); ++k) {
    r.chain.joints[static_cast<std::size_t>(k)].armature = 0.1 + 0.02 * k;
    r.friction.viscous[k] = 0.5 + 0.1 * k;
    r.friction.coulomb[k] = 0.3 + 0.05 * k;
  }
  return r;
}

// ---- MuJoCo ------------------------------------------------------------------------------------

/// MJCF text compiled by MuJoCo from memory, owned. (MujocoModel compiles 6-joint arms only: it
/// checks for the UR plant's 6 hinges, so the 7-joint arms go through this.)
class Compiled {
 public:
  explicit Compiled(const std::string& xml) {
    install_mujoco_handlers();  // a MuJoCo error is an exception, a warning is kept, nothing printed
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "chain.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) == 0) {
      std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
      char error[1000] = "";
      try {
        m_ = mj_loadXML(file, vfs.get(), error, sizeof error);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
      if (error_.empty()) error_ = error;
    }
    mj_deleteVFS(vfs.get());
  }
  ~Compiled() {
    if (m_) mj_deleteModel(m_);
  }
  Compiled(const Compiled&) = delete;
  Compiled& operator=(const Compiled&) = delete;
  const mjModel* m() const { return m_; }
  const std::string& error() const { return error_; }  ///< MuJoCo's error or warning (empty: none)

 private:
  mjModel* m_ = nullptr;
  std::string error_;
};

int joint_id(const mjModel* m, const UrdfRobot& r, int k) {
  return mj_name2id(m, mjOBJ_JOINT, r.chain.joints[static_cast<std::size_t>(k)].name.c_str());
}

/// The quantities compared, the columns of against_kernels' errors.
const char* const kQuantities[] = {"mass matrix", "C dq + G", "forward dynamics", "passive", "link frames", "tool site"};
constexpr int kQuantityCount = 6;
using Errors = Eigen::Matrix<double, kStates, kQuantityCount>;  ///< error of each quantity at each state

/// MuJoCo's dynamics of `m0` (the MJCF of `robot`) against the chain kernels at `kStates` seeded
/// states within the joint limits ([-pi, pi] for a continuous joint): the error per state and quantity.
Errors against_kernels(const UrdfRobot& robot, const mjModel* m0) {
  const int n = robot.chain.dof();
  Errors err = Errors::Constant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(m0->nv, n);
  EXPECT_EQ(m0->nq, n);
  if (m0->nv != n || m0->nq != n) return err;
  // MuJoCo's friction loss is a constraint (solver-dependent), not the kernels' -coulomb sign(dq)
  mjModel* m = mj_copyModel(nullptr, m0);
  m->opt.disableflags |= mjDSBL_FRICTIONLOSS;
  mjData* d = mj_makeData(m);
  for (int k = 0; k < n; ++k) {  // joint k is chain joint k: qpos, dof and body k+1 in order
    const int j = joint_id(m, robot, k);
    EXPECT_EQ(j, k);
    EXPECT_EQ(m->jnt_qposadr[j], k);
    EXPECT_EQ(m->jnt_dofadr[j], k);
    EXPECT_EQ(m->jnt_bodyid[j], k + 1);
  }
  const ChainModel model(robot.chain);
  ChainWorkspace ws;
  ChainFrames frames;
  std::mt19937_64 rng(2027);
  std::vector<double> full(static_cast<std::size_t>(n * n));
  for (int s = 0; s < kStates; ++s) {
    VecN q(n), dq(n), tau(n);
    for (int k = 0; k < n; ++k) {
      const double lo = robot.limits.position_min[k], hi = robot.limits.position_max[k];
      q[k] = std::isfinite(lo) && std::isfinite(hi) ? uniform(rng, lo, hi) : uniform(rng, -kPi, kPi);
      dq[k] = uniform(rng, -2, 2);
      tau[k] = uniform(rng, -20, 20);
    }
    mj_resetData(m, d);  // ctrl = 0
    for (int k = 0; k < n; ++k) {
      d->qpos[k] = q[k];
      d->qvel[k] = dq[k];
      d->qfrc_applied[k] = tau[k];
    }
    mj_forward(m, d);
    EXPECT_EQ(d->nefc, 0);
    mj_fullM(m, full.data(), d->qM);
    MatN M(n, n);
    VecN bias(n), qacc(n), passive(n), actuator(n);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) M(r, c) = full[static_cast<std::size_t>(r * n + c)];
      bias[r] = d->qfrc_bias[r];
      qacc[r] = d->qacc[r];
      passive[r] = d->qfrc_passive[r];
      actuator[r] = d->qfrc_actuator[r];
    }
    EXPECT_EQ(actuator.cwiseAbs().maxCoeff(), 0) << "the motors at ctrl 0 push";
    const VecN damping = -robot.friction.viscous.cwiseProduct(dq);
    err(s, 0) = rel_err(M, mass_matrix(model, ws, q));
    err(s, 1) = rel_err(bias, nonlinear_effects(model, ws, q, dq));
    err(s, 2) = rel_err(qacc, forward_dynamics(model, ws, q, dq, tau + damping));
    err(s, 3) = rel_err(passive, damping);
    forward_kinematics(model, ws, q, frames);
    double e = 0;
    for (int k = 0; k < n; ++k) {
      const Pose& L = frames.links[static_cast<std::size_t>(k)];
      e = std::max(e, rel_err(Vec3(d->xpos + 3 * (k + 1)), L.translation()));
      e = std::max(e, rel_err(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * (k + 1)),
                              L.linear()));
    }
    err(s, 4) = e;
    const int site = mj_name2id(m, mjOBJ_SITE, "tool");
    const Pose T = tool_pose(model, ws, q);
    err(s, 5) = std::max(rel_err(Vec3(d->site_xpos + 3 * site), T.translation()),
                         rel_err(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site),
                                 T.linear()));
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return err;
}

/// Prints the worst error of each quantity over the states and checks it against kTol.
void report(const std::string& label, const Errors& err) {
  EXPECT_TRUE(err.allFinite()) << label << ": a NaN or an infinity";
  for (int c = 0; c < kQuantityCount; ++c) {
    int s = 0;
    const double worst = err.col(c).maxCoeff(&s);
    std::printf("[ mjcf     ] %-40s %-17s worst %.3e at state %d of %d (tol %.0e)\n", label.c_str(), kQuantities[c],
                worst, s, kStates, kTol);
    EXPECT_LE(worst, kTol) << label << ": " << kQuantities[c] << " at state " << s;
  }
}

// ---- the tests ---------------------------------------------------------------------------------

TEST(mjcf_chain, EveryArmsMjcfAgreesWithTheChainKernelsInMujoco) {
  for (const Arm& arm : arms())
    for (const bool extras : {false, true}) {
      const UrdfRobot robot = extras ? with_armature_and_friction(arm.robot) : arm.robot;
      const std::string label = arm.label + (extras ? " +armature +friction" : "");
      SCOPED_TRACE(label);
      const Compiled mj(chain_to_mjcf(robot));
      ASSERT_NE(mj.m(), nullptr) << mj.error();
      EXPECT_EQ(mj.error(), "") << "MuJoCo's compiler warned";
      report(label, against_kernels(robot, mj.m()));
    }
}

TEST(mjcf_chain, TheUr5sMjcfCompilesThroughMujocoModelAndAgreesThere) {
  const UrdfRobot robot = with_armature_and_friction(ur5_paper());
  const MujocoModel mm(chain_to_mjcf(robot), MujocoOptions{}, "ur5");
  EXPECT_EQ(mm.compiler_warning(), "");
  EXPECT_GE(mm.tool_site(), 0);
  report("ur5 via MujocoModel", against_kernels(robot, mm.model()));
}

TEST(mjcf_chain, EachJointGetsOneTorqueMotorAndNoServo) {
  for (const Arm& arm : arms()) {
    SCOPED_TRACE(arm.label);
    const UrdfRobot& r = arm.robot;
    const int n = r.chain.dof();
    const std::string xml = chain_to_mjcf(r);
    for (const char* servo : {"<position", "<velocity", "<intvelocity", "<general", "<cylinder", "<muscle"})
      EXPECT_EQ(xml.find(servo), std::string::npos) << servo;
    int motors = 0;
    for (std::size_t at = xml.find("<motor "); at != std::string::npos; at = xml.find("<motor ", at + 1)) ++motors;
    EXPECT_EQ(motors, n);
    const Compiled mj(xml);
    ASSERT_NE(mj.m(), nullptr) << mj.error();
    const mjModel* m = mj.m();
    ASSERT_EQ(m->nu, n);
    EXPECT_EQ(m->na, 0);
    for (int i = 0; i < n; ++i) {
      SCOPED_TRACE("actuator " + std::to_string(i));
      EXPECT_EQ(mj_id2name(m, mjOBJ_ACTUATOR, i), "motor" + std::to_string(i + 1));
      EXPECT_EQ(m->actuator_trntype[i], mjTRN_JOINT);
      EXPECT_EQ(m->actuator_trnid[2 * i], joint_id(m, r, i));
      EXPECT_EQ(m->actuator_dyntype[i], mjDYN_NONE);
      EXPECT_EQ(m->actuator_gaintype[i], mjGAIN_FIXED);
      EXPECT_EQ(m->actuator_gainprm[mjNGAIN * i], 1);
      EXPECT_EQ(m->actuator_biastype[i], mjBIAS_NONE);  // a position servo has an affine bias -kp q
      for (int p = 0; p < mjNBIAS; ++p) EXPECT_EQ(m->actuator_biasprm[mjNBIAS * i + p], 0);
      EXPECT_EQ(m->actuator_gear[6 * i], 1);
      for (int g = 1; g < 6; ++g) EXPECT_EQ(m->actuator_gear[6 * i + g], 0);
      EXPECT_EQ(m->actuator_ctrllimited[i], 1);
      EXPECT_EQ(m->actuator_ctrlrange[2 * i], -r.limits.effort[i]);
      EXPECT_EQ(m->actuator_ctrlrange[2 * i + 1], r.limits.effort[i]);
    }
  }
}

TEST(mjcf_chain, AnActuatorLagMakesFilterActuatorsInstead) {
  MujocoOptions o;
  o.actuator_time_constant = 0.004;
  const UrdfRobot r = load_urdf(data_dir() + "/robots/panda.urdf");
  const std::string xml = chain_to_mjcf(r, o);
  EXPECT_EQ(xml.find("<motor"), std::string::npos);
  const Compiled mj(xml);
  ASSERT_NE(mj.m(), nullptr) << mj.error();
  const mjModel* m = mj.m();
  ASSERT_EQ(m->nu, 7);
  EXPECT_EQ(m->na, 7);
  for (int i = 0; i < m->nu; ++i) {
    EXPECT_EQ(m->actuator_dyntype[i], mjDYN_FILTER);
    EXPECT_EQ(m->actuator_dynprm[mjNDYN * i], 0.004);
    EXPECT_EQ(m->actuator_gainprm[mjNGAIN * i], 1);
    EXPECT_EQ(m->actuator_biastype[i], mjBIAS_NONE);
    EXPECT_EQ(m->actuator_ctrlrange[2 * i + 1], r.limits.effort[i]);
  }
}

TEST(mjcf_chain, AnInfiniteEffortLeavesTheMotorUnlimited) {
  UrdfRobot r = ur5_paper();
  r.limits.effort[2] = std::numeric_limits<double>::infinity();
  r.limits.position_min[2] = -std::numeric_limits<double>::infinity();  // a continuous joint
  r.limits.position_max[2] = std::numeric_limits<double>::infinity();
  const MujocoModel mm(chain_to_mjcf(r), MujocoOptions{}, "ur5");
  EXPECT_EQ(mm.model()->actuator_ctrllimited[2], 0);
  EXPECT_EQ(mm.model()->actuator_ctrllimited[1], 1);
  EXPECT_EQ(mm.model()->jnt_range[4], 0);  // no range written
  EXPECT_EQ(mm.model()->jnt_range[5], 0);
}

TEST(mjcf_chain, FrictionArmatureRangesGravityAndOptionsLandInTheModel) {
  MujocoOptions o;
  o.timestep = 5e-4;
  o.integrator = MujocoIntegrator::euler;
  for (const Arm& arm : arms()) {
    SCOPED_TRACE(arm.label);
    UrdfRobot r = with_armature_and_friction(arm.robot);
    r.chain.gravity = Vec3(0.3, -0.2, -9.7);
    const Compiled mj(chain_to_mjcf(r, o));
    ASSERT_NE(mj.m(), nullptr) << mj.error();
    const mjModel* m = mj.m();
    EXPECT_EQ(m->opt.timestep, 5e-4);
    EXPECT_EQ(m->opt.integrator, mjINT_EULER);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(m->opt.gravity[i], r.chain.gravity[i]);
    for (int g = 0; g < m->ngeom; ++g) {
      EXPECT_EQ(m->geom_contype[g], 0);
      EXPECT_EQ(m->geom_conaffinity[g], 0);
    }
    for (int k = 0; k < r.chain.dof(); ++k) {
      const ChainJoint& J = r.chain.joints[static_cast<std::size_t>(k)];
      SCOPED_TRACE(J.name);
      const int j = joint_id(m, r, k);
      ASSERT_GE(j, 0);
      const int v = m->jnt_dofadr[j];
      EXPECT_EQ(m->jnt_type[j], J.type == JointType::revolute ? mjJNT_HINGE : mjJNT_SLIDE);
      EXPECT_EQ(m->dof_armature[v], J.armature);
      EXPECT_EQ(m->dof_damping[v], r.friction.viscous[k]);
      EXPECT_EQ(m->dof_frictionloss[v], r.friction.coulomb[k]);
      EXPECT_EQ(m->jnt_limited[j], 0);
      const bool continuous = !std::isfinite(r.limits.position_min[k]);
      EXPECT_EQ(m->jnt_range[2 * j], continuous ? 0 : r.limits.position_min[k]);
      EXPECT_EQ(m->jnt_range[2 * j + 1], continuous ? 0 : r.limits.position_max[k]);
      // the body: named after the link, its mass and CoM as given, its tensor the chain's to round-off
      const int b = m->jnt_bodyid[j];
      EXPECT_EQ(mj_id2name(m, mjOBJ_BODY, b), J.link);
      EXPECT_EQ(m->body_mass[b], J.inertial.mass);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(m->body_ipos[3 * b + i], J.inertial.com[i]);
      const Mat3 R = Eigen::Quaterniond(m->body_iquat[4 * b], m->body_iquat[4 * b + 1], m->body_iquat[4 * b + 2],
                                        m->body_iquat[4 * b + 3]).toRotationMatrix();
      const Mat3 imported = R * Vec3(m->body_inertia + 3 * b).asDiagonal() * R.transpose();
      const Mat3 given = J.inertial.rotation * J.inertial.inertia * J.inertial.rotation.transpose();
      EXPECT_LE((imported - given).cwiseAbs().maxCoeff() / given.cwiseAbs().maxCoeff(), 1e-14);
    }
  }
}

TEST(mjcf_chain, HostileNamesAreEscapedAndStillCompile) {
  UrdfRobot r = ur5_paper();
  r.name = "arm & <co> \"x\"";
  r.chain.joints[1].name = "j\"2\" <x> & 'y'";
  r.chain.joints[2].link = "</body><body name=\"evil\">";
  r.chain.joints[3].name = "line\nbreak";
  const std::string xml = chain_to_mjcf(r);
  EXPECT_EQ(xml.find("j\"2\""), std::string::npos);
  EXPECT_EQ(xml.find("</body><body"), std::string::npos);
  EXPECT_NE(xml.find("name=\"j&quot;2&quot; &lt;x&gt; &amp; &apos;y&apos;\""), std::string::npos);
  const MujocoModel mm(xml, MujocoOptions{}, "hostile");
  const mjModel* m = mm.model();
  EXPECT_EQ(m->nbody, 7);  // world + 6: no body smuggled in
  EXPECT_EQ(mj_name2id(m, mjOBJ_JOINT, "j\"2\" <x> & 'y'"), 1);
  EXPECT_EQ(mj_name2id(m, mjOBJ_BODY, "</body><body name=\"evil\">"), 3);
  EXPECT_EQ(mj_name2id(m, mjOBJ_BODY, "evil"), -1);
  EXPECT_EQ(mj_name2id(m, mjOBJ_JOINT, "line_break"), 3);  // a control character becomes '_'
  EXPECT_EQ(m->actuator_trnid[2 * 1], 1);                   // the motor found its joint by the escaped name
}

TEST(mjcf_chain, EmptyNamesGetTheirNumber) {
  UrdfRobot r = ur5_paper();
  r.chain.joints[0].name.clear();
  r.chain.joints[0].link.clear();
  const MujocoModel mm(chain_to_mjcf(r), MujocoOptions{}, "unnamed");
  EXPECT_EQ(mj_name2id(mm.model(), mjOBJ_JOINT, "joint1"), 0);
  EXPECT_EQ(mj_name2id(mm.model(), mjOBJ_BODY, "link1"), 1);
}

TEST(mjcf_chain, ABadRobotIsOneLineNamingTheJoint) {
  UrdfRobot r = ur5_paper();
  r.chain.joints[1].axis = Vec3(0, 0, 2);
  try {
    (void)chain_to_mjcf(r);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("joint joint2.axis: must be a unit vector"), std::string::npos) << e.what();
  }
  r = ur5_paper();
  r.limits.effort.resize(5);
  EXPECT_THROW((void)chain_to_mjcf(r), InputError);
  r = ur5_paper();
  r.friction.viscous[4] = -1;
  EXPECT_THROW((void)chain_to_mjcf(r), InputError);
}

}  // namespace
}  // namespace smctune
