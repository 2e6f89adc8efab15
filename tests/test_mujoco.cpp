// MuJoCo 2.2.2 as a third, independent check of the model (after the hand derivations and Orocos
// KDL) and as a second plant engine (docs/MODEL.md "MJCF", docs/SIMULATION.md "Plant engines").
//
// The MJCF of every shipped parameter set compiles in MuJoCo; at 1000 random states per set, with
// and without payload and armature, MuJoCo's mass matrix (mj_fullM), bias forces (qfrc_bias) and
// forward dynamics (qacc, with the torque in qfrc_applied) agree with ours to 1e-9 relative, and the
// site "tool" with our flange pose. The test calls MuJoCo itself; our code only writes the MJCF.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "experiment_error.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/cost.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"
#include "smctune/simulate.hpp"

namespace smctune {
namespace {

using nlohmann::json;

constexpr int kStates = 1000;

// |ours - MuJoCo|_inf / |ours|_inf
template <class A, class B>
double rel_err(const Eigen::MatrixBase<A>& ours, const Eigen::MatrixBase<B>& mj) {
  return (ours - mj).cwiseAbs().maxCoeff() / std::max(1e-300, ours.cwiseAbs().maxCoeff());
}

RobotParams variant(const std::string& set, bool payload_and_armature) {
  RobotParams p = resolve_robot_params(set);
  if (payload_and_armature) {
    p.payload = Payload{0.8, Vec3(0.01, -0.02, 0.05)};
    p.armature = (Vec6() << 0.1, 0.1, 0.1, 0.05, 0.05, 0.02).finished();
  }
  return p;
}

struct Sample {
  Mat6 M;
  Vec6 bias, qacc;
  Vec3 site;
  Mat3 site_rot;
};

Sample mujoco_at(const MujocoModel& mm, mjData* d, const Vec6& q, const Vec6& dq, const Vec6& tau) {
  const mjModel* m = mm.model();
  for (int i = 0; i < kDof; ++i) {
    d->qpos[i] = q[i];
    d->qvel[i] = dq[i];
    d->qfrc_applied[i] = tau[i];
  }
  mj_forward(m, d);
  Sample s;
  double full[kDof * kDof];
  mj_fullM(m, full, d->qM);
  for (int r = 0; r < kDof; ++r)
    for (int c = 0; c < kDof; ++c) s.M(r, c) = full[r * kDof + c];
  for (int i = 0; i < kDof; ++i) {
    s.bias[i] = d->qfrc_bias[i];
    s.qacc[i] = d->qacc[i];
  }
  const int site = mm.tool_site();
  for (int k = 0; k < 3; ++k) s.site[k] = d->site_xpos[3 * site + k];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s.site_rot(r, c) = d->site_xmat[9 * site + 3 * r + c];
  return s;
}

/// Every parameter set in data/robots/ (a new file is checked without editing the test).
std::vector<std::string> shipped_sets() {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(data_dir() + "/robots"))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

// ---- the MJCF -------------------------------------------------------------------------------------

TEST(Mjcf, EveryShippedSetCompilesInMujocoWithAToolSite) {
  for (const std::string& set : shipped_sets())
    for (bool extra : {false, true}) {
      RobotParams p = variant(set, extra);
      if (extra) {
        p.friction.viscous.setConstant(0.5);
        p.friction.coulomb.setConstant(1.0);
      }
      for (MujocoIntegrator integrator :
           {MujocoIntegrator::euler, MujocoIntegrator::rk4, MujocoIntegrator::implicit}) {
        MujocoOptions o;
        o.integrator = integrator;
        o.timestep = 2.5e-4;
        const MujocoModel mm(p, o, Where(set, "plant"));
        const mjModel* m = mm.model();
        EXPECT_EQ(m->nq, 6);
        EXPECT_EQ(m->nv, 6);
        EXPECT_EQ(m->nu, 6);
        EXPECT_EQ(m->nbody, extra ? 8 : 7) << "world, 6 links" << (extra ? ", payload" : "");
        EXPECT_GE(mm.tool_site(), 0);
        EXPECT_EQ(m->opt.timestep, 2.5e-4);
        EXPECT_EQ(m->opt.integrator, static_cast<int>(integrator));
        for (int k = 0; k < 3; ++k) EXPECT_EQ(m->opt.gravity[k], p.gravity[k]);
        for (int i = 0; i < kDof; ++i) {
          EXPECT_EQ(m->jnt_limited[i], 0);
          EXPECT_EQ(m->dof_armature[i], p.armature[i]);
          EXPECT_EQ(m->dof_damping[i], p.friction.viscous[i]);
          EXPECT_EQ(m->dof_frictionloss[i], p.friction.coulomb[i]);
          EXPECT_EQ(m->jnt_range[2 * i], p.position_min[i]);
          EXPECT_EQ(m->jnt_range[2 * i + 1], p.position_max[i]);
          EXPECT_EQ(m->actuator_ctrlrange[2 * i + 1], p.torque_limit[i]);
          EXPECT_EQ(m->body_mass[i + 1], p.links[i].mass);
        }
        for (int g = 0; g < m->ngeom; ++g) {
          EXPECT_EQ(m->geom_contype[g], 0);
          EXPECT_EQ(m->geom_conaffinity[g], 0);
        }
        EXPECT_TRUE(m->opt.disableflags & mjDSBL_CONTACT);
        EXPECT_TRUE(mm.compiler_warning().empty()) << mm.compiler_warning();
      }
    }
}

TEST(Mjcf, NamesAreEscapedAndNumbersKeepTheirBits) {
  RobotParams p = resolve_robot_params("paper");
  p.name = "a<b>&\"c\"";
  p.links[2].com[0] = 0.1 + 1e-17 * 3;  // not a short decimal
  const MujocoModel mm(p, {}, Where("test", "plant"));
  EXPECT_NE(mm.mjcf().find("smctune-a&lt;b&gt;&amp;&quot;c&quot;"), std::string::npos);
  EXPECT_EQ(mm.model()->body_mass[3], p.links[2].mass);
}

TEST(Mjcf, AModelMujocoRejectsIsOneLineNamingTheField) {
  RobotParams p = resolve_robot_params("paper");
  p.links[5].mass = 1e-20;  // valid for us (> 0), below MuJoCo's mjMINVAL for a moving body
  p.links[5].inertia = Mat3::Identity() * 1e-20;
  try {
    const MujocoModel mm(p, {}, Where("tiny.json", "plant"));
    FAIL() << "MuJoCo accepted a massless link";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("tiny.json: plant: MuJoCo rejected the model: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("(got parameter set \"paper\")"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_THROW(MujocoModel("<mujoco><worldbody><body></mujoco>", {}, "broken.xml"), InputError);
}

TEST(Mjcf, MujocoErrorsBecomeExceptionsNotAnExit) {
  install_mujoco_handlers();
  EXPECT_THROW(mju_error("raised by the test"), std::runtime_error);
}

// ---- the dynamics cross-check ------------------------------------------------------------------

TEST(MujocoCrossCheck, MassMatrixBiasForwardDynamicsAndToolSiteAgreeAtRandomStates) {
  double worst_M = 0, worst_bias = 0, worst_qacc = 0, worst_site = 0, worst_rot = 0;
  for (const std::string& set : shipped_sets())
    for (bool extra : {false, true}) {
      const RobotModel model(variant(set, extra));
      const MujocoModel mm(model.params(), {}, Where(set, "plant"));
      mjData* d = mj_makeData(mm.model());
      ASSERT_NE(d, nullptr);
      Workspace ws;
      std::mt19937_64 rng(extra ? 7 : 3);
      auto u = [&](double lo, double hi) { return lo + (hi - lo) * uniform01(rng); };
      double eM = 0, eb = 0, ea = 0, es = 0, er = 0;
      for (int k = 0; k < kStates; ++k) {
        Vec6 q, dq, tau;
        for (int i = 0; i < kDof; ++i) {
          q[i] = u(-kPi, kPi);
          dq[i] = u(-3, 3);
          tau[i] = u(-1, 1) * model.params().torque_limit[i] * 0.3;
        }
        const Sample s = mujoco_at(mm, d, q, dq, tau);
        Mat6 M;
        Vec6 nle;
        mass_matrix_and_nonlinear_effects(model, ws, q, dq, M, nle);
        const Vec6 qdd = forward_dynamics(model, ws, q, dq, tau);
        const Pose T = tool_pose(model, q);
        eM = std::max(eM, rel_err(M, s.M));
        eb = std::max(eb, rel_err(nle, s.bias));
        ea = std::max(ea, rel_err(qdd, s.qacc));
        es = std::max(es, (T.translation() - s.site).norm());
        er = std::max(er, (T.linear() - s.site_rot).cwiseAbs().maxCoeff());
      }
      mj_deleteData(d);
      std::printf("%-11s %-22s worst relative: M %.2e, C dq + G %.2e, qacc %.2e; site %.2e m, "
                  "rotation %.2e\n",
                  set.c_str(), extra ? "payload + armature" : "as shipped", eM, eb, ea, es, er);
      EXPECT_LT(eM, 1e-9) << set << (extra ? " with payload and armature" : "");
      EXPECT_LT(eb, 1e-9) << set << (extra ? " with payload and armature" : "");
      EXPECT_LT(ea, 1e-9) << set << (extra ? " with payload and armature" : "");
      EXPECT_LT(es, 1e-12) << set;
      EXPECT_LT(er, 1e-12) << set;
      worst_M = std::max(worst_M, eM);
      worst_bias = std::max(worst_bias, eb);
      worst_qacc = std::max(worst_qacc, ea);
      worst_site = std::max(worst_site, es);
      worst_rot = std::max(worst_rot, er);
    }
  RecordProperty("worst_M", std::to_string(worst_M));
  RecordProperty("worst_bias", std::to_string(worst_bias));
  RecordProperty("worst_qacc", std::to_string(worst_qacc));
  RecordProperty("worst_site", std::to_string(worst_site));
}

// ---- the MuJoCo plant in the closed loop -----------------------------------------------------------

Experiment on_mujoco(Experiment e, MujocoIntegrator integrator, double timestep) {
  e.plant.engine = PlantEngine::mujoco;
  e.plant.mujoco.integrator = integrator;
  e.plant.mujoco.timestep = timestep;
  return e;
}

Experiment shortened(const char* name, double duration) {
  Experiment e = load_experiment(name);
  e.reference.duration = duration;
  e.sim.metrics.steady_after = std::min(e.sim.metrics.steady_after, duration / 2);
  return e;
}

struct Pair {
  SimResult ours, mj;
  double max_q_diff = 0;  // max over samples and joints of |q_ours - q_mujoco| [rad]
};

Pair run_both(const Experiment& e, const Experiment& m, const LawDescriptor& law) {
  const PreparedExperiment a(e, "test"), b(m, "test");
  EXPECT_FALSE(a.mujoco);
  EXPECT_TRUE(b.mujoco);
  Trace ta, tb;
  Pair p;
  p.ours = simulate(a, paper_gains(law), ta);
  p.mj = simulate(b, paper_gains(law), tb);
  for (std::size_t k = 0; k < std::min(ta.size(), tb.size()); ++k)
    p.max_q_diff = std::max(p.max_q_diff, (ta.q[k] - tb.q[k]).cwiseAbs().maxCoeff());
  return p;
}

class MujocoLoop : public ::testing::TestWithParam<const LawDescriptor*> {};

// circle-uniform, 2 s (the convergence phase and the start of the circle), paper gains: MuJoCo's
// RK4 with 10 steps per period against our RK4 with one. Measured: joints within 1.1e-11 rad, tool
// RMS within 5.5e-12 relative (docs/SIMULATION.md); bounds 1e-9 rad and 1e-6 relative.
TEST_P(MujocoLoop, Rk4WithSmallStepsAgreesWithOursOnCircleUniform) {
  const Experiment e = shortened("circle-uniform", 2.0);
  const Pair p = run_both(e, on_mujoco(e, MujocoIntegrator::rk4, 1e-4), *GetParam());
  ASSERT_EQ(p.ours.status, RunStatus::completed);
  ASSERT_EQ(p.mj.status, RunStatus::completed) << p.mj.reason;
  const double rel = std::abs(p.mj.metrics.tool_rms / p.ours.metrics.tool_rms - 1);
  std::printf("%-8s rk4 1e-4: tool RMS ours %.9f mm, MuJoCo %.9f mm (%.2e relative), max |dq| %.2e rad, "
              "%ld MuJoCo steps\n", GetParam()->name, 1e3 * p.ours.metrics.tool_rms,
              1e3 * p.mj.metrics.tool_rms, rel, p.max_q_diff, p.mj.rhs_evaluations);
  EXPECT_LT(p.max_q_diff, 1e-9);
  EXPECT_LT(rel, 1e-6);
  EXPECT_EQ(p.mj.rhs_evaluations, 10 * 2000);  // 2000 periods
}

// The other integrators at the control period itself: Euler (semi-implicit) and implicit are first
// order, so they differ more (docs/SIMULATION.md gives the measured figures; bounds 5 % of the RMS).
TEST_P(MujocoLoop, EulerAndImplicitAtOneMillisecondStayClose) {
  const Experiment e = shortened("circle-uniform", 2.0);
  for (MujocoIntegrator integrator :
       {MujocoIntegrator::rk4, MujocoIntegrator::euler, MujocoIntegrator::implicit}) {
    const Pair p = run_both(e, on_mujoco(e, integrator, 1e-3), *GetParam());
    ASSERT_EQ(p.mj.status, RunStatus::completed) << p.mj.reason;
    const double rel = std::abs(p.mj.metrics.tool_rms / p.ours.metrics.tool_rms - 1);
    std::printf("%-8s %-8s 1e-3: tool RMS ours %.6f mm, MuJoCo %.6f mm (%.2e relative), max |dq| %.2e "
                "rad\n", GetParam()->name, to_string(integrator), 1e3 * p.ours.metrics.tool_rms,
                1e3 * p.mj.metrics.tool_rms, rel, p.max_q_diff);
    EXPECT_LT(rel, integrator == MujocoIntegrator::rk4 ? 1e-6 : 0.05) << to_string(integrator);
  }
}

INSTANTIATE_TEST_SUITE_P(Controllers, MujocoLoop,
                         ::testing::ValuesIn(laws()),
                         [](const auto& param_info) {
                           std::string n = param_info.param->name;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(MujocoLoop, ADivergingRunFailsWithAReasonAndFiniteMetrics) {
  // group 2 with the paper gains loses joint 6 within 40 ms on either engine
  const Experiment e = shortened("circle-disturbed", 1.0);
  const Pair p = run_both(e, on_mujoco(e, MujocoIntegrator::rk4, 1e-3), smc_ierl_law());
  EXPECT_EQ(p.ours.status, RunStatus::failed);
  EXPECT_EQ(p.mj.status, RunStatus::failed);
  EXPECT_NE(p.mj.reason.find("joint 6"), std::string::npos) << p.mj.reason;
  EXPECT_EQ(p.mj.t_end, p.ours.t_end);
  EXPECT_EQ(to_json(p.mj.metrics).dump().find("null"), std::string::npos);
}

TEST(MujocoLoop, AMixedEngineScenarioSetGivesTheSameBitsForOneAndTwoThreads) {
  std::vector<ScenarioSpec> specs(4);
  specs[0].experiment = "circle-uniform";
  specs[1].experiment = "circle-uniform-mujoco";
  specs[2].experiment = "circle-disturbed";
  specs[3].experiment = "circle-disturbed";
  ModelSpec plant;
  plant.engine = PlantEngine::mujoco;
  plant.mujoco.integrator = MujocoIntegrator::euler;
  plant.armature = Vec6::Constant(0.1);
  specs[3].plant = plant;
  for (ScenarioSpec& s : specs) {
    s.duration = 0.5;
    s.steady_after = 0.25;
  }
  const ScenarioSet one(specs, CostWeights{}, Aggregation::mean, "test", 1),
      two(specs, CostWeights{}, Aggregation::mean, "test", 2);
  Gains g = paper_gains(smc_erl_law());
  g.set("K2", 0.5);
  const std::vector<Gains> batch = {paper_gains(smc_ierl_law()), g};
  const auto a = one.evaluate(batch), b = two.evaluate(batch);
  for (std::size_t c = 0; c < batch.size(); ++c) {
    EXPECT_EQ(to_json(a[c]).dump(), to_json(b[c]).dump()) << "candidate " << c;
    // the MuJoCo scenarios differ from ours (other engine), but not by much where both complete
    EXPECT_NE(a[c].scenarios[1].label, a[c].scenarios[0].label);
  }
  EXPECT_NE(a[0].scenarios[3].label.find("/mujoco-euler@0.001s"), std::string::npos)
      << a[0].scenarios[3].label;
}

// ---- experiment and job input ----------------------------------------------------------------


TEST(MujocoInput, BadEngineKeysAreOneLineNamingTheFieldAndTheValue) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["plant"]["engine"] = "bullet"; },
       "exp.json: plant.engine: unknown plant engine (valid: smctune, mujoco) (got \"bullet\")"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["integrator"] = "implicitfast";
       },
       "exp.json: plant.integrator: is not in MuJoCo 2.2.2 (valid: euler, rk4, implicit) (got "
       "\"implicitfast\")"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["integrator"] = "verlet";
       },
       "exp.json: plant.integrator: unknown MuJoCo integrator (valid: euler, rk4, implicit) (got "
       "\"verlet\")"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["timestep"] = 0.0003;
       },
       "exp.json: plant.timestep: must divide the control period (0.001 s) to 1e-9 relative (got "
       "0.0003)"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["timestep"] = 0.002;
       },
       "exp.json: plant.timestep: must divide the control period (0.001 s) to 1e-9 relative (got "
       "0.002)"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["timestep"] = -1e-4;
       },
       "exp.json: plant.timestep: must be in (0, 1] (got -0.0001)"},
      {[](json& d) {
         d["plant"]["engine"] = "mujoco";
         d["plant"]["timestep"] = 1e-9;
       },
       "exp.json: plant.timestep: gives more than 100000 MuJoCo steps per control period (0.001 s) "
       "(got 1e-09)"},
      {[](json& d) { d["plant"]["timestep"] = 1e-4; },
       "exp.json: plant.timestep: applies to engine \"mujoco\" only (ours takes "
       "simulation.integrator and substeps) (got 0.0001)"},
      {[](json& d) { d["controller_model"]["engine"] = "mujoco"; },
       "exp.json: controller_model.engine: only the plant has an engine (the controller's model is "
       "ours) (got \"mujoco\")"},
      {[](json& d) { d["plant"]["friction"] = {{"viscous", -1}}; },
       "exp.json: plant.friction.viscous[0]: must be in [0, 10000] (got -1)"},
      {[](json& d) { d["plant"]["friction"] = {{"coulomb_velocity", 0}}; },
       "exp.json: plant.friction.coulomb_velocity: must be in (0, 1000] (got 0)"},
      {[](json& d) { d["plant"]["friction"] = {{"dry", 1}}; }, "exp.json: plant.friction.dry: unknown key"},
  };
  for (const auto& [edit, expected] : cases) {
    const std::string msg = experiment_error(edit, "exp.json: ");
    EXPECT_NE(msg.find(expected), std::string::npos) << "expected: " << expected << "\n     got: " << msg;
  }
}

