// `pareto` and `pick`: Pareto fronts of several controllers from the terminal, and one front point
// as a gains file.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include <omp.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"
#include "smctune/pareto.hpp"
#include "smctune/provenance.hpp"
#include "smctune/ranks.hpp"
#include "smctune/tuning.hpp"

namespace smctune::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// A label from a file name for the figure's data (never its script): safe characters only.
std::string label_of(const std::string& path) {
  std::string s = fs::path(path).filename().string();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return s;
}

std::string front_csv(const json& result) {
  std::ostringstream os;
  os.precision(10);
  os << "controller,index";
  for (const json& o : result.at("objectives")) os << ',' << o.get<std::string>();
  os << ",parameters\n";
  for (const json& c : result.at("controllers"))
    for (const json& p : c.at("front")) {
      os << c.at("controller").get<std::string>() << ',' << p.at("index").get<long>();
      for (const json& o : result.at("objectives")) os << ',' << p.at("objectives").at(o.get<std::string>()).get<double>();
      std::string params;
      for (const auto& item : p.at("parameters").items())
        params += (params.empty() ? "" : " ") + item.key() + "=" + format_value(item.value().get<double>());
      os << ",\"" << params << "\"\n";
    }
  return os.str();
}

/// points.csv for the figure: kind (paper, mark), label, controller, tracking, chattering, feasible.
std::string points_csv(const json& result) {
  std::ostringstream os;
  os.precision(10);
  os << "kind,label,controller,tracking,chattering,feasible\n";
  for (const json& c : result.at("controllers")) {
    const json& o = c.at("paper").at("objectives");
    os << "paper,paper " << c.at("controller").get<std::string>() << ',' << c.at("controller").get<std::string>() << ','
       << o.at("tracking").get<double>() << ',' << o.at("chattering").get<double>() << ','
       << (c.at("paper").at("feasible").get<bool>() ? 1 : 0) << '\n';
  }
  for (const json& m : result.at("marks")) {
    const json& o = m.at("objectives");
    os << "mark," << m.at("label").get<std::string>() << ',' << m.at("gains").at("controller").get<std::string>() << ','
       << o.at("tracking").get<double>() << ',' << o.at("chattering").get<double>() << ','
       << (m.at("feasible").get<bool>() ? 1 : 0) << '\n';
  }
  return os.str();
}

/// The overlay of every controller's front (tracking against chattering, log axes), the paper-gains
/// points (open when infeasible) and the marks. Controller names are the toolkit's own; labels
/// come from the data file, never from the script.
std::string figure_script(const std::string& name, const json& result, std::optional<ChatteringMeasure> measure) {
  const char* chattering = "chattering: mean torque variation [N m/s]";
  if (measure == ChatteringMeasure::averaged_power) chattering = "chattering: mean averaged power [N^2 m^2]";
  if (measure == ChatteringMeasure::applied_torque_variation)
    chattering = "chattering: mean torque variation of the applied torque [N m/s]";
  if (measure == ChatteringMeasure::applied_averaged_power)
    chattering = "chattering: mean averaged power of the applied torque [N^2 m^2]";
  std::ostringstream os;
  os << "# Pareto fronts: tracking against chattering. Run from this folder: gnuplot " << name << ".gp\n"
     << "set terminal pngcairo size 1400,900 font 'sans,11'\n"
     << "set output '" << name << ".png'\n"
     << "set datafile separator comma\n"
     << "set logscale xy\n"
     << "set grid\n"
     << "set key outside right noenhanced\n"
     << "set xlabel 'tracking: mean tool RMS error over the scenarios [mm]'\n"
     << "set ylabel '" << chattering << "'\n"
     << "set title 'Pareto fronts of feasible points; paper gains (squares) and marked gains (triangles) evaluated on the same scenarios'\n"
     << "plot ";
  bool first = true;
  for (const json& c : result.at("controllers"))
    for (const LawDescriptor* law : laws())
      if (c.at("controller") == law->name) {
        const struct {
          const char* id;
          const char* label;
          const char* colour;
        } s{law->name, law->title, law->colour};
        os << (first ? "" : ", \\\n     ") << "'" << name << ".front.csv' using (strcol(1) eq '" << s.id
           << "' ? $3 : NaN):4 with linespoints pt 7 ps 0.8 lw 1.5 lc rgb '" << s.colour << "' title '" << s.label
           << " front', \\\n     '" << name << ".points.csv' using (strcol(3) eq '" << s.id
           << "' && strcol(1) eq 'paper' && $6 > 0 ? $4 : NaN):5 with points pt 5 ps 2 lc rgb '" << s.colour
           << "' title '" << s.label << " paper gains (feasible)'"
           << ", \\\n     '" << name << ".points.csv' using (strcol(3) eq '" << s.id
           << "' && strcol(1) eq 'paper' && $6 == 0 ? $4 : NaN):5 with points pt 4 ps 2 lc rgb '" << s.colour
           << "' title '" << s.label << " paper gains (infeasible)'"
           << ", \\\n     '" << name << ".points.csv' using (strcol(3) eq '" << s.id
           << "' && strcol(1) eq 'mark' ? $4 : NaN):5 with points pt 9 ps 2 lc rgb '" << s.colour << "' notitle"
           << ", \\\n     '" << name << ".points.csv' using (strcol(3) eq '" << s.id
           << "' && strcol(1) eq 'mark' ? $4 : NaN):5:2 with labels offset 1,1 left font ',9' noenhanced notitle";
        first = false;
      }
  os << "\n";
  return os.str();
}

