// smctune: the command-line front end, a table of commands. Each declares its options from the
// shared option groups below, and the names its help lists come from the registries (the laws, the
// enums' name tables, the shipped data folders). Every user error ends as one line on stderr and
// exit code 2; a failure of the environment exits 1, a defect of the program (std::logic_error) 3.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#ifdef SMCTUNE_MPI
#include "mpi_group.hpp"
#endif
#include "smctune/catalogue.hpp"
#include "smctune/law.hpp"
#include "smctune/model.hpp"
#include "smctune/plant.hpp"
#include "smctune/ranks.hpp"
#include "smctune/search.hpp"
#include "smctune/version.hpp"

namespace {

using namespace smctune::cli;

std::string version_text() {
  return std::string("smctune ") + smctune::kVersion + " (commit " + smctune::git_commit() +
         ", Eigen " + smctune::kEigenVersion + ")";
}

/// A value-taking option given an empty value (`--seeds ''`, `model --q ''`) would silently mean
/// its default: an InputError naming the option instead, for every option of every command.
void reject_empty_values(const CLI::App& app) {
  std::vector<const CLI::App*> apps{&app};
  for (const CLI::App* sub : app.get_subcommands()) apps.push_back(sub);
  for (const CLI::App* a : apps)
    for (const CLI::Option* opt : a->get_options())
      if (opt->get_expected_min() > 0)
        for (const std::string& v : opt->results())
          if (v.empty()) throw smctune::InputError(opt->get_name() + ": must not be empty (got \"\")");
}

// ---- the lists of names in the help, from the registries ----

/// "a, b, c"; with `last` " or ": "a, b or c".
std::string listed(const std::vector<std::string>& names, const char* last = ", ") {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i == 0 ? "" : i + 1 == names.size() ? last : ", ") + names[i];
  return out;
}

/// The laws, in the registry's order.
std::string law_names() {
  std::vector<std::string> names;
  for (const smctune::LawDescriptor* law : smctune::laws()) names.push_back(law->name);
  return listed(names);
}

/// The names of an enum's table: "a, b or c".
template <class E>
std::string enum_list(E) {
  std::vector<std::string> names;
  for (const auto& e : enum_names(E{})) names.push_back(e.name);
  return listed(names, " or ");
}

/// "data/<folder>/: a, b, c": the names the catalogue ships of a kind, those `keep` accepts.
std::string shipped(smctune::DataKind kind, bool (*keep)(const std::string&) = nullptr) {
  std::vector<std::string> names;
  for (const std::string& name : smctune::shipped_catalogue().names(kind))
    if (!keep || keep(name)) names.push_back(name);
  return std::string("data/") + smctune::folder_name(kind) + "/: " + listed(names);
}

/// Tuning jobs and Pareto jobs share data/jobs/; the shipped Pareto jobs are named pareto*.
bool is_pareto_job(const std::string& name) { return name.rfind("pareto", 0) == 0; }
bool is_tuning_job(const std::string& name) { return !is_pareto_job(name); }

// ---- option groups shared by the commands ----

CLI::Option* add_threads(CLI::App& cmd, int& threads, const std::string& what = "threads (0: all cores)") {
  return cmd.add_option("-t,--threads", threads, what)->check(CLI::Range(0, 1024));
}

/// -o,--out: a default that is not empty is shown in the help.
CLI::Option* add_out(CLI::App& cmd, std::string& out, const std::string& what = "output directory") {
  CLI::Option* opt = cmd.add_option("-o,--out", out, what);
  return out.empty() ? opt : opt->capture_default_str();
}

CLI::Option* add_seed(CLI::App& cmd, const std::string& flag, long long& seed, const std::string& what) {
  return cmd.add_option(flag, seed, what)->check(CLI::Range(0LL, 1000000000000LL));
}

CLI::Option* add_max_evaluations(CLI::App& cmd, long& evaluations, const std::string& what) {
  return cmd.add_option("--max-evaluations", evaluations, what)->check(CLI::Range(1L, smctune::kMaxEvaluations));
}

void add_no_figures(CLI::App& cmd, bool& figures, const std::string& what = "skip the gnuplot figure") {
  cmd.add_flag("!--no-figures", figures, what);
}

