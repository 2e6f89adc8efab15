// The closed loop: the SUNDIALS zero-order-hold loop against an independent fine-step RK4 loop,
// CTC on an exact model, determinism of seeds, divergence handling and experiment-file rejections.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iterator>
#include <random>

#include <nlohmann/json.hpp>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "experiment_error.hpp"
#include "smctune/detail/fixed_nvector.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/simulate.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

Experiment shipped(const std::string& name, double duration) {
  Experiment e = load_experiment(name);
  e.reference.duration = duration;
  return e;
}

/// The same loop as simulate(), written independently: classical RK4 with `substeps` steps per
/// control period on forward_dynamics, the controller sampled at t_k, the disturbance drawn per
/// period. Returns the plant states at every sample.
std::vector<Vec6> reference_loop(const PreparedExperiment& px, const Gains& gains, int substeps) {
  const Reference& ref = px.reference;
  auto ctrl = make_controller((*px.controller_model), gains);
  Disturbance dist(px.experiment.disturbance);
  Workspace ws;
  Vec6 q = ref.q[0] - px.initial_error, dq = ref.dq[0];
  std::vector<Vec6> qs;
  ControlInput in;
  ControlOutput out;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    qs.push_back(q);
    if (k + 1 == ref.size()) break;
    const Vec6 tau_d = px.experiment.disturbance.enabled ? dist.next() : Vec6::Zero();
    in.t = ref.t[k];
    in.q = q;
    in.dq = dq;
    in.q_d = ref.q[k];
    in.dq_d = ref.dq[k];
    in.qdd_d = ref.qdd[k];
    ctrl->compute(in, ref.dt, out);
    const Vec6 tau = out.tau + tau_d;
    const double h = ref.dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      auto f = [&](const Vec6& a, const Vec6& b) { return forward_dynamics((*px.plant), ws, a, b, tau); };
      const Vec6 k1q = dq, k1v = f(q, dq);
      const Vec6 k2q = dq + 0.5 * h * k1v, k2v = f(q + 0.5 * h * k1q, k2q);
      const Vec6 k3q = dq + 0.5 * h * k2v, k3v = f(q + 0.5 * h * k2q, k3q);
      const Vec6 k4q = dq + h * k3v, k4v = f(q + h * k3q, k4q);
      q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return qs;
}

double max_deviation(const Trace& tr, const std::vector<Vec6>& qs) {
  EXPECT_EQ(tr.size(), qs.size());
  double d = 0;
  for (std::size_t k = 0; k < std::min(tr.size(), qs.size()); ++k)
    d = std::max(d, (tr.q[k] - qs[k]).cwiseAbs().maxCoeff());
  return d;
}

}  // namespace

class ZohLoop : public ::testing::TestWithParam<const LawDescriptor*> {};

TEST_P(ZohLoop, MatchesAFineStepRk4Reference) {
  // 2 s of the uniform circle from the default initial error: the transient is the hard part.
  const PreparedExperiment px(shipped("circle-uniform", 2.0), "test");
  Trace tr;
  const SimResult r = simulate(px, paper_gains(*GetParam()), tr);
  ASSERT_EQ(r.status, RunStatus::completed) << r.reason;
  const double dev = max_deviation(tr, reference_loop(px, paper_gains(*GetParam()), 50));
  EXPECT_LT(dev, 1e-9) << "max |q - q_ref| over the run [rad]";
  std::printf("%s: max deviation from 50-substep RK4: %.3g rad\n", GetParam()->name, dev);
}

