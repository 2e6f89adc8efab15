// The inner loop allocates nothing: dynamics, the control laws and one integrator interval are run
// many times with the global operator new counted (C++ allocations; SUNDIALS' own C memory is made
// once, when the integrator is built), and a whole closed-loop run allocates as much for 1 s as
// for 2 s.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include <mujoco/mujoco.h>

#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/control.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"
#include "smctune/plant.hpp"
#include "smctune/simulate.hpp"
#include "smctune/urdf.hpp"

#include "alloc_counter.hpp"  // every C++ allocation of this binary counted

using namespace smctune;

TEST(InnerLoop, DynamicsControlAndIntegrationDoNotAllocate) {
  const RobotModel model(resolve_robot_params("paper"));
  Workspace ws;
  auto ctrl = make_controller(model, paper_gains(smc_ierl_law()));
  PlantIntegrator plant(model, IntegratorOptions{});
  ControlInput in;
  in.q << 0, 1.9, 2.6, -1.57, 1.57, 0;
  in.dq << 0.1, -0.2, 0.3, 0.1, -0.1, 0.2;
  in.q_d = in.q + Vec6::Constant(0.01);
  in.dq_d = in.dq;
  in.qdd_d.setConstant(0.5);
  ControlOutput out;
  Vec6 q = in.q, dq = in.dq, sink = Vec6::Zero();
  Mat6 M;
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) {
    sink += inverse_dynamics(model, ws, q, dq, in.qdd_d) + forward_dynamics(model, ws, q, dq, sink * 0);
    mass_matrix(model, ws, q, M);
    sink += gravity_torque(model, ws, q) + coriolis_torque(model, ws, q, dq);
    ctrl->compute(in, 1e-3, out);
    ASSERT_TRUE(plant.advance(k * 1e-3, (k + 1) * 1e-3, out.tau, q, dq)) << plant.error();
    sink.head<3>() += tool_position(model, q);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(sink.allFinite());
}