/// A long run's checkpoint and progress line.
void add_resume_and_quiet(CLI::App& cmd, bool& resume, bool& quiet) {
  cmd.add_flag("--resume", resume, "continue from the job's checkpoint");
  cmd.add_flag("-q,--quiet", quiet, "no progress line");
}

// ---- each command's options ----

void declare_model(CLI::App& cmd, ModelArgs& a) {
  cmd.add_option("--params", a.params,
                 "parameter set: a shipped name (" + shipped(smctune::DataKind::robot) + ") or a .json file; or a URDF arm: " +
                     "a shipped name (" + listed(smctune::shipped_catalogue().urdf_names()) + ") or a .urdf file")
      ->capture_default_str();
  cmd.add_option("--q", a.q,
                 "joint angles [rad], one per joint (6 for a DH set), comma-separated, in [-1000, 1000] "
                 "(default: the paper's initial configuration; a URDF arm: 0, or the middle of a range without 0)");
  cmd.add_option("--dq", a.dq, "joint velocities [rad/s], one per joint, comma-separated, in [-1000, 1000]; adds C(q,dq)dq");
  cmd.add_option("--mjcf", a.mjcf,
                 "also write the parameter set or URDF arm as MuJoCo MJCF to this file, torque motors (compiled by "
                 "MuJoCo first; docs/MODEL.md, docs/CHAIN.md)");
  cmd.add_option("--mjcf-integrator", a.mjcf_integrator,
                 "the MJCF's <option integrator>: " + enum_list(smctune::MujocoIntegrator{}))
      ->capture_default_str();
  cmd.add_option("--mjcf-timestep", a.mjcf_timestep, "the MJCF's <option timestep> [s], in (0, 1]")
      ->capture_default_str();
}

void declare_simulate(CLI::App& cmd, SimulateArgs& a) {
  cmd.add_option("-e,--experiment", a.experiment,
                 "experiment: a shipped name (" + shipped(smctune::DataKind::experiment) + ") or a .json file")
      ->capture_default_str();
  cmd.add_option("-c,--controller", a.controller, "controller with the paper's gains: " + law_names())
      ->capture_default_str();
  cmd.add_option("-g,--gains", a.gains_file,
                 "gains: a shipped name (" + shipped(smctune::DataKind::gains) +
                     "), a gains file or a tuned result; overrides --controller");
  add_out(cmd, a.out_dir);
}

void declare_compare(CLI::App& cmd, CompareArgs& a) {
  cmd.add_option("-e,--experiments", a.experiments,
                 "experiments (names or files), comma-separated (default: the paper's four)");
  cmd.add_option("-g,--gains", a.gains_files,
                 "gains (a shipped name, a gains file or a tuned result) replacing the paper gains of its controller "
                 "(repeatable)");
  add_out(cmd, a.out_dir);
  add_no_figures(cmd, a.figures, "skip the gnuplot figures");
  cmd.add_option("--write-golden", a.golden_out, "also write the regression golden file (only with the paper gains)");
}

void declare_optimise(CLI::App& cmd, OptimiseArgs& a) {
  cmd.alias("optimize");
  cmd.add_option("config", a.config, "job file, or a shipped job name (" + shipped(smctune::DataKind::job, is_tuning_job) + ")")
      ->capture_default_str();
  add_threads(cmd, a.threads, "threads (default: the job's; 0: all cores)");
  add_max_evaluations(cmd, a.max_evaluations, "replace every stage's evaluation budget");
  CLI::Option* seed = add_seed(cmd, "--seed", a.seed, "one run, stage i seeded with S + i");
  cmd.add_option("--seeds", a.seeds, "a seed study: one run per seed (\"1-5\", \"1,3,8\") and a summary <name>.seeds.json")
      ->excludes(seed);
  add_out(cmd, a.out_dir, "output directory (default: the job's)");
  add_resume_and_quiet(cmd, a.resume, a.quiet);
}

void declare_pareto(CLI::App& cmd, ParetoArgs& a) {
  cmd.add_option("config", a.config, "pareto job file, or a shipped job name (" + shipped(smctune::DataKind::job, is_pareto_job) + ")")
      ->capture_default_str();
  add_threads(cmd, a.threads, "threads (default: the job's; 0: all cores)");
  add_max_evaluations(cmd, a.max_evaluations,
                      "search budget per controller, the initial population included (sets the generations)");
  add_seed(cmd, "--seed", a.seed, "replaces the job's seed");
  add_out(cmd, a.out_dir, "output directory (default: the job's)");
  cmd.add_option("--mark", a.marks, "gains to mark on the figure: a shipped name, a gains file or a tuned result (repeatable)");
  add_resume_and_quiet(cmd, a.resume, a.quiet);
  add_no_figures(cmd, a.figures);
}

