// `robustness`: gains evaluated over a (sampled) scenario set; percentiles, bootstrap intervals of
// the means, failure rates; JSON, CSV and a gnuplot figure of the distributions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <omp.h>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "figures.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/files.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/provenance.hpp"
#include "smctune/ranks.hpp"
#include "smctune/robustness.hpp"
#include "smctune/sample.hpp"

namespace smctune::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// One row per (gains, scenario): the numbers behind the summary and the figure.
std::string runs_csv(const std::vector<std::string>& labels, const std::vector<CostBreakdown>& costs) {
  std::ostringstream os;
  os.precision(17);
  os << "gains_index,gains,scenario,failed";
  for (const std::string& m : robustness_metric_names()) os << ',' << m;
  os << '\n';
  for (std::size_t g = 0; g < costs.size(); ++g)
    for (const ScenarioCost& c : costs[g].scenarios) {
      os << g << ',' << labels[g] << ',' << c.label << ',' << (c.status == RunStatus::failed ? 1 : 0);
      for (std::size_t k = 0; k < robustness_metric_names().size(); ++k) os << ',' << robustness_value(c, k);
      os << '\n';
    }
  return os.str();
}

std::string summary_csv(const std::vector<RobustnessSummary>& summaries) {
  std::ostringstream os;
  os.precision(10);
  os << "gains,metric,n,mean,mean_ci95_low,mean_ci95_high,p5,p50,p95,max\n";
  for (const RobustnessSummary& s : summaries) {
    os << s.label << ",failure_rate," << s.runs << ',' << s.failure_rate << ',' << s.failure_low << ','
       << s.failure_high << ",,,,\n";
    for (const MetricSummary& m : s.metrics)
      os << s.label << ',' << m.metric << ',' << m.n << ',' << m.mean << ',' << m.mean_low << ',' << m.mean_high
         << ',' << m.p5 << ',' << m.p50 << ',' << m.p95 << ',' << m.max << '\n';
  }
  return os.str();
}

/// Empirical distribution functions, one panel a metric, one curve a gains file (labels only as
/// quoted data, gq). Failed runs are left out of every panel but the cost's.
std::string figure_script(const std::string& name, const std::vector<RobustnessSummary>& summaries) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"};
  const std::vector<std::string>& metrics = robustness_metric_names();
  std::ostringstream os;
  os << "# Robustness: distribution of each metric over the scenarios. Run from this folder: gnuplot " << name
     << ".gp\nset terminal pngcairo size 1500,1100 font 'sans,10'\nset output '" << name
     << ".png'\nset datafile separator comma\nset grid\nset key bottom right noenhanced font ',8'\n"
     << "set multiplot layout 3,3 title 'Empirical distribution over the scenarios (failed runs only in the cost panel)' noenhanced\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    os << "set title " << gq(metrics[k]) << " noenhanced\nset ylabel 'share of runs'\nset yrange [0:1.02]\nplot ";
    for (std::size_t g = 0; g < summaries.size(); ++g) {
      const std::size_t n = summaries[g].metrics[k].n;
      if (g) os << ", \\\n     ";
      if (n == 0) {
        os << "NaN title " << gq(summaries[g].label + " (no completed run)");
        continue;
      }
      os << "'" << name << ".runs.csv' skip 1 using ($1 == " << g << (k > 0 ? " && $4 == 0" : "") << " ? $"
         << 5 + k << " : NaN):(1.0/" << n << ") smooth cumulative lw 2 lc rgb '" << colours[g % 7] << "' title "
         << gq(summaries[g].label);
    }
    os << "\n";
  }
  os << "unset multiplot\n";
  return os.str();
}