TEST(InnerLoop, TheChainsTangentKernelsDoNotAllocate) {
  // the Panda, 27 directions (four Jet passes, the last padded), with and without dA
  const ChainModel model(load_urdf(data_dir() + "/robots/panda.urdf").chain);
  ChainWorkspace ws;
  VecN q(7), dq(7), qdd(7);
  q << 0.1, -0.4, 0.3, -2.0, 0.2, 1.6, 0.7;
  dq << 0.5, -0.3, 0.2, 0.1, -0.6, 0.4, 0.9;
  qdd << 1, -2, 0.5, 0.3, -1, 2, 0.4;
  const TangentN dQ = TangentN::Constant(7, 27, 0.3), dV = TangentN::Constant(7, 27, -0.2),
                 dA = TangentN::Constant(7, 27, 0.1), none;
  TangentN dtau, dqdd;
  VecN tau;
  double sink = 0;
  const long before = g_allocations.load();
  for (int k = 0; k < 100; ++k) {
    inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, dA, dtau, &tau);
    sink += dtau(0, 26) + tau[0];
    inverse_dynamics_tangent(model, q, dq, qdd, dQ, dV, none, dtau);
    forward_dynamics_tangent(model, ws, q, dq, qdd, dQ, dV, dA, dqdd);
    sink += dtau(6, 0) + dqdd(3, 13);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(InnerLoop, EveryIntegratorPathDoesNotAllocate) {
  // rk4 with the control law's model terms, rk4 with two substeps (stop time), a restart forced
  // by a changed state, and the adaptive method (a restart every interval)
  const RobotModel model(resolve_robot_params("paper"));
  Workspace ws;
  IntegratorOptions two;
  two.substeps = 2;
  IntegratorOptions adaptive;
  adaptive.method = IntegratorMethod::adaptive;
  PlantIntegrator a(model, IntegratorOptions{}), b(model, two), c(model, adaptive);
  Vec6 q0, dq0;
  q0 << 0, 1.9, 2.6, -1.57, 1.57, 0;
  dq0 << 0.1, -0.2, 0.3, 0.1, -0.1, 0.2;
  const Vec6 tau = gravity_torque(model, ws, q0);
  Vec6 qa = q0, dqa = dq0, qb = q0, dqb = dq0, qc = q0, dqc = dq0;
  Mat6 M;
  Vec6 nle;
  const long before = g_allocations.load();
  for (int k = 0; k < 200; ++k) {
    const double t0 = k * 1e-3, t1 = (k + 1) * 1e-3;
    mass_matrix_and_nonlinear_effects(model, ws, qa, dqa, M, nle);
    ASSERT_TRUE(a.advance(t0, t1, tau, qa, dqa, M, nle)) << a.error();
    if (k == 100) dqb[0] += 1e-3;  // restart
    ASSERT_TRUE(b.advance(t0, t1, tau, qb, dqb)) << b.error();
    ASSERT_TRUE(c.advance(t0, t1, tau, qc, dqc)) << c.error();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(a.terms_reused(), 200 + 1);  // stage 1 of each period, and f(t0, y0) at the start
  EXPECT_EQ(b.restarts(), 2);
}

TEST(InnerLoop, AClosedLoopRunAllocatesNothingPerPeriod) {
  auto prepared = [](double duration) {
    Experiment e = load_experiment("circle-uniform");
    e.reference.duration = duration;
    // no steady window: the averaged power then comes from the run's one spectrum (a window's FFT is
    // one more per run, whose plan allocates by the factors of its length, not by the periods)
    e.sim.metrics.steady_after = 0;
    return std::make_unique<PreparedExperiment>(e, "test");
  };
  const auto one = prepared(1.0), two = prepared(2.0);
  for (const LawDescriptor* law : laws()) {
    const Gains gains = paper_gains(*law);
    Trace trace;
    simulate(*two, gains, trace);  // the trace's capacity, for both runs
    auto count = [&](const PreparedExperiment& px) {
      const long before = g_allocations.load();
      const SimResult r = simulate(px, gains, trace);
      EXPECT_EQ(r.status, RunStatus::completed);
      return g_allocations.load() - before;
    };
    const long n1 = count(*one), n2 = count(*two);
    EXPECT_EQ(n1, n2) << law->name << ": 1000 more periods, " << n2 - n1 << " more allocations";
  }
}

TEST(InnerLoop, ARealLoopRunAllocatesNothingPerPeriod) {
  // the ur-e-series loop: sensor, transport queue (allocated when the run starts), actuator state
  auto prepared = [](double duration) {
    Experiment e = load_experiment("circle-uniform-ur-e-series");
    e.reference.duration = duration;
    e.sim.metrics.steady_after = 0;  // as above
    e.loop->latency = 3e-3;          // a fractional latency too: two parts a period
    return std::make_unique<PreparedExperiment>(e, "test");
  };
  // 1,001 and 2,001 samples of 2 ms: spectra of 1,024 and 2,048 points, whose plans allocate alike
  const auto one = prepared(2.0), two = prepared(4.0);
  const Gains gains = paper_gains("smc-ierl");
  Trace trace;
  simulate(*two, gains, trace);
  auto count = [&](const PreparedExperiment& px) {
    const long before = g_allocations.load();
    EXPECT_EQ(simulate(px, gains, trace).status, RunStatus::completed);
    return g_allocations.load() - before;
  };
  const long n1 = count(*one), n2 = count(*two);
  EXPECT_EQ(n1, n2) << "1000 more periods, " << n2 - n1 << " more allocations";
}

TEST(InnerLoop, AUrdfArmsRunAllocatesNothingPerPeriod) {
  // the Panda on the generic kernels (VecN, fixed capacity), every law, under the FCI loop (sensor,
  // transport, rate limit, actuator lag): 2 s and 3 s runs allocate alike
  for (const LawDescriptor* law : laws()) {
    auto prepared = [](double duration) {
      Experiment e = load_experiment("panda-circle-uniform-fci");
      e.reference.duration = duration;
      e.sim.metrics.steady_after = 0;  // as above
      return std::make_unique<PreparedExperiment>(e, "test");
    };
    const auto one = prepared(2.0), two = prepared(3.0);
    const Gains gains = paper_gains(*law);
    Trace trace;
    simulate(*two, gains, trace);
    auto count = [&](const PreparedExperiment& px) {
      const long before = g_allocations.load();
      EXPECT_EQ(simulate(px, gains, trace).status, RunStatus::completed) << law->name;
      return g_allocations.load() - before;
    };
    const long n1 = count(*one), n2 = count(*two);
    EXPECT_EQ(n1, n2) << law->name << ": 1000 more periods, " << n2 - n1 << " more allocations";
  }
}

// The MuJoCo plant: MuJoCo's own allocations (mju_malloc, counted through its hook) and ours, per
// period none; a closed-loop run on MuJoCo allocates as much for 1 s as for 2 s.
namespace {
std::atomic<long> g_mujoco_allocations{0};
void* counting_mju_malloc(std::size_t n) {
  ++g_mujoco_allocations;
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}
void plain_free(void* p) { std::free(p); }
}  // namespace

TEST(InnerLoop, TheMujocoPlantAllocatesNothingPerPeriod) {
  mju_user_malloc = &counting_mju_malloc;  // before the model and data exist: one allocator for all
  mju_user_free = &plain_free;
  {
    const RobotModel model(resolve_robot_params("paper"));
    Workspace ws;
    for (MujocoIntegrator integrator :
         {MujocoIntegrator::euler, MujocoIntegrator::rk4, MujocoIntegrator::implicit}) {
      MujocoOptions o;
      o.integrator = integrator;
      o.timestep = 2.5e-4;
      const MujocoModel mm(model.params(), o, Where("test", "plant"));
      MujocoPlant plant(mm);
      Vec6 q = paper_initial_configuration(), dq = Vec6::Zero();
      const Vec6 tau = gravity_torque(model, ws, q);
      const long before = g_allocations.load(), mj_before = g_mujoco_allocations.load();
      for (int k = 0; k < 500; ++k)
        ASSERT_TRUE(plant.advance(k * 1e-3, (k + 1) * 1e-3, tau, q, dq)) << plant.error();
      EXPECT_EQ(g_allocations.load() - before, 0) << to_string(integrator);
      EXPECT_EQ(g_mujoco_allocations.load() - mj_before, 0) << to_string(integrator);
    }
    auto prepared = [](double duration) {
      Experiment e = load_experiment("circle-uniform-mujoco");
      e.reference.duration = duration;
      // no steady window: the averaged power then comes from the run's one spectrum (a window's FFT is
    // one more per run, whose plan allocates by the factors of its length, not by the periods)
    e.sim.metrics.steady_after = 0;
      return std::make_unique<PreparedExperiment>(e, "test");
    };
    const auto one = prepared(1.0), two = prepared(2.0);
    const Gains gains = paper_gains(smc_ierl_law());
    Trace trace;
    simulate(*two, gains, trace);
    auto count = [&](const PreparedExperiment& px) {
      const long before = g_allocations.load() + g_mujoco_allocations.load();
      EXPECT_EQ(simulate(px, gains, trace).status, RunStatus::completed);
      return g_allocations.load() + g_mujoco_allocations.load() - before;
    };
    const long n1 = count(*one), n2 = count(*two);
    EXPECT_EQ(n1, n2) << "1000 more periods on MuJoCo, " << n2 - n1 << " more allocations";
  }
  mju_user_malloc = nullptr;
  mju_user_free = nullptr;
}
