// Per-call cost of the generic chain kernels (chain.hpp) next to the UR kernels (dynamics.hpp) on the
// paper's UR5 set (the chain from chain_from_dh), and of the generic kernels on random 7- and
// 12-joint chains; each in both kernel forms (fixed_size: loops unrolled for the chain's n;
// run_time: one loop for every n), and KDL's RNEA and forward dynamics on the UR5 for scale. The
// shipped Panda (data/robots/panda.urdf, issue #20's speed bar) through load_urdf, next to KDL built
// by kdl_parser from the same file (Tree::getChain(panda_link0, panda_link7): the seven moving
// segments, no fixed one). The tangent kernels (inverse_dynamics_tangent with P = 7 and 27
// directions, forward_dynamics_tangent with P = 7) on the Panda and the UR5 chain, next to the value
// kernel they differentiate.
// Every benchmark cycles through a pool of kPool random states. After the runs a table gives each
// median (with --benchmark_repetitions) and its ratio to the UR kernel's, e.g.
//   bench_chain --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "bench_main.hpp"
#include "kdl_chain.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/chain.hpp"
#include "smctune/dynamics.hpp"
#include "smctune/urdf.hpp"

namespace {

using namespace smctune;

constexpr int kPool = 256;  // power of two: the index wraps with a mask

double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

/// A random n-joint chain (arbitrary origins and axes, full inertias, joint 2 prismatic), as
/// tests/test_chain.cpp draws them.
Chain random_chain(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto v3 = [&](double lo, double hi) { return Vec3(uniform(rng, lo, hi), uniform(rng, lo, hi), uniform(rng, lo, hi)); };
  auto rot = [&] { return rpy_rotation(uniform(rng, -kPi, kPi), uniform(rng, -1.5, 1.5), uniform(rng, -kPi, kPi)); };
  Chain c;
  c.name = "random" + std::to_string(n);
  for (int k = 0; k < n; ++k) {
    ChainJoint J;
    J.type = k == 1 ? JointType::prismatic : JointType::revolute;
    J.origin.linear() = rot();
    J.origin.translation() = v3(-0.3, 0.3);
    J.axis = k % 3 == 0 ? Vec3::UnitZ() : v3(-1, 1).normalized();
    J.armature = 0.05;
    J.inertial.mass = uniform(rng, 0.3, 5);
    J.inertial.com = v3(-0.15, 0.15);
    J.inertial.rotation = rot();
    const double a = uniform(rng, 0.01, 0.1), b = uniform(rng, 0.01, 0.1);
    const Mat3 P = rot();
    J.inertial.inertia = P * Vec3(a, b, 0.5 * (std::abs(a - b) + a + b)).asDiagonal() * P.transpose();
    c.joints.push_back(J);
  }
  c.gravity = Vec3(0.8, -1.3, -9.6);
  return c;
}

struct States {
  std::vector<VecN> q, dq, qdd, tau;
  std::vector<Vec6> q6, dq6, qdd6, tau6;  // the same values for the UR kernels (n = 6)
  std::vector<KDL::JntArray> kq, kdq, kqdd, ktau;  // the same values for KDL
  States(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    auto draw = [&](double lo, double hi) {
      VecN v(n);
      for (int i = 0; i < n; ++i) v[i] = uniform(rng, lo, hi);
      return v;
    };
    for (int s = 0; s < kPool; ++s) {
      q.push_back(draw(-kPi, kPi));
      dq.push_back(draw(-kPi, kPi));
      qdd.push_back(draw(-10, 10));
      tau.push_back(draw(-50, 50));
      if (n == kDof) {
        q6.push_back(q.back());
        dq6.push_back(dq.back());
        qdd6.push_back(qdd.back());
        tau6.push_back(tau.back());
      }
      auto jnt = [n](const VecN& v) {
        KDL::JntArray a(static_cast<unsigned>(n));
        a.data = v;
        return a;
      };
      kq.push_back(jnt(q.back()));
      kdq.push_back(jnt(dq.back()));
      kqdd.push_back(jnt(qdd.back()));
      ktau.push_back(jnt(tau.back()));
    }
  }
};

/// The shipped Panda: ours from load_urdf, KDL's from kdl_parser on the same file. Not copyable or
/// movable (KDL's solvers hold a reference to the chain).
struct Panda {
  std::string path = data_dir() + "/robots/panda.urdf";
  ChainModel model{load_urdf(path).chain};
  KDL::Chain chain = kdl_chain(path);  // before the solvers, which hold a reference to it
  KDL::Vector gravity{model.gravity().x(), model.gravity().y(), model.gravity().z()};
  KDL::ChainIdSolver_RNE id{chain, gravity};
  KDL::ChainFdSolver_RNE fd{chain, gravity};  // ChainDynParam's M, RNEA's C dq + G, an LDL solve
  KDL::Wrenches no_wrench{chain.getNrOfSegments(), KDL::Wrench::Zero()};
  KDL::JntArray qdd{7}, tau{7};
  Panda() = default;
  Panda(const Panda&) = delete;
  Panda& operator=(const Panda&) = delete;
  /// kdl_parser's tree of the file, from the root to the last moving link; exits on failure.
  static KDL::Chain kdl_chain(const std::string& file) {
    KDL::Tree tree;
    KDL::Chain c;
    if (!kdl_parser::treeFromFile(file, tree) || !tree.getChain("panda_link0", "panda_link7", c) ||
        c.getNrOfJoints() != 7 || c.getNrOfSegments() != 7) {
      std::fprintf(stderr, "bench_chain: kdl_parser could not build the Panda's chain from %s\n", file.c_str());
      std::exit(1);
    }
    return c;
  }
};

struct Fixture {
  RobotParams ur5 = resolve_robot_params("paper");
  RobotModel ur{ur5};
  Workspace uws;
  kdl::KdlArm arm{ur5};
  std::map<std::string, ChainModel> chains;  // "6_fixed", "6_run_time", "7_fixed", ...
  std::map<int, States> states;
  Panda panda;  // states: those of n = 7
  Fixture() {
    for (ChainKernels k : {ChainKernels::fixed_size, ChainKernels::run_time}) {
      const std::string tail = k == ChainKernels::fixed_size ? "_fixed" : "_run_time";
      chains.emplace("6" + tail, ChainModel(chain_from_dh(ur5), {k}));
      chains.emplace("7" + tail, ChainModel(random_chain(7, 7), {k}));
      chains.emplace("12" + tail, ChainModel(random_chain(12, 12), {k}));
    }
    for (int n : {6, 7, 12}) states.emplace(n, States(n, 42 + static_cast<std::uint64_t>(n)));
  }
};

Fixture* fx = nullptr;

/// Runs body(k) once per iteration, k cycling through the pool.
template <class F>
void cycle(benchmark::State& st, F&& body) {
  unsigned k = 0;
  for (auto _ : st) {
    body(k);
    k = (k + 1) & (kPool - 1);
  }
}

// ---- the UR kernel and KDL (UR5) ------------------------------------------------------------------
void ur_fd(benchmark::State& st) {
  const States& s = fx->states.at(6);
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(forward_dynamics(fx->ur, fx->uws, s.q6[k], s.dq6[k], s.tau6[k])); });
}
void ur_mnle(benchmark::State& st) {
  const States& s = fx->states.at(6);
  Mat6 M;
  Vec6 nle;
  cycle(st, [&](unsigned k) {
    mass_matrix_and_nonlinear_effects(fx->ur, fx->uws, s.q6[k], s.dq6[k], M, nle);
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(nle.data());
    benchmark::ClobberMemory();
  });
}
void ur_rnea(benchmark::State& st) {
  const States& s = fx->states.at(6);
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(inverse_dynamics(fx->ur, fx->uws, s.q6[k], s.dq6[k], s.qdd6[k])); });
}
/// KDL's forward dynamics and RNEA on an arm `a` (the UR5's KdlArm or the Panda's), states of `s`.
template <class A>
void kdl_fd(benchmark::State& st, A& a, const States& s) {
  cycle(st, [&](unsigned k) {
    a.fd.CartToJnt(s.kq[k], s.kdq[k], s.ktau[k], a.no_wrench, a.qdd);
    benchmark::DoNotOptimize(&a.qdd);
    benchmark::ClobberMemory();
  });
}
template <class A>
void kdl_rnea(benchmark::State& st, A& a, const States& s) {
  cycle(st, [&](unsigned k) {
    a.id.CartToJnt(s.kq[k], s.kdq[k], s.kqdd[k], a.no_wrench, a.tau);
    benchmark::DoNotOptimize(&a.tau);
    benchmark::ClobberMemory();
  });
}

