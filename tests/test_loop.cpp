// The real loop (loop.hpp): each element against an independent computation. Latency against a
// loop written here that feeds the plant older torques; quantisation against exact multiples;
// the actuator lag against 1 - exp(-t/T) and against RK4's own stability function; the rate limit,
// the velocity estimator and the noise against their formulas; off means off; thread-count
// independence; MuJoCo with the same loop; the averaged-power measure against a sinusoid; gain
// bounds that follow the period; and the profile's validation messages.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include <nlohmann/json.hpp>

#include "experiment_error.hpp"
#include "short_run.hpp"
#include "smctune/cost.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/gains_space.hpp"
#include "smctune/json_io.hpp"
#include "smctune/loop.hpp"
#include "smctune/simulate.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

SimResult run(const Experiment& e, const Gains& g, Trace& tr) {
  const PreparedExperiment px(e, "test");
  return simulate(px, g, tr);
}

/// An independent latency loop: the controller reads the exact state at t_k; the plant integrates,
/// on our engine, [t_k, t_k + f) with the command of sample k - n - 1 and [t_k + f, t_{k+1}) with
/// that of k - n (L = n h + f), the gravity torque at q(0) before any. Returns the states.
std::vector<Vec6> delayed_loop(const PreparedExperiment& px, const Gains& gains, int n, double f,
                               int first_steps = 1, int second_steps = 1) {
  const Reference& ref = px.reference;
  auto ctrl = make_controller((*px.controller_model), gains);
  PlantIntegrator plant((*px.plant), px.experiment.sim.integrator);
  Workspace ws;
  Vec6 q = ref.q[0] - px.initial_error, dq = ref.dq[0];
  const Vec6 hold = gravity_torque((*px.controller_model), ws, q);
  std::vector<Vec6> commands, qs;
  auto command = [&](long j) { return j < 0 ? hold : commands[static_cast<std::size_t>(j)]; };
  ControlInput in;
  ControlOutput out;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    qs.push_back(q);
    in.t = ref.t[k];
    in.q = q;
    in.dq = dq;
    in.q_d = ref.q[k];
    in.dq_d = ref.dq[k];
    in.qdd_d = ref.qdd[k];
    ctrl->compute(in, ref.dt, out);
    commands.push_back(out.tau);
    if (k + 1 == ref.size()) break;
    const long kk = static_cast<long>(k);
    if (f > 0) {
      plant.set_substeps(first_steps);
      EXPECT_TRUE(plant.advance(ref.t[k], ref.t[k] + f, command(kk - n - 1), q, dq));
      plant.set_substeps(second_steps);
      EXPECT_TRUE(plant.advance(ref.t[k] + f, ref.t[k + 1], command(kk - n), q, dq));
    } else {
      EXPECT_TRUE(plant.advance(ref.t[k], ref.t[k + 1], command(kk - n), q, dq));
    }
  }
  return qs;
}

template <class A, class B>
double max_state_difference(const A& a, const B& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) d = std::max(d, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return d;
}

}  // namespace

TEST(Loop, AnIdealProfileGivesTheBitsOfNoProfile) {
  const Gains g = paper_gains("smc-ierl");
  Experiment plain = short_run("circle-disturbed");
  Experiment ideal = plain;
  ideal.loop = load_loop_profile("ideal");
  ideal.loop->rate_hz = 1000;  // the rate alone changes nothing
  Trace a, b;
  run(plain, g, a);
  run(ideal, g, b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_FALSE(b.real_loop);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.q[k], b.q[k]) << k;
    ASSERT_EQ(a.tau[k], b.tau[k]) << k;
  }
  EXPECT_EQ(trace_csv(a), trace_csv(b));
}

TEST(Loop, OnePeriodOfLatencyIsTheIdealLoopFedThePreviousTorque) {
  for (const char* law : {"ctc", "smc-ierl"}) {
    Experiment e = short_run("circle-uniform");
    e.loop = LoopProfile{};
    e.loop->latency = 1e-3;
    const PreparedExperiment px(e, "test");
    Trace tr;
    simulate(px, paper_gains(law), tr);
    EXPECT_TRUE(tr.real_loop);
    EXPECT_LE(max_state_difference(tr.q, delayed_loop(px, paper_gains(law), 1, 0)), 1e-12) << law;
    // and it is not the ideal loop
    Trace ideal;
    run(short_run("circle-uniform"), paper_gains(law), ideal);
    EXPECT_GT(max_state_difference(tr.q, ideal.q), 1e-6) << law;
  }
}