TEST(MujocoInput, AModelMujocoRejectsFailsThePreparedExperiment) {
  RobotParams p = resolve_robot_params("paper");
  p.links[5].mass = 1e-20;
  p.links[5].inertia = Mat3::Identity() * 1e-20;
  const std::string file = testing::TempDir() + "/tiny-link.json";
  write_file_atomic(file, to_json(p).dump());
  json doc = read_json_file(data_dir() + "/experiments/circle-uniform-mujoco.json");
  doc["plant"]["params"] = file;
  doc["controller_model"]["params"] = "paper";
  try {
    const PreparedExperiment px(experiment_from_json(doc, "exp.json"), "exp.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("exp.json: plant: MuJoCo rejected the model: ", 0), 0u)
        << e.what();
  }
}

TEST(MujocoInput, EngineKeysRoundTripThroughJsonAndOursWritesNone) {
  const Experiment e = load_experiment("circle-uniform-mujoco");
  EXPECT_EQ(e.plant.engine, PlantEngine::mujoco);
  EXPECT_EQ(e.plant.mujoco.integrator, MujocoIntegrator::rk4);
  EXPECT_EQ(e.plant.mujoco.timestep, 1e-4);
  const json j = to_json(e);
  EXPECT_EQ(j["plant"]["engine"], "mujoco");
  EXPECT_EQ(to_json(experiment_from_json(j, "round trip")), j);
  const json ours = to_json(load_experiment("circle-uniform"));
  EXPECT_FALSE(ours["plant"].contains("engine")) << ours["plant"].dump();
  EXPECT_FALSE(ours["plant"].contains("friction")) << ours["plant"].dump();
}

// ---- joint friction on both engines -------------------------------------------------------------

// With gravity off and q = (0, q2, q3, -(q2 + q3), pi/2, q6), z5 is perpendicular to z0 .. z4, so
// M(q) couples joint 6 to no other joint (M_i6 = Izz6 z_{i-1}.z5 = 0: link 6's centre of mass is on
// its axis and Ixx = Iyy); spinning joint 6 alone then makes no Coriolis torque, and joint 6 obeys
// I w' = -b w - Fc tanh(w / v0) exactly, with I = Izz6 + armature, while joints 1-5 stay at rest.
RobotParams spinning_wrist(double viscous, double coulomb, double v0) {
  RobotParams p = resolve_robot_params("paper");
  p.gravity.setZero();
  p.friction.viscous[5] = viscous;
  p.friction.coulomb[5] = coulomb;
  p.friction.coulomb_velocity = v0;
  return p;
}

const Vec6 kWristQ = (Vec6() << 0, -1.2, 1.6, -0.4, kPi / 2, 0).finished();
constexpr double kW0 = 2.0;  // initial speed of joint 6 [rad/s]

// joint 6's speed and the largest speed of joints 1-5, every period over `periods` periods
template <class PlantT>
std::vector<std::pair<double, double>> spin(PlantT& plant, int periods) {
  Vec6 q = kWristQ, dq = Vec6::Zero();
  dq[5] = kW0;
  std::vector<std::pair<double, double>> out;
  for (int k = 0; k < periods; ++k) {
    EXPECT_TRUE(plant.advance(k * 1e-3, (k + 1) * 1e-3, Vec6::Zero(), q, dq)) << plant.error();
    out.emplace_back(dq[5], dq.head<5>().cwiseAbs().maxCoeff());
  }
  return out;
}

TEST(Friction, ViscousFrictionDecaysASpinningWristExponentiallyOnBothEngines) {
  const double b = 2e-4;
  const RobotModel model(spinning_wrist(b, 0, 0.01));
  const double I = model.params().links[5].inertia(2, 2), rate = b / I;  // 1.51 /s
  PlantIntegrator ours(model, IntegratorOptions{});
  MujocoOptions rk4;
  rk4.timestep = 1e-4;
  MujocoOptions euler;
  euler.integrator = MujocoIntegrator::euler;
  const MujocoModel m_rk4(model.params(), rk4, Where("test", "plant")),
      m_euler(model.params(), euler, Where("test", "plant"));
  MujocoPlant p_rk4(m_rk4), p_euler(m_euler);
  const auto a = spin(ours, 1000), c = spin(p_rk4, 1000), e = spin(p_euler, 1000);
  double err_ours = 0, err_rk4 = 0, err_euler = 0, others = 0;
  for (int k = 0; k < 1000; ++k) {
    const double w = kW0 * std::exp(-rate * (k + 1) * 1e-3);
    err_ours = std::max(err_ours, std::abs(a[k].first / w - 1));
    err_rk4 = std::max(err_rk4, std::abs(c[k].first / w - 1));
    err_euler = std::max(err_euler, std::abs(e[k].first / w - 1));
    others = std::max({others, a[k].second, c[k].second, e[k].second});
  }
  std::printf("viscous, relative to w0 exp(-b t / I) over 1 s: ours rk4 %.2e, MuJoCo rk4 1e-4 %.2e, "
              "MuJoCo Euler 1e-3 %.2e; joints 1-5 at most %.2e rad/s\n",
              err_ours, err_rk4, err_euler, others);
  EXPECT_LT(err_ours, 1e-10);
  EXPECT_LT(err_rk4, 1e-10);
  EXPECT_LT(err_euler, 2e-3);  // first order (MuJoCo's Euler integrates damping implicitly)
  EXPECT_LT(others, 1e-12);
}

TEST(Friction, CoulombFrictionStopsASpinningWristOnBothEngines) {
  // Fc / I = 1.51 rad/s^2: joint 6 stops after about 1.3 s. Ours: the smooth law, exactly
  // sinh(w / v0) = sinh(w0 / v0) exp(-Fc t / (I v0)). MuJoCo: frictionloss, a soft constraint whose
  // force is Fc while the joint slides (w = w0 - Fc t / I), which holds it near rest afterwards.
  const double Fc = 2e-4, v0 = 0.05;
  const RobotModel model(spinning_wrist(0, Fc, v0));
  const double I = model.params().links[5].inertia(2, 2);
  PlantIntegrator ours(model, IntegratorOptions{});
  MujocoOptions rk4;
  rk4.timestep = 1e-4;
  const MujocoModel mm(model.params(), rk4, Where("test", "plant"));
  MujocoPlant mj(mm);
  const auto a = spin(ours, 2000), c = spin(mj, 2000);
  double err_ours = 0, err_sliding = 0, rest = 0, others = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = (k + 1) * 1e-3;
    const double smooth = v0 * std::asinh(std::sinh(kW0 / v0) * std::exp(-Fc * t / (I * v0)));
    err_ours = std::max(err_ours, std::abs(a[k].first - smooth));
    const double sliding = kW0 - Fc * t / I;
    if (sliding > 0.2) err_sliding = std::max(err_sliding, std::abs(c[k].first - sliding));
    if (t > 1.6) rest = std::max(rest, std::abs(c[k].first));
    others = std::max({others, a[k].second, c[k].second});
  }
  std::printf("coulomb: ours against the smooth law %.2e rad/s; MuJoCo against w0 - Fc t / I while "
              "sliding %.2e rad/s, |w| after 1.6 s at most %.2e rad/s\n", err_ours, err_sliding, rest);
  EXPECT_LT(err_ours, 1e-8);
  EXPECT_LT(err_sliding, 1e-4);
  EXPECT_LT(rest, 1e-3);
  EXPECT_LT(others, 1e-9);
}