// ---- the Panda: the generic kernel and KDL from kdl_parser ----------------------------------------
void panda_fd(benchmark::State& st) {
  const States& s = fx->states.at(7);
  ChainWorkspace ws;
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(forward_dynamics(fx->panda.model, ws, s.q[k], s.dq[k], s.tau[k])); });
}
void panda_rnea(benchmark::State& st) {
  const States& s = fx->states.at(7);
  ChainWorkspace ws;
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(inverse_dynamics(fx->panda.model, ws, s.q[k], s.dq[k], s.qdd[k])); });
}
// ---- the tangent kernels (Jets) ------------------------------------------------------------------
/// P random directions of n joints (the cost does not depend on their values).
TangentN directions(int n, int P, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  TangentN D(n, P);
  for (int c = 0; c < P; ++c)
    for (int i = 0; i < n; ++i) D(i, c) = uniform(rng, -1, 1);
  return D;
}
/// inverse_dynamics_tangent with P directions of q, dq and qdd.
void rnea_tangent(benchmark::State& st, const ChainModel& m, const States& s, int P) {
  const TangentN dQ = directions(m.dof(), P, 1), dV = directions(m.dof(), P, 2), dA = directions(m.dof(), P, 3);
  TangentN dtau;
  VecN tau;
  cycle(st, [&](unsigned k) {
    inverse_dynamics_tangent(m, s.q[k], s.dq[k], s.qdd[k], dQ, dV, dA, dtau, &tau);
    benchmark::DoNotOptimize(dtau.data());
    benchmark::ClobberMemory();
  });
}
/// forward_dynamics_tangent with P directions of q, dq and tau (at the pool's qdd: the cost does
/// not depend on qdd being FD(q, dq, tau)).
void fd_tangent(benchmark::State& st, const ChainModel& m, const States& s, int P) {
  const TangentN dQ = directions(m.dof(), P, 1), dV = directions(m.dof(), P, 2), dU = directions(m.dof(), P, 3);
  ChainWorkspace ws;
  TangentN dqdd;
  cycle(st, [&](unsigned k) {
    forward_dynamics_tangent(m, ws, s.q[k], s.dq[k], s.qdd[k], dQ, dV, dU, dqdd);
    benchmark::DoNotOptimize(dqdd.data());
    benchmark::ClobberMemory();
  });
}