TEST(Loop, AFractionalLatencyHoldsTwoTorquesInAPeriod) {
  for (double latency : {0.5e-3, 2.25e-3}) {
    Experiment e = short_run("circle-uniform");
    e.loop = LoopProfile{};
    e.loop->latency = latency;
    const PreparedExperiment px(e, "test");
    Trace tr;
    simulate(px, paper_gains("smc-ierl"), tr);
    const int n = static_cast<int>(std::floor(latency / 1e-3));
    EXPECT_LE(max_state_difference(tr.q, delayed_loop(px, paper_gains("smc-ierl"), n, latency - n * 1e-3)), 1e-12)
        << latency;
    // the torque acting just after t_k is the older command: k - n - 1
    for (std::size_t k = static_cast<std::size_t>(n + 1); k < tr.size(); ++k) {
      ASSERT_EQ(tr.tau_applied[k], tr.tau[k - n - 1]) << k;
    }
  }
}

TEST(Loop, AFractionalLatencySharesThePeriodsSubstepsBetweenItsParts) {
  // 4 substeps, L = 1.25 periods: the first part (a quarter period) takes 1 step, the second 3
  Experiment e = short_run("circle-uniform");
  e.sim.integrator.substeps = 4;
  e.loop = LoopProfile{};
  e.loop->latency = 1.25e-3;
  const PreparedExperiment px(e, "test");
  Trace tr;
  const SimResult r = simulate(px, paper_gains("smc-ierl"), tr);
  EXPECT_LE(max_state_difference(tr.q, delayed_loop(px, paper_gains("smc-ierl"), 1, 0.25e-3, 1, 3)), 1e-12);
  // 4 RK4 steps of 4 right-hand sides a period, and the one the run's first restart adds
  EXPECT_EQ(r.rhs_evaluations, 4 * 4 * static_cast<long>(tr.size() - 1) + 1);
}

TEST(Loop, QuantisedPositionsAreExactMultiplesOfTheStep) {
  Experiment e = short_run("circle-uniform");
  e.loop = LoopProfile{};
  e.loop->encoder_bits = 12;
  const double step = 2 * kPi / 4096;
  Trace tr;
  run(e, paper_gains("smc-ierl"), tr);
  ASSERT_EQ(tr.q_m.size(), tr.size());
  double largest_error = 0;
  for (std::size_t k = 0; k < tr.size(); ++k)
    for (int i = 0; i < kDof; ++i) {
      // the reading is the double step * n for an integer n
      ASSERT_EQ(tr.q_m[k][i], step * std::round(tr.q_m[k][i] / step)) << k << " " << i;
      ASSERT_LE(std::abs(tr.q_m[k][i] - tr.q[k][i]), step / 2 * (1 + 1e-12)) << k << " " << i;
      largest_error = std::max(largest_error, std::abs(tr.q_m[k][i] - tr.q[k][i]));
      ASSERT_EQ(tr.dq_m[k][i], tr.dq[k][i]);  // a measured velocity without noise is exact
    }
  EXPECT_GT(largest_error, step / 4);  // the readings really are rounded
}

TEST(Loop, TheActuatorLagStepResponseIsFirstOrder) {
  // a unit torque step on joint 6 from a zero actuator state: tau_a(t) = 1 - exp(-t/T)
  const RobotModel model(resolve_robot_params("paper"));
  const double T = 0.004, h = 1e-3;
  Vec6 command = Vec6::Zero();
  command[5] = 1;
  for (int substeps : {1, 200}) {
    IntegratorOptions options;
    options.substeps = substeps;
    PlantIntegrator plant(model, options, T);
    Vec6 q = Vec6::Zero(), dq = Vec6::Zero(), tau_a = Vec6::Zero();
    // RK4's stability function on the linear lag: one step multiplies the error by R(-h_s / T)
    const double z = -h / substeps / T;
    const double R = 1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24;
    for (int k = 1; k <= 20; ++k) {
      ASSERT_TRUE(plant.advance_actuated((k - 1) * h, k * h, command, Vec6::Zero(), q, dq, tau_a, nullptr, nullptr));
      const double t = k * h, exact = 1 - std::exp(-t / T);
      if (substeps == 1) {
        EXPECT_NEAR(tau_a[5], 1 - std::pow(R, k), 1e-14) << k;
        EXPECT_LE(std::abs(tau_a[5] - exact), 1e-4) << k;  // RK4 at h/T = 1/4
      } else {
        EXPECT_NEAR(tau_a[5], exact, 1e-9) << k;
      }
      EXPECT_EQ(tau_a.head<5>(), Vec6::Zero().head<5>());
    }
  }
}