TEST(Friction, AFallingArmWithViscousFrictionAgreesOnBothEngines) {
  RobotParams p = resolve_robot_params("paper");
  p.armature.setConstant(0.1);
  p.friction.viscous << 2, 2, 1, 0.5, 0.5, 0.2;
  const RobotModel model(p);
  PlantIntegrator ours(model, IntegratorOptions{});
  MujocoOptions rk4;
  rk4.timestep = 1e-4;
  const MujocoModel mm(p, rk4, Where("test", "plant"));
  MujocoPlant mj(mm);
  Vec6 qa = paper_initial_configuration(), dqa = Vec6::Zero(), qb = qa, dqb = dqa;
  double diff = 0;
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(ours.advance(k * 1e-3, (k + 1) * 1e-3, Vec6::Zero(), qa, dqa)) << ours.error();
    ASSERT_TRUE(mj.advance(k * 1e-3, (k + 1) * 1e-3, Vec6::Zero(), qb, dqb)) << mj.error();
    diff = std::max(diff, (qa - qb).cwiseAbs().maxCoeff());
  }
  std::printf("falling arm with viscous friction, 0.5 s: max |q_ours - q_MuJoCo| %.2e rad (moved %.2f "
              "rad)\n", diff, (qa - paper_initial_configuration()).norm());
  EXPECT_LT(diff, 1e-9);
  EXPECT_GT((qa - paper_initial_configuration()).norm(), 0.1);
}

