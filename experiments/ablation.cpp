// `ablation`: what makes each law chatter. The paper's four groups, every law, with the paper's
// gains and with any tuned gains given, from the ideal 1 kHz loop to the ur-e-series profile one
// factor at a time (docs/LOOP.md): tracking and each chattering measure per step; JSON, CSV, a
// table and a gnuplot figure.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <omp.h>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "figures.hpp"
#include "smctune/cost.hpp"
#include "smctune/fields.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/provenance.hpp"

namespace smctune::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kGroups[] = {"circle-uniform", "circle-disturbed", "circle-nonuniform", "square-nonuniform"};

/// One step of the ablation: the loop of the group's `-e-series` experiment with only some of its
/// elements (the rate always: the reference is sampled at the control instants), or the 1 kHz
/// ideal loop of the group's shipped experiment; and the plant's friction, unknown to the
/// controller, on or off.
struct Step {
  const char* name;
  const char* what;
  bool ideal_1khz, latency, sensor, actuator, rate_limit, friction;
};
constexpr Step kSteps[] = {
    {"ideal-1khz", "the ideal loop at 1 kHz (the shipped experiments)", true, false, false, false, false, false},
    {"rate", "the ideal loop at the profile's rate", false, false, false, false, false, false},
    {"latency", "rate + the profile's latency", false, true, false, false, false, false},
    {"sensor", "rate + encoder quantisation, noise and the velocity estimator", false, false, true, false, false, false},
    {"actuator", "rate + the actuator lag (and rate limit, if any)", false, false, false, true, true, false},
    {"friction", "rate + joint friction the controller does not know", false, false, false, false, false, true},
    {"all", "the whole profile + unknown friction", false, true, true, true, true, true},
};

/// Joint friction of the plant that the controller's model lacks (docs/LOOP.md: an assumption of
/// the order of published UR5 identifications, not a measured set).
FrictionSpec unknown_friction() {
  FrictionSpec f;
  f.viscous = (VecN(kDof) << 2.0, 2.0, 1.5, 0.5, 0.5, 0.5).finished();
  f.coulomb = (VecN(kDof) << 4.0, 4.0, 3.0, 1.0, 1.0, 1.0).finished();
  return f;
}

Experiment step_experiment(const std::string& group, const LoopProfile& profile, const Step& step, double duration) {
  Experiment e = load_experiment(step.ideal_1khz ? group : group + "-" + profile.name);
  if (!step.ideal_1khz) {
    LoopProfile loop;  // the rate, then only this step's elements of the profile
    loop.name = std::string(profile.name) + ":" + step.name;
    loop.rate_hz = profile.rate_hz;
    if (step.latency) loop.latency = profile.latency;
    if (step.sensor) {
      loop.encoder_bits = profile.encoder_bits;
      loop.encoder_step = profile.encoder_step;
      loop.position_noise = profile.position_noise;
      loop.velocity = profile.velocity;
      loop.velocity_noise = profile.velocity_noise;
      loop.velocity_step = profile.velocity_step;
      loop.velocity_cutoff_hz = profile.velocity_cutoff_hz;
      loop.noise_seed = profile.noise_seed;
    }
    if (step.actuator) loop.actuator_time_constant = profile.actuator_time_constant;
    if (step.rate_limit) loop.torque_rate_limit = profile.torque_rate_limit;
    e.loop = loop;
  }
  if (step.friction) e.plant.friction = unknown_friction();
  if (duration > 0) {
    e.reference.duration = duration;
    e.sim.metrics.steady_after = std::min(e.sim.metrics.steady_after, duration / 2);
  }
  return e;
}

struct Row {
  std::string gains_set, law, step, group;
  ScenarioCost run;
};