TEST(Loop, TheRateLimitBoundsEveryChangeOfTheAppliedTorque) {
  Experiment e = short_run("circle-uniform");
  e.loop = LoopProfile{};
  e.loop->torque_rate_limit = 1000;
  Trace tr;
  run(e, paper_gains("smc-erl"), tr);
  const PreparedExperiment px(e, "test");
  Workspace ws;
  const Vec6 hold = gravity_torque((*px.controller_model), ws, px.reference.q[0] - e.initial_error);
  bool limited = false;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const Vec6& previous = k ? tr.tau_applied[k - 1] : hold;
    const Vec6 change = tr.tau_applied[k] - previous;
    ASSERT_LE(change.cwiseAbs().maxCoeff(), 1000 * 1e-3 * (1 + 1e-12)) << k;
    // the limiter passes the command when it can, else moves by the full step towards it
    for (int i = 0; i < kDof; ++i) {
      const double wanted = tr.tau[k][i] - previous[i];
      if (std::abs(wanted) <= 1.0) {
        ASSERT_EQ(tr.tau_applied[k][i], tr.tau[k][i]);
      } else {
        ASSERT_NEAR(change[i], std::copysign(1.0, wanted), 1e-12);
        limited = true;
      }
    }
  }
  EXPECT_TRUE(limited);  // SMC-ERL's switching exceeds 1 N m per ms
}

TEST(Loop, TheVelocityEstimateIsTheFilteredBackwardDifference) {
  Experiment e = short_run("circle-uniform");
  e.loop = LoopProfile{};
  e.loop->encoder_bits = 16;
  e.loop->velocity = VelocitySource::difference;
  e.loop->velocity_cutoff_hz = 80;
  Trace tr;
  run(e, paper_gains("ctc"), tr);
  const double h = 1e-3, a = 1 - std::exp(-2 * kPi * 80 * h);
  Vec6 y = tr.dq[0];
  EXPECT_EQ(tr.dq_m[0], y);
  for (std::size_t k = 1; k < tr.size(); ++k) {
    y = y + a * ((tr.q_m[k] - tr.q_m[k - 1]) / h - y);
    ASSERT_LE((tr.dq_m[k] - y).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
}

TEST(Loop, SensorNoiseHasItsStandardDeviationAndItsOwnSeed) {
  Experiment e = short_run("circle-uniform", 2.0);
  e.loop = LoopProfile{};
  e.loop->position_noise = Vec6::Constant(1e-4);
  e.loop->velocity_noise = Vec6::Constant(1e-2);
  Trace tr;
  run(e, paper_gains("ctc"), tr);
  double sq = 0, sq_v = 0, sum = 0;
  const double n = static_cast<double>(tr.size()) * kDof;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    sq += (tr.q_m[k] - tr.q[k]).squaredNorm();
    sum += (tr.q_m[k] - tr.q[k]).sum();
    sq_v += (tr.dq_m[k] - tr.dq[k]).squaredNorm();
  }
  // 12,000 draws each: the sample standard deviation within 3 % (about 5 standard errors)
  EXPECT_NEAR(std::sqrt(sq / n), 1e-4, 3e-6);
  EXPECT_NEAR(std::sqrt(sq_v / n), 1e-2, 3e-4);
  EXPECT_LE(std::abs(sum / n), 5 * 1e-4 / std::sqrt(n));
  // the noise seed changes the readings, not the path's noise or the disturbance
  Experiment other = e;
  other.loop->noise_seed = 2;
  Trace tr2;
  run(other, paper_gains("ctc"), tr2);
  EXPECT_NE(tr.q_m[5], tr2.q_m[5]);
  EXPECT_EQ(tr.q_d[5], tr2.q_d[5]);
  Trace again;
  run(e, paper_gains("ctc"), again);
  EXPECT_EQ(trace_csv(tr), trace_csv(again));
}

TEST(Loop, TheShippedEseriesExperimentsRunAndRecordTheMeasuredColumns) {
  Experiment e = load_experiment("circle-uniform-ur-e-series");
  EXPECT_EQ(e.reference.dt, 0.002);
  ASSERT_TRUE(e.loop);
  EXPECT_EQ(e.loop->name, "ur-e-series");
  e.reference.duration = 0.5;
  e.sim.metrics.steady_after = 0;
  Trace tr;
  const SimResult r = run(e, paper_gains("ctc"), tr);
  EXPECT_EQ(r.status, RunStatus::completed) << r.reason;
  ASSERT_TRUE(r.metrics.applied);
  const std::string csv = trace_csv(tr);
  EXPECT_NE(csv.find(",q_m1,"), std::string::npos);
  EXPECT_NE(csv.find(",tau_applied6\n"), std::string::npos);
  // the actuator smooths: the applied torque varies less than the command
  EXPECT_LT(r.metrics.applied->torque_variation_total, r.metrics.chattering.torque_variation_total);
}

TEST(Loop, ThreadCountDoesNotChangeARealLoopCost) {
  std::vector<ScenarioSpec> specs;
  for (const char* name : {"circle-uniform-ur-e-series", "circle-disturbed-ur-e-series", "square-nonuniform-ur-e-series"}) {
    ScenarioSpec s;
    s.experiment = name;
    s.duration = 0.4;
    s.steady_after = 0;
    specs.push_back(s);
  }
  const Gains g = paper_gains("smc-ierl");
  const ScenarioSet one(specs, CostWeights{}, Aggregation::mean, "test", 1);
  const ScenarioSet two(specs, CostWeights{}, Aggregation::mean, "test", 2);
  const std::vector<Gains> candidates = {g, paper_gains("smc-ierl"), g};
  const auto a = one.evaluate(candidates), b = two.evaluate(candidates);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    EXPECT_EQ(a[c].total, b[c].total);
    for (std::size_t i = 0; i < specs.size(); ++i)
      EXPECT_EQ(a[c].scenarios[i].metrics.applied->averaged_power_total,
                b[c].scenarios[i].metrics.applied->averaged_power_total);
  }
}