TEST(Friction, AControllerWhoseModelHasTheFrictionCompensatesIt) {
  Experiment e = shortened("circle-uniform", 2.0);
  FrictionSpec f;
  f.viscous.setConstant(0.02);
  f.coulomb.setConstant(0.01);
  f.coulomb_velocity = 0.05;
  Experiment with = e, known = e;
  with.plant.friction = f;
  known.plant.friction = f;
  known.controller_model.friction = f;
  Trace tr;
  const Gains g = paper_gains(ctc_law());
  const SimResult none = simulate(PreparedExperiment(e, "test"), g, tr);
  const SimResult unknown = simulate(PreparedExperiment(with, "test"), g, tr);
  const SimResult compensated = simulate(PreparedExperiment(known, "test"), g, tr);
  std::printf("CTC, circle-uniform 2 s, steady RMS: frictionless %.4f mm, friction unknown %.4f mm, "
              "compensated %.4f mm\n", 1e3 * none.metrics.tool_steady_rms,
              1e3 * unknown.metrics.tool_steady_rms, 1e3 * compensated.metrics.tool_steady_rms);
  EXPECT_GT(unknown.metrics.tool_steady_rms, 2 * none.metrics.tool_steady_rms);
  EXPECT_LT(std::abs(compensated.metrics.tool_steady_rms / none.metrics.tool_steady_rms - 1), 0.1);
}

}  // namespace
}  // namespace smctune