void declare_robustness(CLI::App& cmd, RobustnessArgs& a) {
  cmd.add_option("-g,--gains", a.gains_files, "gains files, tuned results or shipped names (" + shipped(smctune::DataKind::gains) + ")")
      ->required();
  CLI::Option* experiments = cmd.add_option("-e,--experiments", a.experiments,
                                            "experiments (names or files), comma-separated: one scenario each");
  CLI::Option* set =
      cmd.add_option("--set", a.set, "robustness set file or shipped name (" + shipped(smctune::DataKind::robustness) + ")");
  experiments->excludes(set);
  add_out(cmd, a.out_dir);
  add_threads(cmd, a.threads, "threads per rank (0: all cores)");
  add_seed(cmd, "--bootstrap-seed", a.bootstrap_seed, "replaces the set's bootstrap seed");
  add_no_figures(cmd, a.figures);
}

void validate_robustness(const RobustnessArgs& a) {
  if (a.experiments.empty() && a.set.empty())
    throw smctune::InputError("robustness: give -e EXPERIMENTS or --set FILE");
}

void declare_ablation(CLI::App& cmd, AblationArgs& a) {
  cmd.add_option("--profile", a.profile, "loop profile (data/loops/) with <group>-<profile> experiments")
      ->capture_default_str();
  cmd.add_option("-g,--gains", a.gains_files, "tuned gains (one file per law at most): a second set of rows");
  cmd.add_option("--duration", a.duration, "shorter runs [s] (0: the experiments' own)")->check(CLI::Range(0.0, 1e4));
  add_out(cmd, a.out_dir);
  add_threads(cmd, a.threads);
  add_no_figures(cmd, a.figures);
}

void declare_pick(CLI::App& cmd, PickArgs& a) {
  cmd.add_option("file", a.file, "a .pareto.json written by pareto")->required();
  cmd.add_option("--controller", a.controller, "whose front (needed when the result has several)");
  CLI::Option* by_index =
      cmd.add_option("--index", a.index, "the front point of this index")->check(CLI::NonNegativeNumber);
  CLI::Option* by_chat = cmd.add_option("--max-chattering", a.max_chattering,
                                        "the best-tracking point with chattering <= this [N m/s]")
                             ->check(CLI::PositiveNumber);
  CLI::Option* by_track =
      cmd.add_option("--max-tracking", a.max_tracking, "the least-chattering point with tracking <= this [mm]")
          ->check(CLI::PositiveNumber);
  by_index->excludes(by_chat)->excludes(by_track);
  by_chat->excludes(by_track);
  add_out(cmd, a.out, "output file (default: next to the result)");
}

void validate_pick(const PickArgs& a) {
  if (a.index < 0 && !std::isfinite(a.max_chattering) && !std::isfinite(a.max_tracking))
    throw smctune::InputError("pick: give --index, --max-chattering or --max-tracking");
}

void declare_verify(CLI::App& cmd, VerifyArgs& a) {
  cmd.add_option("file", a.file, "a result: .tuned.json, .seeds.json, .pareto.json or a picked point")->required();
  cmd.add_option("--rel-tol", a.rel_tol, "relative tolerance, in [0, 1]")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const double v = std::strtod(text.c_str(), nullptr);
            return std::isfinite(v) && v >= 0 && v <= 1 ? "" : "must be a number in [0, 1], got " + text;
          },
          "[0, 1]"));
  add_threads(cmd, a.threads);
}

void declare_show(CLI::App& cmd, ShowArgs& a) {
  cmd.add_option("files", a.files, "result files (.tuned.json, .seeds.json, .pareto.json, .pick.json, .robustness.json)")
      ->required();
  cmd.add_flag("--brief", a.brief, "one line per result");
}

struct NoArgs {};
void declare_nothing(CLI::App&, NoArgs&) {}
int run_laws_command(const NoArgs&) { return run_laws(); }