std::string rows_csv(const std::vector<Row>& rows) {
  std::ostringstream os;
  os.precision(10);
  os << "gains,controller,step,experiment,status,tool_rms_mm,tool_steady_rms_mm,tv_command_Nm_per_s,"
        "ap_command_N2m2,hf_command,tv_applied_Nm_per_s,ap_applied_N2m2,hf_applied\n";
  for (const Row& r : rows) {
    const Metrics& m = r.run.metrics;
    os << r.gains_set << ',' << r.law << ',' << r.step << ',' << r.group << ',' << to_string(r.run.status) << ','
       << 1e3 * m.tool_rms << ',' << 1e3 * m.tool_steady_rms << ',' << m.chattering.torque_variation_total << ','
       << m.chattering.averaged_power_total << ',' << m.chattering.hf_power_share_total << ','
       << chattering_value(m, ChatteringMeasure::applied_torque_variation) << ','
       << chattering_value(m, ChatteringMeasure::applied_averaged_power) << ','
       << (m.applied ? m.applied->hf_power_share_total : m.chattering.hf_power_share_total) << '\n';
  }
  return os.str();
}

/// Means over the groups whose runs completed at every step, of each (gains set, law, step): the
/// same groups at every step, so steps compare like with like. A failed run's metrics cover only
/// its start, so a group with one is left out of its law's means (the runs CSV has every run).
struct Summary {
  std::string gains_set, law, step;
  int groups = 0;  ///< groups averaged
  double tool_rms_mm = 0, tv_applied = 0, ap_applied = 0, ap_command = 0;
};

std::vector<Summary> summarise(const std::vector<Row>& rows) {
  std::vector<Summary> out;
  const std::size_t G = std::size(kGroups), S = std::size(kSteps);
  for (std::size_t i = 0; i < rows.size(); i += S * G) {  // one (gains set, law): S steps x G groups
    std::vector<bool> all_completed(G, true);
    for (std::size_t k = 0; k < S * G; ++k)
      if (rows[i + k].run.status == RunStatus::failed) all_completed[k % G] = false;
    for (std::size_t step = 0; step < S; ++step) {
      Summary s{rows[i].gains_set, rows[i].law, kSteps[step].name};
      for (std::size_t g = 0; g < G; ++g) {
        if (!all_completed[g]) continue;
        const Metrics& m = rows[i + step * G + g].run.metrics;
        ++s.groups;
        s.tool_rms_mm += 1e3 * m.tool_rms;
        s.tv_applied += chattering_value(m, ChatteringMeasure::applied_torque_variation);
        s.ap_applied += chattering_value(m, ChatteringMeasure::applied_averaged_power);
        s.ap_command += m.chattering.averaged_power_total;
      }
      if (s.groups > 0)
        for (double* v : {&s.tool_rms_mm, &s.tv_applied, &s.ap_applied, &s.ap_command}) *v /= s.groups;
      out.push_back(s);
    }
  }
  return out;
}

std::string summary_csv(const std::vector<Summary>& summaries) {
  std::ostringstream os;
  os.precision(10);
  os << "gains,controller,step,step_index,groups,tool_rms_mm,tv_applied_Nm_per_s,ap_applied_N2m2,ap_command_N2m2\n";
  for (const Summary& s : summaries) {
    int index = 0;
    while (std::string(kSteps[index].name) != s.step) ++index;
    os << s.gains_set << ',' << s.law << ',' << s.step << ',' << index << ',' << s.groups;
    if (s.groups > 0) os << ',' << s.tool_rms_mm << ',' << s.tv_applied << ',' << s.ap_applied << ',' << s.ap_command;
    else os << ",,,,";  // no completed run: nothing to average (gnuplot skips the point)
    os << '\n';
  }
  return os.str();
}

