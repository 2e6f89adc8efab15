// smctune: the command-line front end. Every user error ends as one line on stderr and exit code 2;
// a failure of the environment exits 1, a defect of the program (std::logic_error) 3.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#ifdef SMCTUNE_MPI
#include "mpi_group.hpp"
#endif
#include "smctune/ranks.hpp"
#include "smctune/search.hpp"
#include "smctune/version.hpp"

namespace {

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

}  // namespace

int main(int argc, char** argv) {
#ifdef SMCTUNE_MPI
  // under mpirun every rank runs the whole command; evaluations are shared (ranks.hpp)
  smctune::cli::MpiSession mpi(argc, argv);
#endif
  smctune::set_local_stop(&smctune::cli::stop_requested());
  CLI::App app{"smctune: tune sliding-mode controllers of the UR5 arm", "smctune"};
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and exit");
  app.require_subcommand(0, 1);

  using namespace smctune::cli;
  ModelArgs model_args;
  CLI::App* model_cmd =
      app.add_subcommand("model", "print the parameter set and the model at a joint vector (JSON)");
  model_cmd->add_option("--params", model_args.params,
                        "parameter set: a shipped name (data/robots/: paper, ur-official, ur3, ur5e, ur10, ur10e) "
                        "or a .json file")
      ->capture_default_str();
  model_cmd->add_option("--q", model_args.q,
                        "joint angles [rad], 6 comma-separated values in [-1000, 1000] "
                        "(default: the paper's initial configuration)");
  model_cmd->add_option("--dq", model_args.dq,
                        "joint velocities [rad/s], 6 comma-separated values in [-1000, 1000]; "
                        "adds C(q,dq)dq");
  model_cmd->add_option("--mjcf", model_args.mjcf,
                        "also write the parameter set as MuJoCo MJCF to this file (compiled by "
                        "MuJoCo first; docs/MODEL.md)");
  model_cmd->add_option("--mjcf-integrator", model_args.mjcf_integrator,
                        "the MJCF's <option integrator>: euler, rk4 or implicit")
      ->capture_default_str();
  model_cmd->add_option("--mjcf-timestep", model_args.mjcf_timestep,
                        "the MJCF's <option timestep> [s], in (0, 1]")
      ->capture_default_str();

  SimulateArgs sim_args;
  CLI::App* sim_cmd = app.add_subcommand(
      "simulate", "run one controller on one experiment: metrics JSON and a time-series CSV");
  sim_cmd->add_option("-e,--experiment", sim_args.experiment,
                      "experiment: a shipped name (circle-uniform, circle-disturbed, "
                      "circle-nonuniform, square-nonuniform) or a .json file")
      ->capture_default_str();
  sim_cmd->add_option("-c,--controller", sim_args.controller,
                      "controller with the paper's gains: ctc, smc-erl, smc-ierl")
      ->capture_default_str();
  sim_cmd->add_option("-g,--gains", sim_args.gains_file,
                      "gains JSON (data/gains/*.json format, or a tuned-gains result); "
                      "overrides --controller");
  sim_cmd->add_option("-o,--out", sim_args.out_dir, "output directory")->capture_default_str();

  CompareArgs cmp_args;
  CLI::App* cmp_cmd = app.add_subcommand(
      "compare", "all controllers on all experiments: table, JSON, CSV and PNG figures");
  cmp_cmd->add_option("-e,--experiments", cmp_args.experiments,
                      "experiments (names or files), comma-separated (default: the paper's four)");
  cmp_cmd->add_option("-g,--gains", cmp_args.gains_files,
                      "gains JSON replacing the paper gains of its controller (repeatable)");
  cmp_cmd->add_option("-o,--out", cmp_args.out_dir, "output directory")->capture_default_str();
  cmp_cmd->add_flag("!--no-figures", cmp_args.figures, "skip the gnuplot figures");
  cmp_cmd->add_option("--write-golden", cmp_args.golden_out,
                      "also write the regression golden file (only with the paper gains)");

  OptimiseArgs opt_args;
  CLI::App* opt_cmd = app.add_subcommand(
      "optimise", "tune a controller's gains (a job file: space, scenarios, optimiser pipeline)");
  opt_cmd->alias("optimize");
  opt_cmd->add_option("config", opt_args.config,
                      "job file, or a shipped job name (data/jobs/: default, ctc, smc-erl, stsmc, nftsmc, quick, ...)")
      ->capture_default_str();
  opt_cmd->add_option("-t,--threads", opt_args.threads, "threads (default: the job's; 0: all cores)")
      ->check(CLI::Range(0, 1024));
  opt_cmd->add_option("--max-evaluations", opt_args.max_evaluations,
                      "replace every stage's evaluation budget")
      ->check(CLI::Range(1L, smctune::kMaxEvaluations));
  CLI::Option* seed_opt = opt_cmd->add_option("--seed", opt_args.seed, "one run, stage i seeded with S + i")
      ->check(CLI::Range(0LL, 1000000000000LL));
  opt_cmd->add_option("--seeds", opt_args.seeds,
                      "a seed study: one run per seed (\"1-5\", \"1,3,8\") and a summary <name>.seeds.json")
      ->excludes(seed_opt);
  opt_cmd->add_option("-o,--out", opt_args.out_dir, "output directory (default: the job's)");
  opt_cmd->add_flag("--resume", opt_args.resume, "continue from the job's checkpoint");
  opt_cmd->add_flag("-q,--quiet", opt_args.quiet, "no progress line");

  CLI::App* laws_cmd =
      app.add_subcommand("laws", "every control law's gains, defaults, domains and default tuning bounds (Markdown)");

  ParetoArgs par_args;
  CLI::App* par_cmd = app.add_subcommand(
      "pareto", "Pareto fronts of tracking against chattering for each controller of a job (pagmo2 NSGA-II)");
  par_cmd->add_option("config", par_args.config, "pareto job file, or a shipped job name (data/jobs/: pareto, pareto-quick)")
      ->capture_default_str();
  par_cmd->add_option("-t,--threads", par_args.threads, "threads (default: the job's; 0: all cores)")
      ->check(CLI::Range(0, 1024));
  par_cmd->add_option("--max-evaluations", par_args.max_evaluations,
                      "search budget per controller, the initial population included (sets the generations)")
      ->check(CLI::Range(1L, smctune::kMaxEvaluations));
  par_cmd->add_option("--seed", par_args.seed, "replaces the job's seed")->check(CLI::Range(0LL, 1000000000000LL));
  par_cmd->add_option("-o,--out", par_args.out_dir, "output directory (default: the job's)");
  par_cmd->add_option("--mark", par_args.marks, "a gains file to mark on the figure (repeatable)");
  par_cmd->add_flag("--resume", par_args.resume, "continue from the job's checkpoint");
  par_cmd->add_flag("-q,--quiet", par_args.quiet, "no progress line");
  par_cmd->add_flag("!--no-figures", par_args.figures, "skip the gnuplot figure");

  RobustnessArgs rob_args;
  CLI::App* rob_cmd = app.add_subcommand(
      "robustness", "gains over a (sampled) scenario set: percentiles, bootstrap CIs, failure rates; JSON, CSV, figure");
  rob_cmd->add_option("-g,--gains", rob_args.gains_files,
                      "gains files, tuned results or shipped names (data/gains/: ctc, smc-erl, smc-ierl, ...)")
      ->required();
  CLI::Option* rob_exp = rob_cmd->add_option("-e,--experiments", rob_args.experiments,
                                             "experiments (names or files), comma-separated: one scenario each");
  CLI::Option* rob_set = rob_cmd->add_option("--set", rob_args.set,
                                             "robustness set file or shipped name (data/robustness/: sampled-64, ...)");
  rob_exp->excludes(rob_set);
  rob_cmd->add_option("-o,--out", rob_args.out_dir, "output directory")->capture_default_str();
  rob_cmd->add_option("-t,--threads", rob_args.threads, "threads per rank (0: all cores)")->check(CLI::Range(0, 1024));
  rob_cmd->add_option("--bootstrap-seed", rob_args.bootstrap_seed, "replaces the set's bootstrap seed")
      ->check(CLI::Range(0LL, 1000000000000LL));
  rob_cmd->add_flag("!--no-figures", rob_args.figures, "skip the gnuplot figure");

  AblationArgs abl_args;
  CLI::App* abl_cmd = app.add_subcommand(
      "ablation", "what makes each law chatter: the ideal loop to a loop profile one factor at a time; JSON, CSV, figure");
  abl_cmd->add_option("--profile", abl_args.profile, "loop profile (data/loops/) with <group>-<profile> experiments")
      ->capture_default_str();
  abl_cmd->add_option("-g,--gains", abl_args.gains_files, "tuned gains (one file per law at most): a second set of rows");
  abl_cmd->add_option("--duration", abl_args.duration, "shorter runs [s] (0: the experiments' own)")
      ->check(CLI::Range(0.0, 1e4));
  abl_cmd->add_option("-o,--out", abl_args.out_dir, "output directory")->capture_default_str();
  abl_cmd->add_option("-t,--threads", abl_args.threads, "threads (0: all cores)")->check(CLI::Range(0, 1024));
  abl_cmd->add_flag("!--no-figures", abl_args.figures, "skip the gnuplot figure");

  PickArgs pick_args;
  CLI::App* pick_cmd = app.add_subcommand("pick", "write one point of a Pareto front as a gains file");
  pick_cmd->add_option("file", pick_args.file, "a .pareto.json written by pareto")->required();
  pick_cmd->add_option("--controller", pick_args.controller, "whose front (needed when the result has several)");
  CLI::Option* by_index = pick_cmd->add_option("--index", pick_args.index, "the front point of this index")
                              ->check(CLI::NonNegativeNumber);
  CLI::Option* by_chat = pick_cmd->add_option("--max-chattering", pick_args.max_chattering,
                                              "the best-tracking point with chattering <= this [N m/s]")
                             ->check(CLI::PositiveNumber);
  CLI::Option* by_track = pick_cmd->add_option("--max-tracking", pick_args.max_tracking,
                                               "the least-chattering point with tracking <= this [mm]")
                              ->check(CLI::PositiveNumber);
  by_index->excludes(by_chat)->excludes(by_track);
  by_chat->excludes(by_track);
  pick_cmd->add_option("-o,--out", pick_args.out, "output file (default: next to the result)");

  VerifyArgs ver_args;
  CLI::App* ver_cmd = app.add_subcommand(
      "verify", "rerun a tuned-gains result and check that its recorded costs and metrics reproduce");
  ver_cmd->add_option("file", ver_args.file, "a result: .tuned.json, .seeds.json, .pareto.json or a picked point")
      ->required();
  ver_cmd->add_option("--rel-tol", ver_args.rel_tol, "relative tolerance, in [0, 1]")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const double v = std::strtod(text.c_str(), nullptr);
            return std::isfinite(v) && v >= 0 && v <= 1 ? "" : "must be a number in [0, 1], got " + text;
          },
          "[0, 1]"));
  ver_cmd->add_option("-t,--threads", ver_args.threads, "threads (0: all cores)")
      ->check(CLI::Range(0, 1024));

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
    if (app.got_subcommand(sim_cmd)) return run_simulate(sim_args);
    if (app.got_subcommand(cmp_cmd)) return run_compare(cmp_args);
    if (app.got_subcommand(model_cmd)) return run_model(model_args);
    if (app.got_subcommand(opt_cmd)) return run_optimise(opt_args);
    if (app.got_subcommand(ver_cmd)) return run_verify(ver_args);
    if (app.got_subcommand(par_cmd)) return run_pareto(par_args);
    if (app.got_subcommand(laws_cmd)) return run_laws();
    if (app.got_subcommand(abl_cmd)) return run_ablation(abl_args);
    if (app.got_subcommand(rob_cmd)) {
      if (rob_args.experiments.empty() && rob_args.set.empty())
        throw smctune::InputError("robustness: give -e EXPERIMENTS or --set FILE");
      return run_robustness(rob_args);
    }
    if (app.got_subcommand(pick_cmd)) {
      if (pick_args.index < 0 && !std::isfinite(pick_args.max_chattering) && !std::isfinite(pick_args.max_tracking))
        throw smctune::InputError("pick: give --index, --max-chattering or --max-tracking");
      return run_pick(pick_args);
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