TEST_P(ZohLoop, MatchesTheReferenceWithADisturbanceAndAMismatchedPlant) {
  Experiment e = shipped("circle-disturbed", 1.0);
  e.plant.armature = Vec6::Constant(0.1);  // keeps the paper gains from diverging (see docs)
  e.plant.payload = Payload{0.5, Vec3(0, 0, 0.05)};
  const PreparedExperiment px(e, "test");
  Trace tr;
  const SimResult r = simulate(px, paper_gains(*GetParam()), tr);
  ASSERT_EQ(r.status, RunStatus::completed) << r.reason;
  EXPECT_LT(max_deviation(tr, reference_loop(px, paper_gains(*GetParam()), 50)), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Controllers, ZohLoop,
                         ::testing::ValuesIn(laws()),
                         [](const auto& p) {
                           std::string s = p.param->name;
                           for (char& c : s) c = c == '-' ? '_' : c;
                           return s;
                         });

namespace {

const Vec6 kQ0 = (Vec6() << 0, 1.9, 2.6, -1.57, 1.57, 0).finished();
const Vec6 kDq0 = (Vec6() << 0.1, -0.2, 0.3, 0.1, -0.1, 0.2).finished();

/// Gravity at kQ0 plus a bang-bang part M(kQ0) (+-a), its sign changing at every sample: about
/// 50 rad/s^2 on every joint, so one RK4 stage evaluated with the previous sample's torque would
/// move the state by about 1e-5 rad in a single period.
struct BangBang {
  Vec6 gravity, swing;
  explicit BangBang(const RobotModel& model) {
    Workspace ws;
    const Vec6 a = (Vec6() << 40, -50, 60, 45, -55, 50).finished();
    gravity = gravity_torque(model, ws, kQ0);
    swing = mass_matrix(model, ws, kQ0) * a;
  }
  Vec6 operator()(std::size_t k) const { return k % 2 == 0 ? Vec6(gravity + swing) : Vec6(gravity - swing); }
};

/// Classical RK4 written out by hand: `substeps` steps of (t1 - t0) / substeps under a held torque.
void hand_rk4(const RobotModel& model, Workspace& ws, double t0, double t1, int substeps,
              const Vec6& tau, Vec6& q, Vec6& dq) {
  const double h = (t1 - t0) / substeps;
  auto f = [&](const Vec6& a, const Vec6& b) { return forward_dynamics(model, ws, a, b, tau); };
  for (int s = 0; s < substeps; ++s) {
    const Vec6 k1q = dq, k1v = f(q, dq);
    const Vec6 k2q = dq + 0.5 * h * k1v, k2v = f(q + 0.5 * h * k1q, k2q);
    const Vec6 k3q = dq + 0.5 * h * k2v, k3v = f(q + 0.5 * h * k2q, k3q);
    const Vec6 k4q = dq + h * k3v, k4v = f(q + h * k3q, k4q);
    q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
}

}  // namespace

class HeldTorque : public ::testing::TestWithParam<int> {};

TEST_P(HeldTorque, EveryStageOfEveryStepUsesThisSamplesTorque) {
  // rk4 continues across samples without a restart; a stage that reused the previous sample's
  // torque (or a first stage carried over from the previous step) would fail both checks below.
  const int substeps = GetParam();
  const RobotModel model(resolve_robot_params("paper"));
  IntegratorOptions o;
  o.substeps = substeps;
  PlantIntegrator plant(model, o);
  const BangBang bang_bang(model);
  Workspace ws;
  Vec6 q = kQ0, dq = kDq0, q_ref = kQ0, dq_ref = kDq0;
  const double dt = 1e-3;
  double worst = 0;
  for (std::size_t k = 0; k < 500; ++k) {
    const long before = plant.rhs_evaluations();
    const double t0 = k * dt, t1 = (k + 1) * dt;
    ASSERT_TRUE(plant.advance(t0, t1, bang_bang(k), q, dq)) << plant.error();
    hand_rk4(model, ws, t0, t1, substeps, bang_bang(k), q_ref, dq_ref);
    // the first interval also evaluates f(t0, y0) once when ARKStep starts
    EXPECT_EQ(plant.rhs_evaluations() - before, 4 * substeps + (k == 0 ? 1 : 0)) << "period " << k;
    worst = std::max({worst, (q - q_ref).cwiseAbs().maxCoeff(), dt * (dq - dq_ref).cwiseAbs().maxCoeff()});
  }
  EXPECT_EQ(plant.restarts(), 1);
  EXPECT_LT(worst, 1e-12) << "max |q - q_rk4|, dt |dq - dq_rk4| [rad]";
  std::printf("bang-bang torque, %d substep(s): max deviation from hand-written RK4 %.3g rad\n",
              substeps, worst);
}

TEST_P(HeldTorque, ContinuingIsBitIdenticalToRestartingEveryPeriod) {
  // A fresh integrator per period restarts at every sample (ARKStepReset semantics, the loop as it
  // was); the restart-free path must give the same bits, not only the same digits.
  const RobotModel model(resolve_robot_params("paper"));
  IntegratorOptions o;
  o.substeps = GetParam();
  PlantIntegrator plant(model, o);
  const BangBang bang_bang(model);
  Vec6 q = kQ0, dq = kDq0, q_r = kQ0, dq_r = kDq0;
  for (std::size_t k = 0; k < 200; ++k) {
    const double t0 = k * 1e-3, t1 = (k + 1) * 1e-3;
    ASSERT_TRUE(plant.advance(t0, t1, bang_bang(k), q, dq)) << plant.error();
    PlantIntegrator fresh(model, o);
    ASSERT_TRUE(fresh.advance(t0, t1, bang_bang(k), q_r, dq_r)) << fresh.error();
    ASSERT_EQ(fresh.restarts(), 1);
    ASSERT_TRUE(q == q_r && dq == dq_r) << "period " << k;
  }
  EXPECT_EQ(plant.restarts(), 1);
}

INSTANTIATE_TEST_SUITE_P(Substeps, HeldTorque, ::testing::Values(1, 2));

TEST(HeldTorque, AStateOrTimeChangedFromOutsideRestartsTheIntegrator) {
  const RobotModel model(resolve_robot_params("paper"));
  PlantIntegrator plant(model, IntegratorOptions{});
  const BangBang bang_bang(model);
  Vec6 q = kQ0, dq = kDq0;
  ASSERT_TRUE(plant.advance(0, 1e-3, bang_bang(0), q, dq));
  ASSERT_TRUE(plant.advance(1e-3, 2e-3, bang_bang(1), q, dq));
  EXPECT_EQ(plant.restarts(), 1);
  auto expect_like_fresh = [&](double t0, double t1, Vec6 q_in, Vec6 dq_in) {
    PlantIntegrator fresh(model, IntegratorOptions{});
    Vec6 q_f = q_in, dq_f = dq_in;
    ASSERT_TRUE(fresh.advance(t0, t1, bang_bang(7), q_f, dq_f));
    ASSERT_TRUE(plant.advance(t0, t1, bang_bang(7), q_in, dq_in));
    EXPECT_TRUE(q_in == q_f && dq_in == dq_f);
    q = q_in;
    dq = dq_in;
  };
  Vec6 q_moved = q;
  q_moved[3] = std::nextafter(q_moved[3], 10.0);  // one ulp is a different state
  expect_like_fresh(2e-3, 3e-3, q_moved, dq);
  EXPECT_EQ(plant.restarts(), 2);
  Vec6 dq_moved = dq;
  dq_moved[0] += 0.5;
  expect_like_fresh(3e-3, 4e-3, q, dq_moved);
  EXPECT_EQ(plant.restarts(), 3);
  expect_like_fresh(10e-3, 11e-3, q, dq);  // a jump in time
  EXPECT_EQ(plant.restarts(), 4);
  expect_like_fresh(11e-3, 12e-3, q, dq);  // handed back unchanged: continues
  EXPECT_EQ(plant.restarts(), 4);
}

TEST(HeldTorque, AnIntervalThatNoStepEndsExactlyOnIsStoppedThereAndTheRunGoesOn) {
  // 0.000398702 + (0.00141431 - 0.000398702) != 0.00141431 in double: that interval needs the stop
  // time; the intervals after it (continued without a restart) must still equal a fresh integrator
  // each, bit for bit.
  const double t0 = 0.000398702, t1 = 0.00141431;
  ASSERT_NE(t0 + (t1 - t0), t1);
  const RobotModel model(resolve_robot_params("paper"));
  const BangBang bang_bang(model);
  PlantIntegrator plant(model, IntegratorOptions{});
  const double times[] = {0.0, t0, t1, t1 + 1e-3, t1 + 2e-3, t1 + 3e-3};
  Vec6 q = kQ0, dq = kDq0, q_r = kQ0, dq_r = kDq0;
  for (std::size_t k = 0; k + 1 < std::size(times); ++k) {
    ASSERT_TRUE(plant.advance(times[k], times[k + 1], bang_bang(k), q, dq)) << plant.error();
    PlantIntegrator fresh(model, IntegratorOptions{});
    ASSERT_TRUE(fresh.advance(times[k], times[k + 1], bang_bang(k), q_r, dq_r)) << fresh.error();
    ASSERT_TRUE(q == q_r && dq == dq_r) << "interval " << k;
  }
  EXPECT_EQ(plant.restarts(), 1);
}

TEST(HeldTorque, GivenModelTermsReplaceTheFirstRightHandSideWithTheSameBits) {
  // The control law's M(q) and C dq + G at the sample, on the plant's own model, stand in for the
  // first stage's; every other stage still computes its own.
  const RobotModel model(resolve_robot_params("paper"));
  const BangBang bang_bang(model);
  for (const IntegratorMethod method : {IntegratorMethod::rk4, IntegratorMethod::adaptive})
    for (int substeps : {1, 2}) {
      IntegratorOptions o;
      o.method = method;
      o.substeps = substeps;
      PlantIntegrator with(model, o), without(model, o);
      Workspace ws;
      Vec6 q = kQ0, dq = kDq0, q_r = kQ0, dq_r = kDq0;
      Mat6 M;
      Vec6 nle;
      for (std::size_t k = 0; k < 100; ++k) {
        const double t0 = k * 1e-3, t1 = (k + 1) * 1e-3;
        mass_matrix_and_nonlinear_effects(model, ws, q, dq, M, nle);
        ASSERT_TRUE(with.advance(t0, t1, bang_bang(k), q, dq, M, nle)) << with.error();
        ASSERT_TRUE(without.advance(t0, t1, bang_bang(k), q_r, dq_r)) << without.error();
        ASSERT_TRUE(q == q_r && dq == dq_r) << to_string(method) << ", period " << k;
      }
      EXPECT_EQ(with.rhs_evaluations(), without.rhs_evaluations());
      EXPECT_EQ(without.terms_reused(), 0);
      if (method == IntegratorMethod::rk4)  // stage 1 of each period, and f(t0, y0) at the start
        EXPECT_EQ(with.terms_reused(), 100 + 1);
      else
        EXPECT_GE(with.terms_reused(), 100);
    }
}

TEST(ClosedLoop, TheLawsModelTermsGoToThePlantOnlyWhenItIsTheSameModel) {
  EXPECT_TRUE(PreparedExperiment(shipped("circle-uniform", 0.1), "test").plant_is_controller_model);
  Experiment e = shipped("circle-uniform", 0.1);
  e.plant.armature = Vec6::Constant(0.1);
  EXPECT_FALSE(PreparedExperiment(e, "test").plant_is_controller_model);
  e = shipped("circle-uniform", 0.1);
  e.plant.mass_scale = 1.0 + 1e-15;
  EXPECT_FALSE(PreparedExperiment(e, "test").plant_is_controller_model);
}

TEST(HeldTorque, TheAdaptiveMethodRestartsAtEverySample) {
  // Dormand-Prince is first-same-as-last: its first stage would be the previous torque's last one.
  const RobotModel model(resolve_robot_params("paper"));
  IntegratorOptions o;
  o.method = IntegratorMethod::adaptive;
  PlantIntegrator plant(model, o);
  const BangBang bang_bang(model);
  Workspace ws;
  Vec6 q = kQ0, dq = kDq0, q_ref = kQ0, dq_ref = kDq0;
  for (std::size_t k = 0; k < 100; ++k) {
    ASSERT_TRUE(plant.advance(k * 1e-3, (k + 1) * 1e-3, bang_bang(k), q, dq)) << plant.error();
    hand_rk4(model, ws, k * 1e-3, (k + 1) * 1e-3, 50, bang_bang(k), q_ref, dq_ref);
  }
  EXPECT_EQ(plant.restarts(), 100);
  EXPECT_LT((q - q_ref).cwiseAbs().maxCoeff(), 1e-9);
}

namespace {

/// Every branch of the replaced operations (special coefficients, output aliasing an operand)
/// against N_V*_Serial on the same data, compared bit for bit, for vectors of kLen entries whose
/// operations `install` replaces.
void expect_the_bits_of_sundials_serial_ops(const int kLen, void (*install)(N_Vector)) {
  SUNContext ctx = nullptr;
  ASSERT_EQ(SUNContext_Create(nullptr, &ctx), 0);
  constexpr int kVecs = 6;
  N_Vector lib[kVecs], fix[kVecs];
  for (int i = 0; i < kVecs; ++i) {
    lib[i] = N_VNew_Serial(kLen, ctx);
    fix[i] = N_VNew_Serial(kLen, ctx);
  }
  install(fix[0]);
  for (int i = 1; i < kVecs; ++i) {  // clones inherit the operations
    N_VDestroy(fix[i]);
    fix[i] = N_VClone(fix[0]);
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3, 3);
  auto fill = [&] {
    for (int i = 0; i < kVecs; ++i)
      for (int j = 0; j < kLen; ++j) {
        double v = u(rng);
        if (j == 3) v = 0.0;
        if (j == 7) v = -0.0;
        if (j == 9) v *= 1e-300;
        NV_Ith_S(lib[i], j) = NV_Ith_S(fix[i], j) = v;
      }
  };
  auto same = [&](const char* what) {
    for (int i = 0; i < kVecs; ++i)
      ASSERT_EQ(std::memcmp(NV_DATA_S(lib[i]), NV_DATA_S(fix[i]), kLen * sizeof(double)), 0)
          << what << ", vector " << i;
  };
  const double cs[] = {1, -1, 0, 0.5, -0.5, 1.0 / 6, 2.5e-4, -3.75};
  for (double a : cs)
    for (double b : cs)
      for (int alias = 0; alias < 3; ++alias) {  // z distinct, z == x, z == y
        fill();
        const int z = alias == 0 ? 2 : (alias == 1 ? 0 : 1);
        N_VLinearSum(a, lib[0], b, lib[1], lib[z]);
        N_VLinearSum(a, fix[0], b, fix[1], fix[z]);
        same("N_VLinearSum");
      }
  for (double c : cs)
    for (int alias = 0; alias < 2; ++alias) {
      fill();
      N_VScale(c, lib[0], lib[alias == 0 ? 1 : 0]);
      N_VScale(c, fix[0], fix[alias == 0 ? 1 : 0]);
      same("N_VScale");
      N_VConst(c, lib[2]);
      N_VConst(c, fix[2]);
      same("N_VConst");
    }
  for (int k = 0; k < 20; ++k) {
    fill();
    const double a = N_VWrmsNorm(lib[0], lib[1]), b = N_VWrmsNorm(fix[0], fix[1]);
    ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "N_VWrmsNorm";
  }
  std::uniform_int_distribution<int> pick(0, static_cast<int>(std::size(cs)) - 1);
  for (int nvec = 1; nvec <= 5; ++nvec)
    for (int k = 0; k < 40; ++k)
      for (int alias = 0; alias < 2; ++alias) {  // z distinct or z == X[0]
        fill();
        double c[5];
        for (double& ci : c) ci = cs[pick(rng)];
        N_Vector xl[5], xf[5];
        for (int i = 0; i < nvec; ++i) {
          xl[i] = lib[i];
          xf[i] = fix[i];
        }
        const int z = alias == 0 ? 5 : 0;
        ASSERT_EQ(N_VLinearCombination(nvec, c, xl, lib[z]), 0);
        ASSERT_EQ(N_VLinearCombination(nvec, c, xf, fix[z]), 0);
        same("N_VLinearCombination");
      }
  for (int i = 0; i < kVecs; ++i) {
    N_VDestroy(lib[i]);
    N_VDestroy(fix[i]);
  }
  SUNContext_Free(&ctx);
}

}  // namespace

TEST(FixedLengthVectorOps, GiveTheBitsOfSundialsSerialOnes) {
  expect_the_bits_of_sundials_serial_ops(12, detail::use_fixed_length_ops);
  SUNContext ctx = nullptr;
  ASSERT_EQ(SUNContext_Create(nullptr, &ctx), 0);
  N_Vector other = N_VNew_Serial(13, ctx);
  EXPECT_THROW(detail::use_fixed_length_ops(other), std::logic_error);
  N_VDestroy(other);
  SUNContext_Free(&ctx);
}

TEST(FixedLengthVectorOps, OfAnyLengthGiveTheBitsOfSundialsSerialOnes) {
  // the state of six joints augmented by a tangent of 7 directions: 12 (1 + 7) entries
  expect_the_bits_of_sundials_serial_ops(96, detail::use_any_length_ops);
}

TEST(ClosedLoop, Rk4RunMakesFourRightHandSidesPerStepAndOneAtTheStart) {
  for (int substeps : {1, 2}) {
    Experiment e = shipped("circle-uniform", 0.5);
    e.sim.integrator.substeps = substeps;
    const PreparedExperiment px(e, "test");
    Trace tr;
    const SimResult r = simulate(px, paper_gains(smc_ierl_law()), tr);
    ASSERT_EQ(r.status, RunStatus::completed);
    const long periods = static_cast<long>(tr.size()) - 1;
    EXPECT_EQ(r.rhs_evaluations, 4 * substeps * periods + 1) << substeps << " substep(s)";
  }
}

TEST(ClosedLoop, AdaptiveIntegratorAgreesWithFixedStepRk4) {
  Experiment e = shipped("circle-uniform", 1.0);
  Trace a, b;
  const PreparedExperiment fixed(e, "test");
  e.sim.integrator.method = IntegratorMethod::adaptive;
  const PreparedExperiment adaptive(e, "test");
  simulate(fixed, paper_gains(smc_ierl_law()), a);
  simulate(adaptive, paper_gains(smc_ierl_law()), b);
  double d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, (a.q[k] - b.q[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(d, 1e-9);
}

TEST(ClosedLoop, ContinuousCtcOnAnExactModelFromZeroErrorStaysAtIntegrationTolerance) {
  // CTC evaluated inside every RK4 stage (continuous-time control) on a plant equal to its model:
  // M qdd + n = M (qdd_d + Kp e + Kd de + Ki int e) + n, so from e(0) = 0 the error stays at the
  // integrator's tolerance. The reference is analytic, q_d = q0 + A sin(w t), so it is exactly
  // consistent between samples.
  const RobotModel model(resolve_robot_params("paper"));
  const Gains gains = paper_gains(ctc_law());
  const Vec6 kp = gains.for_joints("Kp", kDof), kd = gains.for_joints("Kd", kDof), ki = gains.for_joints("Ki", kDof);
  Workspace ws;
  Vec6 q0, A;
  q0 << 0, 1.9, 2.6, -1.57, 1.57, 0;
  A << 0.3, 0.2, -0.25, 0.4, 0.3, 0.5;
  const double w = 2.0, h = 1e-3;
  auto ref = [&](double t, Vec6& qd, Vec6& vd, Vec6& ad) {
    qd = q0 + A * std::sin(w * t);
    vd = A * (w * std::cos(w * t));
    ad = A * (-w * w * std::sin(w * t));
  };
  Vec6 q, dq, a;
  ref(0, q, dq, a);
  Vec6 integral = Vec6::Zero();  // int e: integrated with the state (stays ~0)
  auto f = [&](double t, const Vec6& qq, const Vec6& vv, const Vec6& ie, Vec6& de_int) {
    Vec6 qd, vd, ad;
    ref(t, qd, vd, ad);
    de_int = qd - qq;
    const Vec6 v = ad + kp.cwiseProduct(qd - qq) + kd.cwiseProduct(vd - vv) + ki.cwiseProduct(ie);
    const Vec6 tau = mass_matrix(model, ws, qq) * v + nonlinear_effects(model, ws, qq, vv);
    return Vec6(forward_dynamics(model, ws, qq, vv, tau));
  };
  double worst = 0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * h;
    Vec6 i1, i2, i3, i4;
    const Vec6 k1q = dq, k1v = f(t, q, dq, integral, i1);
    const Vec6 k2q = dq + 0.5 * h * k1v,
               k2v = f(t + h / 2, q + 0.5 * h * k1q, k2q, integral + 0.5 * h * i1, i2);
    const Vec6 k3q = dq + 0.5 * h * k2v,
               k3v = f(t + h / 2, q + 0.5 * h * k2q, k3q, integral + 0.5 * h * i2, i3);
    const Vec6 k4q = dq + h * k3v, k4v = f(t + h, q + h * k3q, k4q, integral + h * i3, i4);
    q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    integral += h / 6 * (i1 + 2 * i2 + 2 * i3 + i4);
    Vec6 qd, vd, ad;
    ref(t + h, qd, vd, ad);
    worst = std::max(worst, (qd - q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10) << "rad";
  std::printf("continuous CTC, exact model: max joint error %.3g rad\n", worst);
}

TEST(ClosedLoop, SampledCtcErrorOnAnExactModelIsTheZeroOrderHoldAndShrinksWithThePeriod) {
  // Sampled at 1 ms, the torque is held while gravity and inertia change along the motion: a
  // genuine discretisation error of the controller, not of the integrator. It must vanish like dt.
  auto max_error = [](double dt) {
    Experiment e = shipped("circle-uniform", 2.0);
    e.initial_error.setZero();
    e.reference.dt = dt;
    const PreparedExperiment px(e, "test");
    Trace tr;
    const SimResult r = simulate(px, paper_gains(ctc_law()), tr);
    EXPECT_EQ(r.status, RunStatus::completed);
    return r.metrics.joint_max.maxCoeff();
  };
  const double e1 = max_error(1e-3), e2 = max_error(5e-4), e4 = max_error(2.5e-4);
  std::printf("sampled CTC, exact model: max joint error %.3g / %.3g / %.3g rad at 1 / 0.5 / 0.25 ms\n",
              e1, e2, e4);
  EXPECT_LT(e1, 1e-3);
  EXPECT_NEAR(e1 / e2, 2.0, 0.3);
  EXPECT_NEAR(e2 / e4, 2.0, 0.3);
}

TEST(ClosedLoop, SameSeedsGiveIdenticalRunsAndOtherSeedsDiffer) {
  Experiment e = shipped("circle-disturbed", 1.0);
  e.plant.armature = Vec6::Constant(0.1);
  e.reference.path.noise_amplitude = 0.02;
  const PreparedExperiment a(e, "test"), b(e, "test");
  Trace ta, tb;
  const SimResult ra = simulate(a, paper_gains(smc_ierl_law()), ta);
  const SimResult rb = simulate(b, paper_gains(smc_ierl_law()), tb);
  EXPECT_EQ(to_json(ra.metrics), to_json(rb.metrics));
  for (std::size_t k = 0; k < ta.size(); ++k) ASSERT_EQ(ta.q[k], tb.q[k]);

  Experiment e2 = e;
  e2.disturbance.seed = 2;
  const PreparedExperiment c(e2, "test");
  Trace tc;
  EXPECT_NE(simulate(c, paper_gains(smc_ierl_law()), tc).metrics.tool_rms, ra.metrics.tool_rms);
  Experiment e3 = e;
  e3.reference.path.noise_seed = 99;
  const PreparedExperiment d(e3, "test");
  EXPECT_NE(d.reference.q[500], a.reference.q[500]);
}

TEST(Disturbance, UniformDrawsAreScaledAndSeeded) {
  DisturbanceSpec s;
  s.enabled = true;
  Disturbance a(s), b(s);
  double mean = 0;
  for (int k = 0; k < 10000; ++k) {
    const Vec6 d = a.next();
    ASSERT_EQ(d, b.next());
    EXPECT_GE(d.minCoeff(), 0.0);
    EXPECT_LT(d.maxCoeff(), 0.5);
    mean += d.sum() / 60000;
  }
  EXPECT_NEAR(mean, 0.25, 0.005);
}

TEST(ClosedLoop, DivergenceEndsTheRunEarlyWithFiniteMetrics) {
  // The paper's gains cannot hold joint 6 (inertia ~1.3e-4 kg m^2) against 0.25 N m of mean
  // disturbance on this model: the run is flagged, not crashed, and no metric is NaN.
  const PreparedExperiment px(shipped("circle-disturbed", 10.0), "test");
  Trace tr;
  const SimResult r = simulate(px, paper_gains(smc_ierl_law()), tr);
  EXPECT_EQ(r.status, RunStatus::failed);
  EXPECT_NE(r.reason.find("joint 6"), std::string::npos) << r.reason;
  EXPECT_LT(r.t_end, 1.0);
  const std::string dumped = to_json(r.metrics).dump();
  EXPECT_EQ(dumped.find("null"), std::string::npos) << dumped;
}

TEST(ExperimentFile, RejectionsNameTheField) {
  const std::pair<std::function<void(json&)>, const char*> cases[] = {
      {[](json& d) { d["simulaton"] = json::object(); }, "simulaton"},
      {[](json& d) { d["simulation"]["integrator"] = "euler"; }, "simulation.integrator"},
      {[](json& d) { d["simulation"]["substeps"] = 0; }, "simulation.substeps"},
      {[](json& d) { d["simulation"]["speed_bound"] = -1; }, "simulation.speed_bound"},
      {[](json& d) { d["disturbance"]["distribution"] = "cauchy"; }, "disturbance.distribution"},
      {[](json& d) { d["disturbance"]["amplitude"] = -0.5; }, "disturbance.amplitude"},
      {[](json& d) { d["disturbance"]["seed"] = -3; }, "disturbance.seed"},
      {[](json& d) { d["plant"]["mass_scale"] = 0; }, "plant.mass_scale"},
      {[](json& d) { d["plant"]["params"] = "ur11"; }, "ur11"},  // ur10 is shipped now
      {[](json& d) { d["plant"]["payload"] = {{"mass", -1}, {"com", {0, 0, 0}}}; }, "payload.mass"},
      {[](json& d) { d["initial_error"] = {1, 2}; }, "initial_error"},
      {[](json& d) { d["metrics"]["tool_band"] = -1; }, "metrics.tool_band"},
      {[](json& d) { d["reference"]["path"]["radius"] = 2.0; }, "workspace"},
      {[](json& d) {
         d["reference"]["path"]["period"] = 0.5;
         d["reference"]["filter"]["cutoff_hz"] = 30;
       },
       "velocity limit"},
  };
  for (const auto& [edit, field] : cases) {
    const std::string msg = experiment_error(edit);
    EXPECT_NE(msg.find(field), std::string::npos) << field << " -> " << msg;
  }
}

TEST(ExperimentFile, EachUrArmsCircleIsScaledToItsReachAndEveryLawCompletesIt) {
  // data/experiments/circle-uniform-<arm>.json: plant and controller model are the arm, the circle
  // of circle-uniform is fitted with scale_with_reach (docs/MODEL.md), and every law's default
  // gains track it to the end
  for (const char* arm : {"ur3", "ur5e", "ur10", "ur10e"}) {
    const std::string name = std::string("circle-uniform-") + arm;
    SCOPED_TRACE(name);
    const Experiment e = load_experiment(name);
    EXPECT_EQ(e.name, name);
    EXPECT_EQ(e.plant.params, arm);
    EXPECT_EQ(e.controller_model.params, arm);
    EXPECT_TRUE(e.reference.path.scale_with_reach);
    const Experiment base = load_experiment("circle-uniform");
    Experiment same = e;  // otherwise circle-uniform
    same.name = base.name;
    same.description = base.description;
    ASSERT_TRUE(e.plant.set && e.controller_model.set);
    EXPECT_EQ(e.plant.set->name, arm);
    EXPECT_EQ(e.controller_model.set->name, arm);
    same.plant.params = same.controller_model.params = "paper";
    same.plant.set = base.plant.set;
    same.controller_model.set = base.controller_model.set;
    same.reference.path.scale_with_reach = false;
    EXPECT_EQ(to_json(same), to_json(base));

    const PreparedExperiment px(e, name);
    const double k = reach_scale((*px.controller_model));
    const Vec3 p0 = tool_pose((*px.controller_model), e.reference.q_start).translation();
    const Vec3 centre = p0 + k * e.reference.path.centre_offset;
    for (const Vec3& p : px.reference.p_path)
      ASSERT_NEAR((p - centre).norm(), k * e.reference.path.radius, 1e-12);
    for (const LawDescriptor* law : laws()) {
      Trace trace;
      const SimResult r = simulate(px, paper_gains(*law), trace);
      EXPECT_EQ(r.status, RunStatus::completed) << law->name << ": " << r.reason;
      EXPECT_DOUBLE_EQ(r.t_end, e.reference.duration) << law->name;
    }
  }
}

TEST(ExperimentFile, ShippedExperimentsRoundTripThroughJson) {
  for (const char* name : {"circle-uniform", "circle-disturbed", "circle-nonuniform",
                           "square-nonuniform"}) {
    const Experiment e = load_experiment(name);
    const Experiment back = experiment_from_json(to_json(e), "round trip");
    EXPECT_EQ(to_json(back), to_json(e)) << name;
  }
}
