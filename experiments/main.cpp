// smctune: the command-line front end. Every user error ends as one line on stderr and exit code 2.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "smctune/dynamics.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/model.hpp"
#include "smctune/version.hpp"

namespace {

using nlohmann::json;
using namespace smctune;

constexpr double kPi = 3.14159265358979323846;

json vec_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

json mat_json(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec_json(m.row(r).transpose()));
  return rows;
}

Vec6 joint_vector(const std::vector<double>& v, const std::string& flag) {
  if (v.size() != static_cast<std::size_t>(kDof))
    throw InputError(flag + ": expected " + std::to_string(kDof) + " comma-separated values, got " +
                     std::to_string(v.size()));
  Vec6 q;
  for (int i = 0; i < kDof; ++i) {
    if (!std::isfinite(v[i]))
      throw InputError(flag + "[" + std::to_string(i) + "]: must be finite (got " +
                       std::to_string(v[i]) + ")");
    q[i] = v[i];
  }
  return q;
}

std::string version_text() {
  return std::string("smctune ") + kVersion + " (commit " + git_commit() + ", Eigen " +
         kEigenVersion + ")";
}

struct ModelArgs {
  std::string params = "paper";
  std::vector<double> q;
  std::vector<double> dq;
};

/// `model`: the active parameter set and, at a joint vector, the tool pose, G(q), M(q), C(q,dq)dq.
int run_model(const ModelArgs& args) {
  const RobotModel model(resolve_robot_params(args.params));
  // default: the paper's initial configuration, read as CoppeliaSim angles (docs/MODEL.md)
  const Vec6 q = args.q.empty()
                     ? (Vec6() << 0, 11 * kPi / 18, 5 * kPi / 6, -kPi / 2, kPi / 2, 0).finished()
                     : joint_vector(args.q, "--q");
  Workspace ws;
  const Pose T = tool_pose(model, q);
  json out = {{"parameter_set", to_json(model.params())},
              {"q", vec_json(q)},
              {"tool_pose",
               {{"position", vec_json(T.translation())}, {"rotation", mat_json(T.linear())}}},
              {"gravity_torque", vec_json(gravity_torque(model, ws, q))},
              {"mass_matrix", mat_json(mass_matrix(model, ws, q))}};
  if (!args.dq.empty()) {
    const Vec6 dq = joint_vector(args.dq, "--dq");
    out["dq"] = vec_json(dq);
    out["coriolis_torque"] = vec_json(coriolis_torque(model, ws, q, dq));
  }
  std::cout << out.dump(2) << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"smctune: tune sliding-mode controllers of the UR5 arm", "smctune"};
  app.set_version_flag("--version", version_text());
  app.require_subcommand(0, 1);

  ModelArgs model_args;
  CLI::App* model_cmd =
      app.add_subcommand("model", "print the parameter set and the model at a joint vector (JSON)");
  model_cmd->add_option("--params", model_args.params,
                        "parameter set: a shipped name (paper, ur-official) or a .json file")
      ->capture_default_str();
  model_cmd->add_option("--q", model_args.q,
                        "joint angles [rad], 6 comma-separated values "
                        "(default: the paper's initial configuration)")
      ->delimiter(',');
  model_cmd->add_option("--dq", model_args.dq,
                        "joint velocities [rad/s], 6 comma-separated values; adds C(q,dq)dq")
      ->delimiter(',');

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "smctune: error: %s (see --help)\n", e.what());
    return 2;
  }

  try {
    if (app.got_subcommand(model_cmd) || app.get_subcommands().empty()) return run_model(model_args);
  } catch (const InputError& e) {
    std::fprintf(stderr, "smctune: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "smctune: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
