#include "commands.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "figures.hpp"
#include "smctune/ranks.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/metric_columns.hpp"
#include "smctune/mujoco.hpp"
#include "smctune/provenance.hpp"
#include "smctune/urdf.hpp"

namespace smctune::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;


}  // namespace

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

StopSignals::StopSignals() {
  g_stop = false;
  set_agreed_stop(false);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}
StopSignals::~StopSignals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
const std::atomic<bool>& stop_requested() { return g_stop; }
const std::atomic<bool>& run_stop_flag() { return rank_count() > 1 ? agreed_stop() : g_stop; }

std::vector<std::string> split_list(const std::string& text, const std::string& flag) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    const std::string item = text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (item.empty()) throw InputError(flag + ": empty element in the list \"" + text + "\"");
    out.push_back(item);
    if (comma == std::string::npos) return out;
    begin = comma + 1;
  }
}

namespace {

/// Six comma-separated finite numbers of a flag, each within [-bound, bound].
/// `n` comma-separated numbers in [-bound, bound] of a flag.
VecN joint_values(const std::string& text, const std::string& flag, double bound, int n) {
  const std::vector<std::string> items = split_list(text, flag);
  if (items.size() != static_cast<std::size_t>(n))
    throw InputError(flag + ": expected " + std::to_string(n) + " comma-separated values, got " +
                     std::to_string(items.size()));
  VecN q(n);
  for (int i = 0; i < n; ++i) {
    const std::string& item = items[static_cast<std::size_t>(i)];
    char* end = nullptr;
    q[i] = std::strtod(item.c_str(), &end);
    const std::string field = flag + "[" + std::to_string(i) + "]";
    if (end == item.c_str() || *end != '\0')
      throw InputError(field + ": must be a number (got \"" + item + "\")");
    if (!std::isfinite(q[i]) || std::abs(q[i]) > bound)
      throw InputError(field + ": must be in [" + format_value(-bound) + ", " + format_value(bound) +
                       "] (got " + item + ")");
  }
  return q;
}

Vec6 joint_vector(const std::string& text, const std::string& flag, double bound) {
  return joint_values(text, flag, bound, kDof);
}

struct Run {
  std::string experiment;
  Gains gains;
  SimResult result;
  Trace trace;
  double wall_seconds = 0;
};

Run run_one(const PreparedExperiment& px, const Gains& gains) {
  Run r;
  r.experiment = px.experiment.name;
  r.gains = gains;
  const auto t0 = std::chrono::steady_clock::now();
  r.result = simulate(px, gains, r.trace);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

json run_json(const Run& r) {
  return {{"experiment", r.experiment},
          {"controller", r.gains.name()},
          {"gains", to_json(r.gains)},
          {"status", to_string(r.result.status)},
          {"reason", r.result.reason},
          {"t_end", r.result.t_end},
          {"metrics", to_json(r.result.metrics)},
          {"rhs_evaluations", r.result.rhs_evaluations},
          {"wall_seconds", r.wall_seconds}};
}

PreparedExperiment prepare(const std::string& name_or_path) {
  return PreparedExperiment(load_experiment(name_or_path), name_or_path);
}

}  // namespace

std::string status_words(const SimResult& r) {
  return r.status == RunStatus::failed ? "failed: " + r.reason : to_string(r.status);
}

int run_laws() {
  const auto domain = [](GainDomain d) {
    switch (d) {
      case GainDomain::positive: return "> 0";
      case GainDomain::non_negative: return ">= 0";
      case GainDomain::above_one: return "> 1";
      case GainDomain::unit_open: return "(0, 1)";
      case GainDomain::one_to_two: return "(1, 2)";
    }
    return "?";
  };
  for (const LawDescriptor* law : laws()) {
    std::printf("### %s (`%s`)\n\nSource: %s.\n\n", law->title, law->name, law->source);
    std::printf("| gain | per joint | default | valid | meaning | tuned by default | bounds (scale) |\n"
                "|---|---|---|---|---|---|---|\n");
    for (const GainSpec& g : law->gains)
      std::printf("| `%s` | %s | %s | %s | %s | %s | [%s, %s] (%s) |\n", g.key, g.per_joint ? "yes" : "no",
                  format_value(g.standard).c_str(), domain(g.domain), g.meaning, g.tuned ? "yes" : "no",
                  format_value(g.lower).c_str(), format_value(g.upper).c_str(), g.log_scale ? "log" : "linear");
    std::printf("\nWhy the bounds are where they are:\n\n");
    for (const GainSpec& g : law->gains)
      std::printf("- `%s`: lower %s: %s; upper %s: %s%s%s\n", g.key, format_value(g.lower).c_str(), g.why_lower,
                  format_value(g.upper).c_str(), g.why_upper, g.odd_ratio ? " (an odd ratio: snapped in results)" : "",
                  g.authority_bound ? " (the UR5's authority: on a URDF arm a job derives the bound from the arm's "
                                      "own limits and M(q0) at its first scenario's start)"
                                    : "");
    std::printf("\n");
  }
  return 0;
}

/// The joints of a URDF arm for `model`: name, type and the limits that are finite.
json urdf_joints(const UrdfRobot& arm) {
  json joints = json::array();
  for (int i = 0; i < arm.chain.dof(); ++i) {
    json j = {{"name", arm.chain.joints[static_cast<std::size_t>(i)].name},
              {"type", to_string(arm.chain.joints[static_cast<std::size_t>(i)].type)}};
    for (const auto& [key, v] : {std::pair{"position_min", arm.limits.position_min[i]},
                                 {"position_max", arm.limits.position_max[i]},
                                 {"velocity", arm.limits.velocity[i]},
                                 {"effort", arm.limits.effort[i]}})
      if (std::isfinite(v)) j[key] = v;  // a continuous joint has no position range
    joints.push_back(j);
  }
  return joints;
}

/// `model --mjcf`: the MJCF of `robot` (a DH set's RobotParams or a URDF arm), compiled by MuJoCo's
/// own compiler before it is written, so a file MuJoCo rejects is not written; recorded in `out`.
template <class Robot>
void write_mjcf(const ModelArgs& args, const Robot& robot, json& out) {
  if (args.mjcf.empty()) return;
  MujocoOptions options;
  options.integrator = mujoco_integrator_from_string(args.mjcf_integrator, Where("smctune model", "--mjcf-integrator"));
  options.timestep = args.mjcf_timestep;
  Where("smctune model", "--mjcf-timestep").check_range(options.timestep, 0, 1, true);
  check_output_path(args.mjcf);
  const MujocoModel compiled(robot, options, Where(args.params, "parameter set"));
  write_file_atomic(args.mjcf, compiled.mjcf());
  out["mjcf"] = args.mjcf;
}

/// Prints `model`'s document, then says where the MJCF went.
int print_model(const ModelArgs& args, const json& out) {
  std::cout << dump_json(out, "model") << '\n';
  if (!args.mjcf.empty())
    std::fprintf(stderr, "smctune: wrote %s (MuJoCo %s compiles it)\n", args.mjcf.c_str(), mujoco_version().c_str());
  return 0;
}

/// `model` for a URDF arm (docs/URDF.md), through the chain kernels: q defaults to every joint at
/// 0, or the middle of its range where 0 is outside it.
int run_model_urdf(const ModelArgs& args, const std::string& file) {
  const UrdfRobot arm = load_urdf(file);
  const ChainModel model(arm.chain);
  const int n = model.dof();
  VecN q = VecN::Zero(n);
  for (int i = 0; i < n; ++i)
    if (!(arm.limits.position_min[i] <= 0 && 0 <= arm.limits.position_max[i]))
      q[i] = (arm.limits.position_min[i] + arm.limits.position_max[i]) / 2;
  if (!args.q.empty()) q = joint_values(args.q, "--q", kMaxJointAngle, n);
  ChainWorkspace ws;
  const Pose T = tool_pose(model, ws, q);
  json out = {{"arm", {{"file", file}, {"name", arm.name}, {"base", arm.base}, {"tool", arm.tool}, {"joints", urdf_joints(arm)}}},
              {"q", vec_json(q)},
              {"tool_pose", {{"position", vec_json(T.translation())}, {"rotation", mat_json(T.linear())}}},
              {"gravity_torque", vec_json(gravity_torque(model, ws, q))},
              {"mass_matrix", mat_json(mass_matrix(model, ws, q))}};
  if (!args.dq.empty()) {
    const VecN dq = joint_values(args.dq, "--dq", kMaxJointSpeed, n);
    out["dq"] = vec_json(dq);
    out["coriolis_torque"] = vec_json(coriolis_torque(model, ws, q, dq));
  }
  write_mjcf(args, arm, out);
  return print_model(args, out);
}

int run_model(const ModelArgs& args) {
  if (const std::string urdf = shipped_catalogue().urdf_file(args.params); !urdf.empty()) return run_model_urdf(args, urdf);
  const RobotModel model(resolve_robot_params(args.params));
  // default: the paper's initial configuration, read as CoppeliaSim angles (docs/MODEL.md)
  const Vec6 q = args.q.empty() ? paper_initial_configuration() : joint_vector(args.q, "--q", kMaxJointAngle);
  Workspace ws;
  const Pose T = tool_pose(model, q);
  json out = {{"parameter_set", to_json(model.params())},
              {"q", vec_json(q)},
              {"tool_pose",
               {{"position", vec_json(T.translation())}, {"rotation", mat_json(T.linear())}}},
              {"gravity_torque", vec_json(gravity_torque(model, ws, q))},
              {"mass_matrix", mat_json(mass_matrix(model, ws, q))}};
  if (!args.dq.empty()) {
    const Vec6 dq = joint_vector(args.dq, "--dq", kMaxJointSpeed);
    out["dq"] = vec_json(dq);
    out["coriolis_torque"] = vec_json(coriolis_torque(model, ws, q, dq));
  }
  write_mjcf(args, model.params(), out);
  return print_model(args, out);
}

int run_simulate(const SimulateArgs& args) {
  const Gains gains =
      args.gains_file.empty()
          ? paper_gains(find_law(args.controller, Where("smctune simulate", "--controller")))
          : load_gains(args.gains_file);
  const PreparedExperiment px = prepare(args.experiment);
  if (!args.gains_file.empty()) gains.check_joints(px.joints(), Where(args.gains_file));
  const std::string stem = (fs::path(args.out_dir) / (px.experiment.name + "_" + gains.name())).string();
  const FolderLock lock(args.out_dir);
  check_output_path(stem + ".json");
  check_output_path(stem + ".csv");
  const Run r = run_one(px, gains);
  json out = run_json(r);
  out["experiment_config"] = to_json(px.experiment);
  out["provenance"] = provenance();
  out["threads"] = 1;
  OutputSet files;
  files.add(stem + ".csv", trace_csv(r.trace));
  files.add(stem + ".json", dump_json(out, stem + ".json") + "\n");
  files.commit();
  std::cout << out["metrics"].dump(2) << '\n';
  std::fprintf(stderr, "smctune: %s with %s: %s, tool-point RMS error %.3f mm (%.1f ms); wrote %s.json and %s.csv\n",
               r.experiment.c_str(), gains.name(), status_words(r.result).c_str(),
               1e3 * r.result.metrics.tool_rms, 1e3 * r.wall_seconds, stem.c_str(), stem.c_str());
  return 0;
}

namespace {

/// Every law, in the registry's order, with its default gains unless a file of `files` replaces
/// them (one file per law at most); each file's gains must fit every experiment's arm.
std::vector<Gains> compare_gains(const std::vector<std::string>& files, const std::vector<PreparedExperiment>& experiments) {
  std::vector<Gains> gains;
  for (const LawDescriptor* law : laws()) gains.push_back(paper_gains(*law));
  std::vector<std::string> gains_source(gains.size());
  for (const std::string& f : files) {
    const Gains g = load_gains(f);
    for (const PreparedExperiment& px : experiments) g.check_joints(px.joints(), Where(f));
    for (std::size_t k = 0; k < gains.size(); ++k) {
      if (&gains[k].law() != &g.law()) continue;
      if (!gains_source[k].empty())
        throw InputError("-g " + f + ": a second gains file for " + g.name() + " (the first: " + gains_source[k] +
                         "); give one per controller");
      gains_source[k] = f;
      gains[k] = g;
    }
  }
  return gains;
}

/// The experiments of the -e lists, each once: trace and figure files are named after the
/// experiment, so two of one name would overwrite each other.
std::vector<PreparedExperiment> compare_experiments(const std::vector<std::string>& lists) {
  std::vector<std::string> names;
  for (const std::string& list : lists)
    for (const std::string& e : split_list(list, "-e")) names.push_back(e);
  std::vector<PreparedExperiment> experiments;
  for (std::size_t i = 0; i < names.size(); ++i) {
    experiments.push_back(prepare(names[i]));
    for (std::size_t j = 0; j < i; ++j)
      if (experiments[j].experiment.name == experiments[i].experiment.name)
        throw InputError("-e " + names[i] + ": the experiment \"" + experiments[i].experiment.name +
                         "\" is already in the list (as " + names[j] + "); its output files would collide");
  }
  return experiments;
}

/// The table on stdout: a row per run, the metric columns in their table units.
std::string compare_table(const std::vector<Run>& runs) {
  int w = 10;
  for (const Run& r : runs) w = std::max(w, static_cast<int>(r.experiment.size()));
  char cell[512];
  std::snprintf(cell, sizeof cell, "%-*s %-8s %-9s", w, "experiment", "control", "status");
  std::string table = cell;
  for (const MetricColumn& c : metric_columns()) {
    std::snprintf(cell, sizeof cell, " %*s", c.table.width, c.table.header);
    table += cell;
  }
  table += '\n';
  for (const Run& r : runs) {
    std::snprintf(cell, sizeof cell, "%-*s %-8s %-9s", w, r.experiment.c_str(), r.gains.name(),
                  to_string(r.result.status));
    table += cell;
    for (const MetricColumn& c : metric_columns()) {
      std::snprintf(cell, sizeof cell, " %*.*f", c.table.width, c.table.precision, c.table_value(r.result.metrics));
      table += cell;
    }
    table += '\n';
  }
  return table;
}

/// compare.csv: a row per run, the metric columns in their units (6 significant digits).
std::string compare_csv(const std::vector<Run>& runs) {
  std::string csv = "experiment,controller,status";
  for (const MetricColumn& c : metric_columns()) csv += std::string(",") + c.csv;
  csv += '\n';
  for (const Run& r : runs) {
    csv += r.experiment + ',' + r.gains.name() + ',' + to_string(r.result.status);
    for (const MetricColumn& c : metric_columns()) csv += ',' + fmt("%.6g", c.value(r.result.metrics));
    csv += '\n';
  }
  return csv;
}

/// The regression golden file (data/golden/): each run's status and metrics.
json golden_json(const std::vector<Run>& runs) {
  json golden = json::array();
  for (const Run& r : runs)
    golden.push_back({{"experiment", r.experiment},
                      {"controller", r.gains.name()},
                      {"status", to_string(r.result.status)},
                      {"t_end", r.result.t_end},
                      {"metrics", to_json(r.result.metrics)}});
  return {{"note", "Golden metrics of the paper's default gains on the shipped experiments. "
                   "Regenerate only with: smctune compare --no-figures --write-golden "
                   "data/golden/paper-gains.json (docs/REPRODUCTION.md)."},
          {"runs", golden},
          {"provenance", provenance()}};
}

/// The figures of `runs` (experiment-major, `laws_count` runs an experiment); a note for the user.
std::string compare_figures(const fs::path& dir, const std::vector<PreparedExperiment>& experiments,
                            std::size_t laws_count, const std::vector<Run>& runs) {
  std::vector<std::string> experiment_names;
  std::vector<int> joints;
  std::vector<std::vector<double>> chatter;
  for (std::size_t e = 0; e < experiments.size(); ++e) {
    experiment_names.push_back(experiments[e].experiment.name);
    joints.push_back(experiments[e].joints());
    chatter.emplace_back();
    for (std::size_t c = 0; c < laws_count; ++c)
      chatter.back().push_back(runs[e * laws_count + c].result.metrics.chattering.torque_variation_total);
  }
  return make_compare_figures(dir.string(), experiment_names, joints, chatter);
}

}  // namespace

int run_compare(const CompareArgs& args) {
  const std::vector<PreparedExperiment> experiments = compare_experiments(args.experiments);
  const std::vector<Gains> gains = compare_gains(args.gains_files, experiments);
  const fs::path dir(args.out_dir);
  const FolderLock lock(args.out_dir);

  std::vector<Run> runs;
  for (const PreparedExperiment& px : experiments)
    for (const Gains& g : gains) runs.push_back(run_one(px, g));

  // table on stdout, CSV and JSON files
  json jruns = json::array();
  std::vector<std::string> failures;
  for (const Run& r : runs) {
    if (r.result.status == RunStatus::failed)
      failures.push_back(r.experiment + " " + r.gains.name() + ": failed: " + r.result.reason);
    jruns.push_back(run_json(r));
  }
  json exps = json::array();
  for (const PreparedExperiment& px : experiments) exps.push_back(to_json(px.experiment));
  const json out = {{"runs", jruns}, {"experiments", exps}, {"provenance", provenance()},
                    {"threads", 1}};
  OutputSet files;
  if (!args.golden_out.empty()) files.add(args.golden_out, dump_json(golden_json(runs), args.golden_out) + "\n");
  files.add((dir / "compare.json").string(), dump_json(out, (dir / "compare.json").string()) + "\n");
  files.add((dir / "compare.csv").string(), compare_csv(runs));
  for (const Run& r : runs)
    files.add((dir / "traces" / (r.experiment + "_" + r.gains.name() + ".csv")).string(),
              trace_csv(r.trace));
  files.commit();
  std::cout << compare_table(runs);
  if (!failures.empty())
    std::cout << "(the metrics of a failed run cover the samples before it ended)\n";
  for (const std::string& f : failures) std::cout << f << '\n';
  std::string figure_note;
  if (args.figures && is_root_rank())  // compare is not shared among ranks: each runs it, rank 0 writes
    figure_note = compare_figures(dir, experiments, gains.size(), runs);
  std::fprintf(stderr, "smctune: wrote %s/compare.json, compare.csv, traces/%s\n",
               dir.string().c_str(), figure_note.empty() ? "" : ("; " + figure_note).c_str());
  return 0;
}

}  // namespace smctune::cli
