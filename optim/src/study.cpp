#include "smctune/study.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "smctune/files.hpp"
#include "smctune/json_io.hpp"

namespace smctune {

using nlohmann::json;

JobConfig job_for_seed(const JobConfig& job, std::uint64_t seed) {
  JobConfig one = job;
  one.seeds.clear();
  for (std::size_t i = 0; i < one.pipeline.size(); ++i) one.pipeline[i].seed = seed + i;
  return one;
}

Spread spread_of(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.min = v.front();
  s.max = v.back();
  return s;
}

namespace {

SpreadRecord spread_record(const std::vector<double>& values, bool ratio) {
  const Spread s = spread_of(values);
  SpreadRecord r{s.median, s.min, s.max, std::nullopt};
  if (ratio) r.max_over_min = s.min > 0 ? s.max / s.min : 0.0;
  return r;
}

}  // namespace

SeedSummary seed_summary(const JobConfig& job, const std::vector<TunedResult>& results,
                         const std::vector<std::string>& files, int threads) {
  if (results.size() != files.size() || results.size() > job.seeds.size())
    throw std::invalid_argument("seed_summary: results, files and seeds disagree");
  SeedSummary out;
  std::vector<double> costs, held;
  const std::vector<Parameter>& params = job.space.space().parameters();
  std::vector<std::vector<double>> values(params.size());
  std::size_t best = 0;
  bool interrupted = results.size() < job.seeds.size();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const TunedResult& r = results[i];
    const Where at(files[i]);
    SeedSummary::Run run{job.seeds[i], files[i], r.cost_after(at), r.held_out_after(at), r.tuned_parameters, r.interrupted};
    interrupted = interrupted || r.interrupted;
    costs.push_back(run.cost);
    if (run.held_out_cost) held.push_back(*run.held_out_cost);
    for (std::size_t k = 0; k < params.size(); ++k) {
      const auto it = r.tuned_parameters.find(params[k].name);
      if (it == r.tuned_parameters.end()) (at / "tuned_parameters" / params[k].name).fail("is required", "nothing");
      values[k].push_back(it->second);
    }
    for (const OnBound& b : r.on_bounds) {
      SeedSummary::Bounds& entry = out.on_bounds[b.parameter];
      (b.bound == "lower" ? entry.lower : entry.upper) += 1;
      (b.bound == "lower" ? entry.reason_lower : entry.reason_upper) = b.reason;
    }
    if (run.cost < costs[best]) best = i;
    out.runs.push_back(run);
  }
  for (std::size_t k = 0; k < params.size(); ++k) out.parameters[params[k].name] = spread_record(values[k], false);
  out.job = to_json(job);
  out.seeds = job.seeds;
  out.complete = !interrupted;
  out.cost = spread_record(costs, true);
  if (!held.empty()) out.held_out_cost = spread_record(held, true);
  if (!results.empty()) out.best = SeedSummary::Best{job.seeds[best], files[best], costs[best], results[best].tuned};
  out.threads = threads;
  out.provenance = result_provenance();
  return out;
}

void SeedSummary::validate(const Where& at) const {
  if (threads < 1 || threads > 1024) (at / "threads").fail("must be in [1, 1024]", std::to_string(threads));
  for (std::size_t i = 0; i < runs.size(); ++i) check_file_name(runs[i].file, (at / "runs")[i] / "file");
}

}  // namespace smctune