// ---- the generic kernel ------------------------------------------------------------------------
void chain_fd(benchmark::State& st, const std::string& chain, int n) {
  const ChainModel& m = fx->chains.at(chain);
  const States& s = fx->states.at(n);
  ChainWorkspace ws;
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(forward_dynamics(m, ws, s.q[k], s.dq[k], s.tau[k])); });
}
void chain_mnle(benchmark::State& st, const std::string& chain, int n) {
  const ChainModel& m = fx->chains.at(chain);
  const States& s = fx->states.at(n);
  ChainWorkspace ws;
  MatN M;
  VecN nle;
  cycle(st, [&](unsigned k) {
    mass_matrix_and_nonlinear_effects(m, ws, s.q[k], s.dq[k], M, nle);
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(nle.data());
    benchmark::ClobberMemory();
  });
}
void chain_rnea(benchmark::State& st, const std::string& chain, int n) {
  const ChainModel& m = fx->chains.at(chain);
  const States& s = fx->states.at(n);
  ChainWorkspace ws;
  cycle(st, [&](unsigned k) { benchmark::DoNotOptimize(inverse_dynamics(m, ws, s.q[k], s.dq[k], s.qdd[k])); });
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::printf(
      "note: Debian's libbenchmark is built without NDEBUG and prints \"Library was built as "
      "DEBUG. Timings may be affected.\" That concerns the harness only; the code measured here "
      "(smctune, KDL) is optimised.\n");
  Fixture fixture;
  fx = &fixture;

  const char* kinds[] = {"FD", "M+nle", "RNEA"};
  using Fn = void (*)(benchmark::State&, const std::string&, int);
  const Fn generic[] = {chain_fd, chain_mnle, chain_rnea};
  const decltype(&ur_fd) ur[] = {ur_fd, ur_mnle, ur_rnea};
  const char* chains[] = {"6_fixed", "6_run_time", "7_fixed", "7_run_time", "12_fixed", "12_run_time"};
  for (int i = 0; i < 3; ++i) {
    benchmark::RegisterBenchmark((std::string(kinds[i]) + "/ur5_UR_kernel").c_str(), ur[i]);
    for (const char* c : chains) {
      const std::string name = c;
      const int n = std::stoi(name);
      benchmark::RegisterBenchmark((std::string(kinds[i]) + "/chain" + name).c_str(),
                                   [f = generic[i], name, n](benchmark::State& st) { f(st, name, n); });
    }
  }
  benchmark::RegisterBenchmark("FD/ur5_KDL_ChainFdSolver_RNE", [](benchmark::State& st) { kdl_fd(st, fx->arm, fx->states.at(6)); });
  benchmark::RegisterBenchmark("RNEA/ur5_KDL_ChainIdSolver_RNE", [](benchmark::State& st) { kdl_rnea(st, fx->arm, fx->states.at(6)); });
  benchmark::RegisterBenchmark("FD/panda_chain", panda_fd);
  benchmark::RegisterBenchmark("RNEA/panda_chain", panda_rnea);
  benchmark::RegisterBenchmark("FD/panda_KDL_ChainFdSolver_RNE", [](benchmark::State& st) { kdl_fd(st, fx->panda, fx->states.at(7)); });
  benchmark::RegisterBenchmark("RNEA/panda_KDL_ChainIdSolver_RNE", [](benchmark::State& st) { kdl_rnea(st, fx->panda, fx->states.at(7)); });
  // the tangents on the Panda and the UR5 chain, named "<value kind>_tangent<P>/<value benchmark's arm>"
  struct Tangent {
    const char* kind;  // the value kernel's
    int P;
  };
  const Tangent tangents[] = {{"RNEA", 7}, {"RNEA", 27}, {"FD", 7}};
  const std::pair<const char*, int> tangent_arms[] = {{"panda_chain", 7}, {"chain6_fixed", 6}};
  for (const Tangent& t : tangents)
    for (const auto& [arm, n] : tangent_arms) {
      const std::string name = std::string(t.kind) + "_tangent" + std::to_string(t.P) + "/" + arm;
      const bool fd = std::string(t.kind) == "FD";
      benchmark::RegisterBenchmark(name.c_str(), [fd, P = t.P, joints = n](benchmark::State& st) {
        const ChainModel& m = joints == 7 ? fx->panda.model : fx->chains.at("6_fixed");
        (fd ? fd_tangent : rnea_tangent)(st, m, fx->states.at(joints), P);
      });
    }

  CollectingReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_Color
                                                    : benchmark::ConsoleReporter::OO_None);
  benchmark::RunSpecifiedBenchmarks(&reporter);

  std::printf("\nper-call real time (median if repeated) and ratio to the UR kernel on the UR5 (chain6 = the\n"
              "UR5 through chain_from_dh; chain7, chain12 = random chains, for scale)\n");
  std::printf("%-8s %-22s %12s %10s\n", "", "", "time [ns]", "/ UR5 UR");
  for (const char* kind : kinds) {
    const double base = reporter.time(std::string(kind) + "/ur5_UR_kernel");
    std::vector<std::string> names = {"ur5_UR_kernel"};
    for (const char* c : chains) names.push_back(std::string("chain") + c);
    if (std::string(kind) == "FD") names.push_back("ur5_KDL_ChainFdSolver_RNE");
    if (std::string(kind) == "RNEA") names.push_back("ur5_KDL_ChainIdSolver_RNE");
    for (const std::string& n : names) {
      const double t = reporter.time(std::string(kind) + "/" + n);
      if (t <= 0) continue;
      std::printf("%-8s %-22s %12.1f %10.3f\n", kind, n.c_str(), t, base > 0 ? t / base : 0.0);
    }
  }
  // issue #20's bars: the generic kernel >= 5x faster than KDL on the Panda, >= 4x on the UR5
  std::printf("\ngeneric kernel against KDL (KDL time / ours; issue #20: Panda >= 5, UR5 >= 4)\n");
  std::printf("%-6s %-7s %12s %12s %8s\n", "", "arm", "ours [ns]", "KDL [ns]", "KDL/ours");
  const std::pair<const char*, const char*> kdl_names[] = {{"FD", "KDL_ChainFdSolver_RNE"}, {"RNEA", "KDL_ChainIdSolver_RNE"}};
  for (const auto& [kind, kdl_name] : kdl_names)
    for (const auto& [arm, ours] : {std::pair<std::string, std::string>{"panda", "panda_chain"}, {"ur5", "chain6_fixed"}}) {
      const double t = reporter.time(std::string(kind) + "/" + ours);
      const double k = reporter.time(std::string(kind) + "/" + arm + "_" + kdl_name);
      if (t > 0 && k > 0) std::printf("%-6s %-7s %12.1f %12.1f %8.2f\n", kind, arm.c_str(), t, k, k / t);
    }
  std::printf("\ntangent kernels against the value kernel they differentiate (Jets of 8 directions a pass;\n"
              "panda_chain = the Panda, chain6_fixed = the UR5 chain)\n");
  std::printf("%-16s %-13s %13s %11s %9s %13s\n", "", "arm", "tangent [ns]", "value [ns]", "ratio", "ratio / P");
  for (const Tangent& t : tangents)
    for (const auto& arm_joints : tangent_arms) {
      const char* arm = arm_joints.first;
      const std::string kind = std::string(t.kind) + "_tangent" + std::to_string(t.P);
      const double d = reporter.time(kind + "/" + arm), v = reporter.time(std::string(t.kind) + "/" + arm);
      if (d > 0 && v > 0)
        std::printf("%-16s %-13s %13.1f %11.1f %9.2f %13.2f\n", kind.c_str(), arm, d, v, d / v, d / v / t.P);
    }
  benchmark::Shutdown();
  return 0;
}