/// Three panels (tracking, applied torque variation, applied averaged power; log scales) against
/// the step, a line per law, solid for the paper's gains and dashed for tuned ones. Labels reach
/// the script only as quoted data (gq).
std::string figure_script(const std::vector<std::string>& gains_sets) {
  std::ostringstream os;
  os << "# Ablation of the loop: run from this folder: gnuplot ablation.gp\n"
     << "set terminal pngcairo size 1600,600 font 'sans,10'\nset output 'ablation.png'\n"
     << "set datafile separator comma\nset grid\nset key top left noenhanced font ',8'\nset logscale y\n"
     << "set xtics rotate by 30 right (";
  for (std::size_t k = 0; k < std::size(kSteps); ++k) os << (k ? ", " : "") << gq(kSteps[k].name) << ' ' << k;
  os << ")\nset xrange [-0.3:" << std::size(kSteps) - 0.7 << "]\n"
     << "set multiplot layout 1,3 title 'Mean over the groups completed at every step, one factor at a time' noenhanced\n";
  const char* panels[][3] = {{"6", "tool RMS error [mm]", "tracking"},
                             {"7", "applied torque variation [N m/s]", "chattering (TV, applied torque)"},
                             {"8", "applied averaged power [N^2 m^2]", "chattering (AP, applied torque)"}};
  for (const auto& panel : panels) {
    os << "set title " << gq(panel[2]) << "\nset ylabel " << gq(panel[1]) << "\nplot ";
    bool first = true;
    for (std::size_t s = 0; s < gains_sets.size(); ++s)
      for (const LawDescriptor* law : laws()) {
        os << (first ? "" : ", \\\n     ") << "'ablation.summary.csv' skip 1 using (strcol(1) eq " << gq(gains_sets[s])
           << " && strcol(2) eq " << gq(law->name) << " ? $4 : NaN):" << panel[0] << " with linespoints lw 2 dt "
           << (s == 0 ? 1 : 2) << " lc rgb " << gq(law->colour) << " title " << gq(std::string(law->title) + " (" + gains_sets[s] + ")");
        first = false;
      }
    os << "\n";
  }
  os << "unset multiplot\n";
  return os.str();
}

/// The profile to ablate: it has a rate, and each group has its <group>-<profile> experiment.
LoopProfile ablation_profile(const std::string& name) {
  const LoopProfile profile = load_loop_profile(name);
  if (!profile.rate_hz) throw InputError("--profile " + name + ": rate_hz: the ablation needs the profile's rate");
  for (const char* g : kGroups) {  // the profile's experiments exist
    try {
      load_experiment(std::string(g) + "-" + profile.name);
    } catch (const InputError& e) {
      throw InputError("--profile " + name + ": the ablation runs the experiments <group>-" + profile.name +
                       " (data/experiments/): " + e.what());
    }
  }
  return profile;
}

/// Named sets of gains: the paper's for every law, then the tuned ones given (one per law at most).
using GainSets = std::vector<std::pair<std::string, std::vector<Gains>>>;
GainSets gain_sets(const std::vector<std::string>& files) {
  GainSets sets = {{"paper", {}}};
  for (const LawDescriptor* law : laws()) sets[0].second.push_back(paper_gains(*law));
  if (!files.empty()) {
    sets.push_back({"tuned", {}});
    for (const std::string& file : files) {
      const Gains g = load_gains(file);
      for (const Gains& other : sets[1].second)
        if (&other.law() == &g.law()) throw InputError(file + ": controller: a second tuned gains file for " + g.name());
      sets[1].second.push_back(g);
    }
  }
  return sets;
}

/// Every run of every step, sorted to (set, law, step, group) for the summary, and the steps as
/// the result records them.
struct StepRuns {
  std::vector<Row> rows;
  json steps = json::array();
};
StepRuns run_steps(const LoopProfile& profile, const GainSets& sets, double duration, int threads) {
  StepRuns out;
  for (const Step& step : kSteps) {
    std::vector<ScenarioSpec> specs;
    for (const char* group : kGroups) {
      ScenarioSpec s;
      s.base = step_experiment(group, profile, step, duration);
      s.experiment = s.base->name;
      specs.push_back(s);
    }
    const ScenarioSet scenarios(specs, CostWeights{}, Aggregation::mean, "ablation " + std::string(step.name), threads);
    out.steps.push_back({{"name", step.name}, {"what", step.what}, {"scenarios", scenario_list_json(specs)}});
    for (const auto& [set_name, gains] : sets) {
      const std::vector<CostBreakdown> costs = scenarios.evaluate(gains);
      for (std::size_t c = 0; c < gains.size(); ++c)
        for (std::size_t g = 0; g < specs.size(); ++g)
          out.rows.push_back({set_name, gains[c].name(), step.name, kGroups[g], costs[c].scenarios[g]});
    }
  }
  // rows are (step, set, law, group); sorted stably to (set, law, step, group) for the summary
  std::stable_sort(out.rows.begin(), out.rows.end(), [](const Row& a, const Row& b) {
    return std::tie(a.gains_set, a.law) < std::tie(b.gains_set, b.law);
  });
  return out;
}