class ParetoProgressLine {
 public:
  ParetoProgressLine(const ParetoJob& job, bool quiet) : job_(job), quiet_(quiet), tty_(isatty(fileno(stderr))) {}
  void update(const ParetoProgress& p) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    const bool last = p.generation == job_.search.generations;
    if (!last && p.generation > 0 && now - shown_ < std::chrono::milliseconds(tty_ ? 500 : 5000)) return;
    shown_ = now;
    // time left: the generations still to run, of this and the next controllers, at the mean rate
    const double done = static_cast<double>(p.controller * (job_.search.generations + 1) + p.generation + 1);
    const double all = static_cast<double>(job_.spaces.size() * (job_.search.generations + 1));
    const double left = p.seconds / done * (all - done);
    double box = 1;
    for (double r : job_.reference) box *= r;
    std::fprintf(stderr, "%s[%s %d/%d] %ld evaluations, front %zu points, hypervolume %.4f of the box, %.1f s, ~%.0f s left%s",
                 tty_ ? "\r" : "", job_.spaces[p.controller].law().name, p.generation, job_.search.generations,
                 p.evaluations, p.front_size, p.hypervolume / box, p.seconds, left, tty_ ? "   " : "\n");
    if (tty_ && last) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

 private:
  const ParetoJob& job_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point shown_{};
};

void print_result(const json& r) {
  std::printf("%-9s %7s %6s %12s %12s %12s %14s %16s\n", "control", "front", "gens", "evaluations", "best track",
              "best chatter", "hypervolume", "paper gains");
  for (const json& c : r.at("controllers")) {
    double t = INFINITY, ch = INFINITY;
    for (const json& p : c.at("front")) {
      t = std::min(t, p.at("objectives").at("tracking").get<double>());
      ch = std::min(ch, p.at("objectives").at("chattering").get<double>());
    }
    std::printf("%-9s %7zu %6d %12ld %9.4g mm %12.5g %13.4f%% %16s\n", c.at("controller").get<std::string>().c_str(),
                c.at("front").size(), c.at("generations").get<int>(), c.at("evaluations").get<long>(), t, ch,
                100 * c.at("hypervolume_share").get<double>(),
                c.at("paper").at("feasible").get<bool>() ? "feasible" : "infeasible");
    for (const json& e : c.at("epsilon"))
      if (e.at("found").get<bool>())
        std::printf("  epsilon check at chattering <= %.5g: tracking %.5g mm, the front %s (%+.2f%%)\n",
                    e.at("eps").get<double>(), e.at("point").at("objectives").at("tracking").get<double>(),
                    e.at("front_tracking").is_number() ? fmt("%.5g mm", e.at("front_tracking").get<double>()).c_str() : "none",
                    100 * e.at("improvement").get<double>());
      else
        std::printf("  epsilon check at chattering <= %.5g: no feasible point found\n", e.at("eps").get<double>());
  }
  std::printf("share of the row's front dominated by the column's front:\n%-9s", "");
  for (const json& c : r.at("controllers")) std::printf(" %9s", c.at("controller").get<std::string>().c_str());
  std::printf("\n");
  for (const json& a : r.at("controllers")) {
    std::printf("%-9s", a.at("controller").get<std::string>().c_str());
    for (const json& b : r.at("controllers"))
      if (a.at("controller") == b.at("controller"))
        std::printf(" %9s", "-");
      else
        std::printf(" %8.1f%%", 100 * r.at("dominance").at(a.at("controller").get<std::string>())
                                          .at(b.at("controller").get<std::string>()).get<double>());
    std::printf("\n");
  }
}

}  // namespace