// ---- the table ----

/// A subcommand: its options (bound to arguments the entry owns), the checks CLI11 cannot make,
/// and the command itself.
struct Command {
  const char* name;
  const char* description;
  std::function<void(CLI::App&)> declare;
  std::function<void()> validate;  ///< InputError for arguments that do not go together
  std::function<int()> run;
};

template <class Args>
Command command(const char* name, const char* description, void (*declare)(CLI::App&, Args&),
                int (*run)(const Args&), void (*validate)(const Args&) = nullptr) {
  const auto args = std::make_shared<Args>();
  return {name, description, [args, declare](CLI::App& cmd) { declare(cmd, *args); },
          [args, validate] {
            if (validate) validate(*args);
          },
          [args, run] { return run(*args); }};
}

/// The commands, in the order of the help.
std::vector<Command> commands() {
  return {
      command("model", "print the parameter set and the model at a joint vector (JSON)", declare_model, run_model),
      command("simulate", "run one controller on one experiment: metrics JSON and a time-series CSV",
              declare_simulate, run_simulate),
      command("compare", "all controllers on all experiments: table, JSON, CSV and PNG figures", declare_compare,
              run_compare),
      command("optimise", "tune a controller's gains (a job file: space, scenarios, optimiser pipeline)",
              declare_optimise, run_optimise),
      command("laws", "every control law's gains, defaults, domains and default tuning bounds (Markdown)",
              declare_nothing, run_laws_command),
      command("pareto",
              "Pareto fronts of tracking against chattering for each controller of a job (pagmo2 NSGA-II)",
              declare_pareto, run_pareto),
      command("robustness",
              "gains over a (sampled) scenario set: percentiles, bootstrap CIs, failure rates; JSON, CSV, figure",
              declare_robustness, run_robustness, validate_robustness),
      command("ablation",
              "what makes each law chatter: the ideal loop to a loop profile one factor at a time; JSON, CSV, figure",
              declare_ablation, run_ablation),
      command("pick", "write one point of a Pareto front as a gains file", declare_pick, run_pick, validate_pick),
      command("verify", "rerun a tuned-gains result and check that its recorded costs and metrics reproduce",
              declare_verify, run_verify),
      command("show", "print the report of result files: tuned, seed-study, Pareto, picked-point or robustness",
              declare_show, run_show),
  };
}

}  // namespace

int main(int argc, char** argv) {
#ifdef SMCTUNE_MPI
  // under mpirun every rank runs the whole command; evaluations are shared (ranks.hpp)
  smctune::cli::MpiSession mpi(argc, argv);
#endif
  smctune::set_local_stop(&smctune::cli::stop_requested());
  CLI::App app{"smctune: tune sliding-mode controllers of robot arms (the paper's UR5, the other UR arms, any serial arm from URDF)", "smctune"};
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and exit");
  app.require_subcommand(0, 1);
  const std::vector<Command> table = commands();
  std::vector<CLI::App*> subcommands;
  for (const Command& c : table) {
    subcommands.push_back(app.add_subcommand(c.name, c.description));
    c.declare(*subcommands.back());
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "smctune: error: %s (see --help)\n", e.what());
    return 2;
  }
  if (show_version) {
    std::printf("%s\n", version_text().c_str());
    return 0;
  }
  // one line on stderr and the exit code; under mpirun the whole job ends (no rank may wait forever)
  const auto report = [&](int code, const std::string& message) {
#ifdef SMCTUNE_MPI
    if (mpi.ranks() > 1) mpi.fail(code, message);
#endif
    std::fprintf(stderr, "smctune: %s\n", message.c_str());
    return code;
  };
  try {
    reject_empty_values(app);
    for (std::size_t k = 0; k < table.size(); ++k)
      if (app.got_subcommand(subcommands[k])) {
        table[k].validate();
        return table[k].run();
      }
    std::fputs(app.help().c_str(), stdout);
  } catch (const smctune::InputError& e) {
    return report(2, std::string("error: ") + e.what());
  } catch (const std::logic_error& e) {  // a defect of the program, never the user's input
    return report(3, std::string("internal error (a defect, please report it): ") + e.what());
  } catch (const std::exception& e) {  // the environment: memory, a library that failed
    return report(1, std::string("error: ") + e.what());
  }
  return 0;
}