TEST(Loop, MujocoRunsTheSameLoopAndAgreesWithOursWithoutSensorNoise) {
  Experiment e = short_run("circle-uniform", 0.5);
  e.loop = LoopProfile{};
  e.loop->latency = 2e-3;
  e.loop->actuator_time_constant = 5e-3;
  e.loop->torque_rate_limit = 2000;
  e.sim.integrator.substeps = 4;
  Experiment m = e;
  m.plant.engine = PlantEngine::mujoco;
  m.plant.mujoco.timestep = 2.5e-4;
  Trace ours, theirs;
  const SimResult a = run(e, paper_gains("smc-ierl"), ours), b = run(m, paper_gains("smc-ierl"), theirs);
  ASSERT_EQ(a.status, RunStatus::completed);
  ASSERT_EQ(b.status, RunStatus::completed);
  // both engines integrate the lag with RK4 at 0.25 ms: they part only by MuJoCo's own dynamics
  EXPECT_LE(max_state_difference(ours.q, theirs.q), 1e-7);
  EXPECT_LE(max_state_difference(ours.tau_applied, theirs.tau_applied), 1e-4);
  // a latency that is not a whole number of MuJoCo steps is refused
  m.loop->latency = 1.1e-4;
  EXPECT_THROW(PreparedExperiment(m, "test"), InputError);
}

TEST(Loop, WithSensorNoiseTheEnginesAgreeOverNoiseSeeds) {
  // the whole ur-e-series profile: a reading can round differently on the two engines, so single
  // runs part; over 8 noise seeds the mean tool RMS error and the mean applied averaged power
  // agree within 3 standard errors of the difference (plus 0.1 % for the engines' own difference)
  const int n = 8;
  std::vector<double> rms[2], ap[2];
  for (int engine = 0; engine < 2; ++engine)
    for (int seed = 1; seed <= n; ++seed) {
      Experiment e = load_experiment("circle-uniform-ur-e-series");
      e.reference.duration = 1.0;
      e.sim.metrics.steady_after = 0.5;
      e.loop->noise_seed = static_cast<std::uint64_t>(seed);
      if (engine == 1) {
        e.plant.engine = PlantEngine::mujoco;
        e.plant.mujoco.timestep = 5e-4;
      }
      Trace tr;
      const SimResult r = run(e, paper_gains("smc-ierl"), tr);
      ASSERT_EQ(r.status, RunStatus::completed) << engine << " " << seed;
      rms[engine].push_back(r.metrics.tool_rms);
      ap[engine].push_back(r.metrics.applied->averaged_power_total);
    }
  for (const auto* v : {&rms, &ap}) {
    double mean[2] = {0, 0}, var[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      for (double x : (*v)[k]) mean[k] += x / n;
      for (double x : (*v)[k]) var[k] += (x - mean[k]) * (x - mean[k]) / (n - 1);
    }
    EXPECT_LE(std::abs(mean[0] - mean[1]), 3 * std::sqrt((var[0] + var[1]) / n) + 1e-3 * mean[0])
        << mean[0] << " " << mean[1];
    EXPECT_GT(var[0], 0);  // the seeds do change the runs
  }
}