int run_pareto(const ParetoArgs& args) {
  const std::string path = resolve_data_file("jobs", args.config, "job");
  ParetoJob job = pareto_job_from_json(read_json_file(path), path);
  if (args.threads >= 0) job.threads = args.threads;
  if (args.max_evaluations > 0)  // per controller, the initial population included
    job.search.generations = static_cast<int>(std::max(1L, args.max_evaluations / job.search.population - 1));
  if (args.seed >= 0) job.search.seed = static_cast<std::uint64_t>(args.seed);
  if (!args.out_dir.empty()) job.out_dir = args.out_dir;
  job.threads = job.threads > 0 ? job.threads : omp_get_max_threads();
  std::vector<ParetoMark> marks;
  for (const std::string& m : args.marks) marks.push_back({label_of(m), load_gains(m)});

  const fs::path dir(job.out_dir);
  const std::string result_file = (dir / (job.name + ".pareto.json")).string();
  const std::string front_file = (dir / (job.name + ".front.csv")).string();
  const std::string points_file = (dir / (job.name + ".points.csv")).string();
  const std::string script_file = (dir / (job.name + ".gp")).string();
  const std::string checkpoint_file = (dir / (job.name + ".checkpoint.json")).string();
  const FolderLock lock(job.out_dir);
  for (const std::string& f : {result_file, front_file, points_file, script_file, checkpoint_file}) check_output_path(f);

  ParetoHooks hooks;
  const json recorded_job = to_json(job);
  const auto same_job = [&](json a) {
    json b = recorded_job;
    a.erase("threads");
    b.erase("threads");
    return a == b;
  };
  if (args.resume) {
    if (!fs::exists(checkpoint_file)) throw InputError(checkpoint_file + ": nothing to resume from");
    const json doc = read_json_file(checkpoint_file);
    const JsonReader cr(doc, checkpoint_file);
    cr.allow_keys({"job", "checkpoint"});
    if (!same_job(cr.object("job").node()))
      throw InputError(checkpoint_file + ": job: the checkpoint was written by a different job configuration "
                       "(resume with the same file and flags)");
    hooks.resume = pareto_checkpoint_from_json(cr.object("checkpoint").node(), checkpoint_file);
    std::fprintf(stderr, "smctune: resuming %s at controller %zu, generation %d\n", job.name.c_str(),
                 hooks.resume->finished.size() + 1, hooks.resume->generation);
  }
  ParetoProgressLine progress(job, args.quiet);
  const StopSignals signals;
  hooks.stop = &run_stop_flag();
  hooks.on_generation = [&](const ParetoProgress& p) { progress.update(p); };
  hooks.on_checkpoint = [&](const ParetoCheckpoint& c) {
    const json doc = {{"job", recorded_job}, {"checkpoint", to_json(c)}};
    write_file_atomic(checkpoint_file, dump_json(doc, checkpoint_file, 1) + "\n");
  };
  json result = run_pareto(job, marks, hooks);
  json prov = provenance();
  const json versions = optimiser_versions();
  for (const auto& item : versions.items()) prov["libraries"][item.key()] = item.value();
  result["provenance"] = prov;
  const bool interrupted = result.at("interrupted").get<bool>();

  OutputSet files;
  files.add(result_file, dump_json(result, result_file) + "\n");
  files.add(front_file, front_csv(result));
  files.add(points_file, points_csv(result));
  files.add(script_file, figure_script(job.name, result, job.chattering_measure));
  files.commit();
  if (!interrupted && is_root_rank()) fs::remove(checkpoint_file);
  std::string figure = "figure skipped (--no-figures)";
  if (args.figures)
    figure = run_program(job.out_dir, {"gnuplot", job.name + ".gp"}, job.name + ".gnuplot.log") == 0
                 ? "figure " + (dir / (job.name + ".png")).string()
                 : "figure failed (see " + (dir / (job.name + ".gnuplot.log")).string() + ")";
  print_result(result);
  std::fprintf(stderr, "smctune: %s%s: wrote %s, %s; %s\n", job.name.c_str(),
               interrupted ? " (interrupted: the fronts so far and a checkpoint are kept)" : "", result_file.c_str(),
               front_file.c_str(), figure.c_str());
  return interrupted ? 130 : 0;
}