std::string gains_label(const std::string& arg) {
  std::string stem = fs::path(arg).filename().string();
  if (stem.size() > 5 && stem.substr(stem.size() - 5) == ".json") stem.resize(stem.size() - 5);
  for (char& c : stem)  // a label is a CSV field: no separators, quotes or control characters
    if (c == ',' || c == '"' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '_';
  return stem;
}

/// The set of --set, or the -e experiments as they are, one scenario each; --bootstrap-seed applied.
RobustnessSet robustness_set(const RobustnessArgs& args) {
  RobustnessSet set;
  if (!args.set.empty()) {
    const Catalogue::Document file = shipped_catalogue().document(DataKind::robustness, args.set);
    set = robustness_set_from_json(file.doc, file.at);
  } else {
    json scenarios = json::array();
    for (const std::string& e : args.experiments)
      for (const std::string& item : split_list(e, "--experiments")) scenarios.push_back({{"experiment", item}});
    set = robustness_set_from_json(json{{"name", "experiments"}, {"scenarios", scenarios}}, "--experiments");
  }
  if (args.bootstrap_seed >= 0) set.bootstrap_seed = static_cast<std::uint64_t>(args.bootstrap_seed);
  return set;
}

/// The gains of -g, each labelled after its file; a label taken already gets "#2", "#3", ...
struct LabelledGains {
  std::vector<Gains> gains;
  std::vector<std::string> labels;
};
LabelledGains labelled_gains(const std::vector<std::string>& files) {
  LabelledGains out;
  for (const std::string& g : files) {
    out.gains.push_back(load_gains(g));
    std::string label = gains_label(g);
    for (std::size_t n = 2; std::find(out.labels.begin(), out.labels.end(), label) != out.labels.end(); ++n)
      label = gains_label(g) + "#" + std::to_string(n);
    out.labels.push_back(label);
  }
  return out;
}

/// The result's entry of each gains: its summary, gains, file and runs (with their drawn values).
std::vector<RobustnessReport::Entry> per_gains(const std::vector<RobustnessSummary>& summaries, const LabelledGains& gains,
                                               const std::vector<std::string>& files,
                                               const std::vector<CostBreakdown>& costs, const RobustnessSet& set) {
  std::vector<RobustnessReport::Entry> entries;
  const json drawn = sample_draws_json(set.scenarios);
  for (std::size_t g = 0; g < summaries.size(); ++g) {
    json runs = scenario_costs_json(costs[g]);
    for (std::size_t i = 0, d = 0; i < runs.size(); ++i)
      if (set.scenarios[i].sample) runs[i]["drawn"] = drawn[d++];
    entries.push_back({summaries[g], gains.gains[g], files[g], runs});
  }
  return entries;
}

}  // namespace

int run_robustness(const RobustnessArgs& args) {
  const RobustnessSet set = robustness_set(args);
  const LabelledGains gains = labelled_gains(args.gains_files);
  const int threads = args.threads > 0 ? args.threads : omp_get_max_threads();
  const fs::path dir(args.out_dir);
  const std::string result_file = (dir / (set.name + ".robustness.json")).string();
  const std::string runs_file = (dir / (set.name + ".runs.csv")).string();
  const std::string summary_file = (dir / (set.name + ".summary.csv")).string();
  const std::string script_file = (dir / (set.name + ".gp")).string();
  const FolderLock lock(args.out_dir);
  for (const std::string& f : {result_file, runs_file, summary_file, script_file}) check_output_path(f);

  const auto t0 = std::chrono::steady_clock::now();
  const ScenarioSet scenarios(set.scenarios, set.weights, Aggregation::mean, set.source, threads);
  for (std::size_t k = 0; k < gains.gains.size(); ++k) gains.gains[k].check_joints(scenarios.joints(), Where(args.gains_files[k]));
  if (RankGroup* group = rank_group()) group->barrier();  // the batch's time, not the ranks' setup skew
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<CostBreakdown> costs = scenarios.evaluate(gains.gains);  // every (gains, scenario) run at once
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  const double setup = std::chrono::duration<double>(t1 - t0).count();

  std::vector<RobustnessSummary> summaries;
  for (std::size_t g = 0; g < gains.gains.size(); ++g)
    summaries.push_back(summarise_robustness(gains.labels[g], costs[g], set));
  const std::size_t total_runs = gains.gains.size() * scenarios.size();
  RobustnessReport result;
  result.set = set;
  result.gains = per_gains(summaries, gains, args.gains_files, costs, set);
  result.threads = threads;
  result.ranks = rank_count();
  result.timings = {setup, seconds, seconds > 0 ? static_cast<double>(total_runs) / seconds : 0.0};
  result.provenance = provenance();
  OutputSet files;
  files.add(result_file, dump_json(to_json_fields(result), result_file) + "\n");
  files.add(runs_file, runs_csv(gains.labels, costs));
  files.add(summary_file, summary_csv(summaries));
  files.add(script_file, figure_script(set.name, summaries));
  files.commit();
  std::string figure = "figure skipped (--no-figures)";
  if (args.figures && is_root_rank())
    figure = run_program(args.out_dir, {"gnuplot", set.name + ".gp"}, set.name + ".gnuplot.log") == 0
                 ? "figure " + (dir / (set.name + ".png")).string()
                 : "figure failed (see " + (dir / (set.name + ".gnuplot.log")).string() + ")";

  std::cout << result.full_report();
  std::fprintf(stderr,
               "smctune: robustness: %zu runs in %.2f s on %d rank%s x %d thread%s (%.1f runs/s); wrote %s, %s, %s; %s\n",
               total_runs, seconds, rank_count(), rank_count() == 1 ? "" : "s", threads, threads == 1 ? "" : "s",
               seconds > 0 ? static_cast<double>(total_runs) / seconds : 0.0, result_file.c_str(), runs_file.c_str(),
               summary_file.c_str(), figure.c_str());
  return 0;
}

}  // namespace smctune::cli