TEST(Loop, AveragedPowerIsTheMeanSquareAboveTheCutoff) {
  // 0.5 N m at 100 Hz on joint 1 and 2 N m at 5 Hz on joint 2, 10,000 samples at 1 kHz (whole
  // periods of both, no padding): 0.125 N^2 m^2 above a 15 Hz cutoff, nothing from joint 2
  Trace tr;
  tr.dt = 1e-3;
  for (int k = 0; k < 10000; ++k) {
    const double t = k * 1e-3;
    Vec6 tau = Vec6::Zero();
    tau[0] = 0.5 * std::sin(2 * kPi * 100 * t);
    tau[1] = 2 * std::sin(2 * kPi * 5 * t);
    tr.tau.push_back(tau);
  }
  const Chattering c = chattering_of(tr.tau, tr.dt, 15);
  EXPECT_NEAR(c.averaged_power[0], 0.125, 1e-12);
  EXPECT_NEAR(c.averaged_power[1], 0, 1e-12);
  EXPECT_NEAR(c.averaged_power_total, 0.125, 1e-12);
  // direct mean square of joint 1 equals it (Parseval)
  double ms = 0;
  for (std::size_t k = 0; k < tr.tau.size(); ++k) ms += tr.tau[k][0] * tr.tau[k][0] / 10000;
  EXPECT_NEAR(c.averaged_power[0], ms, 1e-12);
}

TEST(Loop, AveragedPowerCoversTheSteadyWindowOnly) {
  // a 50 N m start-up spike on joint 3, then 0.5 N m at 100 Hz on joint 1 from t = 1 s: over the
  // window t >= 1 s (2,000 samples, whole periods, no padding) the averaged power is 0.125 exactly
  Trace tr;
  tr.dt = 1e-3;
  for (int k = 0; k < 3000; ++k) {
    Vec6 tau = Vec6::Zero();
    if (k >= 1000) tau[0] = 0.5 * std::sin(2 * kPi * 100 * (k * 1e-3));
    if (k == 10) tau[2] = 50;
    tr.t.push_back(k * 1e-3);
    tr.tau.push_back(tau);
    for (JointSeries* v : {&tr.q, &tr.dq, &tr.q_d, &tr.dq_d, &tr.tau_cmd, &tr.tau_d, &tr.s}) v->push_back(Vec6::Zero());
    tr.p.push_back(Vec3::Zero());
    tr.p_d.push_back(Vec3::Zero());
  }
  MetricOptions options;
  options.steady_after = 1.0;
  const Metrics m = compute_metrics(tr, Vec6::Constant(100), options);
  EXPECT_NEAR(m.chattering.averaged_power[0], 0.125, 1e-12);
  EXPECT_NEAR(m.chattering.averaged_power[2], 0, 1e-20);
  EXPECT_GT(m.chattering.hf_power_share[2], 0.5);  // the share still covers the whole run
  options.steady_after = 0;
  EXPECT_GT(compute_metrics(tr, Vec6::Constant(100), options).chattering.averaged_power[2], 0.1);
}