int run_pick(const PickArgs& args) {
  const json doc = read_json_file(args.file);
  const JsonReader r(doc, args.file);
  if (!r.has("study") || doc.at("study") != "pareto")
    throw InputError(args.file + ": study: not a pareto result (written by smctune pareto)");
  const json& controllers = r.array("controllers");
  const json* chosen = nullptr;
  std::string names;
  for (const json& c : controllers) {
    const std::string id = JsonReader(c, args.file, "controllers[]").get_string("controller");
    names += (names.empty() ? "" : ", ") + id;
    if ((args.controller.empty() && controllers.size() == 1) || id == args.controller) chosen = &c;
  }
  if (!chosen)
    throw InputError("--controller: " + (args.controller.empty() ? std::string("required: the result has ") + names
                                                                  : "\"" + args.controller + "\" is not in the result (" + names + ")"));
  const json& front = JsonReader(*chosen, args.file, "controller").array("front");
  if (front.empty()) throw InputError(args.file + ": the front of " + args.controller + " is empty");
  long index = -1;
  if (args.index >= 0) {
    if (args.index >= static_cast<long>(front.size()))
      throw InputError("--index: " + std::to_string(args.index) + " is beyond the front's " + std::to_string(front.size()) + " points");
    index = args.index;
  } else {
    // the best point in one objective under a bound on the other
    const bool by_chattering = std::isfinite(args.max_chattering);
    const double bound = by_chattering ? args.max_chattering : args.max_tracking;
    const char* limited = by_chattering ? "chattering" : "tracking";
    const char* minimised = by_chattering ? "tracking" : "chattering";
    for (std::size_t i = 0; i < front.size(); ++i) {
      const json& o = front[i].at("objectives");
      if (o.at(limited).get<double>() > bound) continue;
      if (index < 0 || o.at(minimised).get<double>() < front[static_cast<std::size_t>(index)].at("objectives").at(minimised).get<double>())
        index = static_cast<long>(i);
    }
    if (index < 0)
      throw InputError(std::string("--max-") + limited + ": no front point has " + limited + " <= " + format_value(bound));
  }
  const json& point = front[static_cast<std::size_t>(index)];
  const std::string controller = chosen->at("controller");
  json out = {{"study", "pick"},
              {"tuned", point.at("gains")},
              {"controller", controller},
              {"index", index},
              {"point", point},
              {"pareto", {{"job", doc.at("job")}, {"file", fs::path(args.file).filename().string()}}},
              {"provenance", provenance()}};
  const std::string target = !args.out.empty()
                                 ? args.out
                                 : (fs::path(args.file).parent_path() /
                                    (doc.at("job").at("name").get<std::string>() + "." + controller + ".pick" +
                                     std::to_string(index) + ".tuned.json")).string();
  write_file_atomic(target, dump_json(out, target) + "\n");
  std::printf("picked %s point %ld: %s\n", controller.c_str(), index, point.at("objectives").dump().c_str());
  std::fprintf(stderr, "smctune: wrote %s (simulate -g, compare -g and verify accept it)\n", target.c_str());
  return 0;
}

}  // namespace smctune::cli