/// ablation.json: the profile, the steps, the gains and every run.
json result_json(const AblationArgs& args, const LoopProfile& profile, const GainSets& sets, const StepRuns& runs,
                 int threads, double seconds) {
  json gains_json = json::object(), runs_json = json::array();
  for (const auto& [set_name, gains] : sets)
    for (const Gains& g : gains) gains_json[set_name][g.name()] = to_json(g);
  for (const Row& r : runs.rows) {
    json run = to_json(r.run.metrics);
    runs_json.push_back({{"gains", r.gains_set}, {"controller", r.law}, {"step", r.step}, {"experiment", r.group},
                         {"status", to_string(r.run.status)}, {"reason", r.run.reason}, {"metrics", run}});
  }
  return {{"study", "ablation"},
          {"profile", write_value(profile)},
          {"unknown_friction", to_json_fields(unknown_friction())},
          {"duration", args.duration},
          {"steps", runs.steps},
          {"gains", gains_json},
          {"gains_files", args.gains_files},
          {"runs", runs_json},
          {"threads", threads},
          {"timings", {{"seconds", seconds}}},
          {"provenance", provenance()}};
}

/// The summaries as a table on stdout.
void print_summaries(const LoopProfile& profile, const std::vector<Summary>& summaries) {
  std::printf("ablation of the loop towards %s (means over the groups whose runs complete at every step: n of %zu)\n",
              profile.name.c_str(), std::size(kGroups));
  std::printf("%-6s %-9s %-11s %5s %10s %14s %14s %14s\n", "gains", "control", "step", "n", "rms[mm]",
              "TV_appl[Nm/s]", "AP_appl[N2m2]", "AP_cmd[N2m2]");
  for (const Summary& s : summaries)
    std::printf("%-6s %-9s %-11s %5d %10.4g %14.5g %14.5g %14.5g\n", s.gains_set.c_str(), s.law.c_str(), s.step.c_str(),
                s.groups, s.tool_rms_mm, s.tv_applied, s.ap_applied, s.ap_command);
}

}  // namespace

int run_ablation(const AblationArgs& args) {
  const LoopProfile profile = ablation_profile(args.profile);
  const GainSets sets = gain_sets(args.gains_files);
  const int threads = args.threads > 0 ? args.threads : omp_get_max_threads();
  const fs::path dir(args.out_dir);
  const std::string result_file = (dir / "ablation.json").string(), runs_file = (dir / "ablation.runs.csv").string(),
                    summary_file = (dir / "ablation.summary.csv").string(), script_file = (dir / "ablation.gp").string();
  const FolderLock lock(args.out_dir);
  for (const std::string& f : {result_file, runs_file, summary_file, script_file}) check_output_path(f);

  const auto t0 = std::chrono::steady_clock::now();
  const StepRuns runs = run_steps(profile, sets, args.duration, threads);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<Summary> summaries = summarise(runs.rows);

  std::vector<std::string> set_names;
  for (const auto& s : sets) set_names.push_back(s.first);
  OutputSet files;
  files.add(result_file, dump_json(result_json(args, profile, sets, runs, threads, seconds), result_file) + "\n");
  files.add(runs_file, rows_csv(runs.rows));
  files.add(summary_file, summary_csv(summaries));
  files.add(script_file, figure_script(set_names));
  files.commit();
  std::string figure = "figure skipped (--no-figures)";
  if (args.figures)
    figure = run_program(args.out_dir, {"gnuplot", "ablation.gp"}, "ablation.gnuplot.log") == 0
                 ? "figure " + (dir / "ablation.png").string()
                 : "figure failed (see " + (dir / "ablation.gnuplot.log").string() + ")";

  print_summaries(profile, summaries);
  std::fprintf(stderr, "smctune: ablation: %zu runs in %.1f s on %d thread%s; wrote %s, %s, %s; %s\n", runs.rows.size(),
               seconds, threads, threads == 1 ? "" : "s", result_file.c_str(), runs_file.c_str(), summary_file.c_str(),
               figure.c_str());
  return 0;
}

}  // namespace smctune::cli
