// Cost evaluations per second of the default tuning job's scenario set (the paper's four
// experiments, 10 s each) with 1 and 2 OpenMP threads, at the paper's gains and at a gains vector
// that keeps every scenario running for the full 10 s (the disturbed one diverges early at the
// paper's gains, which makes its run short). And the pareto search's unit of work: one generation of
// 40 candidates drawn uniformly from SMC-IERL's default space (many fail within milliseconds, others
// run the full 10 s) evaluated as one batch of 160 (candidate, scenario) runs. And the exact
// Jacobian of the cost at the full-length gains, against one evaluation there.
//   bench_cost --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "bench_main.hpp"

#include "smctune/catalogue.hpp"
#include "smctune/cost.hpp"
#include "smctune/json_io.hpp"
#include "smctune/tuning.hpp"

#include <random>

namespace {

using namespace smctune;

Gains robust_gains() {
  Gains g = paper_gains(smc_ierl_law());
  g.set("mu2", 30.0);
  g.set("K2", 10.0);
  return g;
}

void evaluate(benchmark::State& st, bool paper) {
  const JobConfig job = job_from_json(read_json_file(data_dir() + "/jobs/default.json"), "default");
  const int threads = static_cast<int>(st.range(0));
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, "bench", threads);
  const Gains g = paper ? paper_gains(smc_ierl_law()) : robust_gains();
  for (auto _ : st) benchmark::DoNotOptimize(set.evaluate(g).total);
  st.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()),
                                                  benchmark::Counter::kIsRate);
  st.counters["threads"] = threads;
}

/// The exact Jacobian of the same cost in the job's 7 tuned gains (docs/GRADIENTS.md), by forward
/// sensitivities: to be read against evaluate at the same gains and threads (central differences
/// cost 2 x 7 = 14 evaluations).
void jacobian(benchmark::State& st) {
  const JobConfig job = job_from_json(read_json_file(data_dir() + "/jobs/default.json"), "default");
  const int threads = static_cast<int>(st.range(0));
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, "bench", threads);
  const Gains g = robust_gains();
  const GainsTangent dg = job.space.unit_tangent(job.space.space().to_unit(job.space.extract(g)));
  CostTangent t;
  for (auto _ : st) benchmark::DoNotOptimize(set.tangent(g, dg, t).total);
  st.counters["jacobians_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()),
                                                      benchmark::Counter::kIsRate);
  st.counters["threads"] = threads;
  st.counters["parameters"] = job.space.size();
}

/// One pareto generation: 40 uniform candidates of the default space, as one batch.
void generation(benchmark::State& st) {
  const JobConfig job = job_from_json(read_json_file(data_dir() + "/jobs/default.json"), "default");
  const int threads = static_cast<int>(st.range(0));
  const ScenarioSet set(job.cost.scenarios, job.cost.weights, job.cost.aggregation, "bench", threads);
  std::mt19937_64 rng(7);
  std::vector<Gains> batch;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXd u(job.space.size());
    for (int d = 0; d < u.size(); ++d) u[d] = uniform01(rng);
    batch.push_back(job.space.apply(job.space.space().from_unit(u)));
  }
  long failed = 0;
  for (const CostBreakdown& b : set.evaluate(batch))
    for (const ScenarioCost& c : b.scenarios) failed += c.status == RunStatus::failed;
  for (auto _ : st) benchmark::DoNotOptimize(set.evaluate(batch).size());
  st.counters["candidates_per_s"] = benchmark::Counter(40.0 * static_cast<double>(st.iterations()),
                                                       benchmark::Counter::kIsRate);
  st.counters["failed_runs"] = static_cast<double>(failed);  // of the 160 runs of a batch
  st.counters["threads"] = threads;
}

}  // namespace

BENCHMARK(generation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(evaluate, full_length_runs, false)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(jacobian)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(evaluate, paper_gains, true)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) { return run_benchmarks(argc, argv); }