TEST(Loop, GainBoundsStatedForTheSamplePeriodFollowTheSlowestPeriod) {
  const std::vector<Parameter> ms1 = default_parameters(smc_ierl_law());
  const std::vector<Parameter> ms8 = default_parameters(smc_ierl_law(), 8e-3);
  const std::vector<Parameter> ctc8 = default_parameters(ctc_law(), 8e-3);
  for (std::size_t i = 0; i < ms1.size(); ++i) {
    EXPECT_EQ(ms1[i].upper, smc_ierl_law().gains[i].upper);  // 1 ms: as the descriptor states them
    EXPECT_EQ(ms1[i].upper_reason, smc_ierl_law().gains[i].why_upper);
    EXPECT_EQ(ms8[i].lower, ms1[i].lower);
  }
  EXPECT_DOUBLE_EQ(ms8[smc_ierl_law().index("K1")].upper, 125);
  EXPECT_DOUBLE_EQ(ms8[smc_ierl_law().index("K2")].upper, 200);  // a torque bound, not a rate
  EXPECT_DOUBLE_EQ(ctc8[ctc_law().index("Kp")].upper, 1e6 / 64);
  EXPECT_DOUBLE_EQ(ctc8[ctc_law().index("Kd")].upper, 2000.0 / 8);
  EXPECT_NE(ms8[smc_ierl_law().index("K1")].upper_reason.find("0.008 s"), std::string::npos);
  // a job on the e-Series experiments gets the 2 ms bounds
  ScenarioSpec s;
  s.experiment = "circle-uniform-ur-e-series";
  s.base = load_experiment("circle-uniform-ur-e-series");
  EXPECT_EQ(slowest_period({s}), 0.002);
}

TEST(Loop, BadProfilesAreOneLineErrorsNamingTheField) {
  const std::vector<std::pair<std::function<void(json&)>, std::string>> cases = {
      {[](json& d) { d["loop"] = {{"latency", -1e-3}}; }, "exp.json: loop.latency: must be in [0, 0.1]"},
      {[](json& d) { d["loop"] = {{"rate_hz", 500}}; }, "exp.json: loop.rate_hz: gives a control period of 0.002 s"},
      {[](json& d) { d["loop"] = {{"latency", 0.2}}; }, "exp.json: loop.latency: must be in [0, 0.1]"},
      {[](json& d) { d["reference"]["dt"] = 1e-4; d["loop"] = {{"latency", 0.05}}; d["reference"]["duration"] = 3.0; },
       "exp.json: loop.latency: must be at most 100 control periods"},
      {[](json& d) { d["loop"] = {{"velocity_cutoff_hz", 50}}; }, "exp.json: loop.velocity_cutoff_hz: applies to velocity \"difference\" only"},
      {[](json& d) { d["loop"] = {{"velocity", "difference"}, {"velocity_noise", 0.1}}; },
       "exp.json: loop.velocity_noise: applies to velocity \"measured\" only"},
      {[](json& d) { d["loop"] = {{"encoder_bits", 16}, {"encoder_step", 1e-4}}; },
       "exp.json: loop.encoder_step: give encoder_bits or encoder_step, not both"},
      {[](json& d) { d["loop"] = {{"encoder_bits", 41}}; }, "exp.json: loop.encoder_bits: must be in [0, 40]"},
      {[](json& d) { d["loop"] = {{"position_noise", {0, 0, -1, 0, 0, 0}}}; }, "exp.json: loop.position_noise[2]: must be in [0, 1]"},
      {[](json& d) { d["loop"] = {{"actuator_time_constant", 2}}; }, "exp.json: loop.actuator_time_constant: must be in [0, 1]"},
      {[](json& d) { d["loop"] = {{"torque_rate_limit", 0}}; }, "exp.json: loop.torque_rate_limit: must be in (0, 1000000000]"},
      {[](json& d) { d["loop"] = {{"velocity", "guessed"}}; }, "exp.json: loop.velocity: must be"},
      {[](json& d) { d["loop"] = {{"latncy", 1e-3}}; }, "exp.json: loop.latncy: unknown key"},
      {[](json& d) { d["loop"] = "no-such-profile"; }, "exp.json: loop: unknown loop profile \"no-such-profile\""},
      {[](json& d) { d["loop"] = 3; }, "exp.json: loop: must be a loop profile's name, a file or an object"},
      {[](json& d) { d["loop"] = "ur-e-series"; }, "exp.json: loop.rate_hz: gives a control period of 0.002 s but reference.dt is 0.001 s"},
  };
  for (const auto& [edit, prefix] : cases) {
    const std::string msg = experiment_error(edit);
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg << "\nexpected: " << prefix;
  }
  EXPECT_EQ(experiment_error([](json& d) { d["loop"] = "ideal"; }), "");
  EXPECT_EQ(experiment_error([](json& d) { d["reference"]["dt"] = 0.008; d["loop"] = "ur-cb3"; }), "");
}
