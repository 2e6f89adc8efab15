// Wall time of one 10 s closed-loop run (10,000 control periods of 1 ms) per controller, on one core,
// and the real-time factor (simulated seconds per wall second). The reference is built once, outside
// the timed loop, as the optimiser does.
//   bench_simulate --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Instructions per period (callgrind, counted inside simulate only): bench/instructions_per_period.sh
#include <benchmark/benchmark.h>

#include <map>
#include <tuple>
#include <utility>

#include "bench_main.hpp"

#include "smctune/json_io.hpp"
#include "smctune/mujoco.hpp"
#include "smctune/simulate.hpp"

namespace {

using namespace smctune;

/// The loop of the experiment: as its file says, none (the ideal loop at the same period and
/// substeps), or its profile with a latency of 1.5 periods (two held torques per period).
enum class LoopVariant { as_shipped, ideal, fractional_latency };

void run(benchmark::State& st, const char* law, const char* experiment,
         IntegratorMethod method = IntegratorMethod::rk4, LoopVariant loop = LoopVariant::as_shipped) {
  Experiment e = load_experiment(experiment);
  e.sim.integrator.method = method;
  if (loop == LoopVariant::ideal) e.loop.reset();
  if (loop == LoopVariant::fractional_latency && e.loop) e.loop->latency = 1.5 * e.reference.dt;
  const PreparedExperiment px(e, experiment);
  const Gains gains = paper_gains(law);
  Trace trace;
  double simulated = 0;
  // simulate() calls of this benchmark so far in this process, all of Google Benchmark's runs of it
  // included (bench/instructions_per_period.sh divides callgrind's count by it)
  static std::map<std::tuple<std::string, std::string, IntegratorMethod, LoopVariant>, long> calls;
  long& so_far = calls[{law, experiment, method, loop}];
  for (auto _ : st) {
    const SimResult r = simulate(px, gains, trace);
    benchmark::DoNotOptimize(r.metrics.tool_rms);
    simulated += r.t_end;
    ++so_far;
  }
  st.counters["realtime_factor"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);  // simulated s per wall s
  st.counters["periods"] = static_cast<double>(px.reference.size() - 1);
  st.counters["simulate_calls"] = static_cast<double>(so_far);
}

// The same run with the plant on MuJoCo 2.2.2 (docs/PERFORMANCE.md): `timestep` MuJoCo steps of
// the given integrator per 1 ms control period, our controller and metrics unchanged.
void run_mujoco(benchmark::State& st, const char* law, MujocoIntegrator integrator,
                double timestep) {
  Experiment e = load_experiment("circle-uniform");
  e.plant.engine = PlantEngine::mujoco;
  e.plant.mujoco.integrator = integrator;
  e.plant.mujoco.timestep = timestep;
  const PreparedExperiment px(e, "circle-uniform");
  const Gains gains = paper_gains(law);
  Trace trace;
  double simulated = 0;
  long steps = 0;
  for (auto _ : st) {
    const SimResult r = simulate(px, gains, trace);
    benchmark::DoNotOptimize(r.metrics.tool_rms);
    simulated += r.t_end;
    steps = r.rhs_evaluations;
  }
  st.counters["realtime_factor"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);  // simulated s per wall s
  st.counters["mj_steps"] = static_cast<double>(steps);
}

/// Building the reference of a 10 s experiment (IK at 10,001 samples, the filter, FK): linear in the
/// sample count (once per experiment, outside the loop; this was a timed test before, which the
/// project does not keep).
void reference(benchmark::State& st) {
  const Experiment e = load_experiment("circle-uniform");
  const RobotModel model(e.controller_model.resolve(Where("bench", "controller_model")));
  for (auto _ : st) benchmark::DoNotOptimize(make_reference(model, e.reference, "bench").size());
}

}  // namespace

BENCHMARK(reference)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, ctc, "ctc", "circle-uniform")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, smc_erl, "smc-erl", "circle-uniform")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, smc_ierl, "smc-ierl", "circle-uniform")
    ->Unit(benchmark::kMillisecond);
// the integrator alternative: Dormand-Prince 5(4), rtol 1e-10, atol 1e-12, restarted every period
BENCHMARK_CAPTURE(run, smc_ierl_adaptive, "smc-ierl", "circle-uniform",
                  IntegratorMethod::adaptive)
    ->Unit(benchmark::kMillisecond);

// The real loop (docs/SIMULATION.md, "The loop"): the paper's group 1 under ur-e-series (500 Hz,
// 4 rk4 substeps), against the ideal loop at the same period and substeps
BENCHMARK_CAPTURE(run, smc_ierl_e_series_ideal, "smc-ierl", "circle-uniform-ur-e-series",
                  IntegratorMethod::rk4, LoopVariant::ideal)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, smc_ierl_e_series, "smc-ierl", "circle-uniform-ur-e-series")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, smc_ierl_e_series_fractional, "smc-ierl", "circle-uniform-ur-e-series",
                  IntegratorMethod::rk4, LoopVariant::fractional_latency)
    ->Unit(benchmark::kMillisecond);

// MuJoCo plant: the default (RK4, one step per period), RK4 with 0.1 ms steps (the agreement
// setting of tests/test_mujoco.cpp and the *-mujoco experiments), and Euler at 1 ms
BENCHMARK_CAPTURE(run_mujoco, smc_ierl_mujoco_rk4_1ms, "smc-ierl",
                  MujocoIntegrator::rk4, 1e-3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_mujoco, smc_ierl_mujoco_rk4_0_1ms, "smc-ierl",
                  MujocoIntegrator::rk4, 1e-4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_mujoco, smc_ierl_mujoco_euler_1ms, "smc-ierl",
                  MujocoIntegrator::euler, 1e-3)
    ->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) { return run_benchmarks(argc, argv); }
