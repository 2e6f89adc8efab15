// Exact derivatives of the closed loop (docs/GRADIENTS.md) against independent references: central
// differences of the value path (simulate) at smooth points, for CTC, SMC-IERL inside its boundary
// layer, per-joint spaces, a real loop (latency, rate limit, actuator lag, velocity by difference,
// friction) and a URDF arm; the sign-based laws' Jacobian and the scatter of differences there; a
// saturation edge; the cost's residual Jacobian and its aggregated gradients; and the stages that
// use them (Ceres exact, NLopt ld_mma on a CVaR).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "experiment_error.hpp"
#include "short_run.hpp"
#include "smctune/cost.hpp"
#include "smctune/gains_space.hpp"
#include "smctune/json_io.hpp"
#include "smctune/search.hpp"
#include "smctune/simulate.hpp"
#include "smctune/tuning.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

/// The four metrics the cost differentiates, as one vector.
Eigen::VectorXd metric_values(const Metrics& m) {
  Eigen::VectorXd v(4);
  v << m.tool_rms, m.effort_total, m.chattering.torque_variation_total,
      chattering_value(m, ChatteringMeasure::applied_torque_variation);
  return v;
}
Eigen::MatrixXd metric_jacobian(const MetricsTangent& d) {
  Eigen::MatrixXd J(4, d.tool_rms.size());
  J.row(0) = d.tool_rms.transpose();
  J.row(1) = d.effort_total.transpose();
  J.row(2) = d.torque_variation_total.transpose();
  J.row(3) = d.applied_torque_variation_total.transpose();
  return J;
}

/// The exact Jacobian of the metrics at unit point u of `space`, and the one of central differences
/// of the value path with step h in u.
struct Jacobians {
  Eigen::MatrixXd exact, central;
  Eigen::VectorXd value;  ///< the metrics at u
  double h;
};
Jacobians jacobians(const PreparedExperiment& px, const GainsSpace& space, const Eigen::VectorXd& u, double h) {
  Trace tr;
  MetricsTangent d;
  const SimResult r = simulate_tangent(px, space.apply(space.space().from_unit(u)), space.unit_tangent(u), tr, d);
  Jacobians j{metric_jacobian(d), Eigen::MatrixXd(4, space.size()), metric_values(r.metrics), h};
  for (int i = 0; i < space.size(); ++i) {
    Eigen::VectorXd up = u, down = u;
    up[i] += h;
    down[i] -= h;
    const Eigen::VectorXd fu = metric_values(simulate(px, space.apply(space.space().from_unit(up)), tr).metrics);
    const Eigen::VectorXd fd = metric_values(simulate(px, space.apply(space.space().from_unit(down)), tr).metrics);
    j.central.col(i) = (fu - fd) / (2 * h);
  }
  return j;
}

/// Each metric's row agrees to `tol` relative to the row's largest entry, beyond the difference
/// quotient's own round-off: 32 ulps of the metric's value over 2h (a derivative that is small
/// beside its value, as the tool RMS's in a gain that barely moves it, is resolved only to that).
void expect_rows_agree(const Jacobians& j, double tol, const std::string& what) {
  static const char* names[] = {"tool_rms", "effort_total", "torque_variation_total", "applied_torque_variation_total"};
  for (int r = 0; r < 4; ++r) {
    const double scale = j.exact.row(r).cwiseAbs().maxCoeff();
    ASSERT_TRUE(j.exact.row(r).allFinite()) << what << " " << names[r];
    ASSERT_GT(scale, 0) << what << " " << names[r];
    const double roundoff = 32 * std::numeric_limits<double>::epsilon() * std::abs(j.value[r]) / j.h;
    const double err = (j.exact.row(r) - j.central.row(r)).cwiseAbs().maxCoeff();
    EXPECT_LT(err, tol * scale + roundoff)
        << what << " " << names[r] << ": " << err / scale << " of the largest entry\nexact   " << j.exact.row(r)
        << "\ncentral " << j.central.row(r);
  }
}

GainsSpace space_of(const Gains& start, const std::vector<std::string>& per_joint, int joints = kDof,
                    const std::vector<std::string>& tune = {}) {
  SpaceSpec spec;
  spec.per_joint = per_joint;
  if (!tune.empty()) spec.tune = tune;
  return resolve_space(spec, start, Where("test", "space"), kBoundsPeriod, joints);
}

Eigen::VectorXd start_of(const GainsSpace& s) { return s.space().to_unit(s.extract(s.base())); }

/// The real loop of the UR e-Series without its encoder (quantisation and noise have zero
/// derivative almost everywhere, and jump under a difference), a fractional latency, a rate limit,
/// and friction the controller knows.
Experiment smooth_real_loop() {
  Experiment e = short_run("circle-uniform-ur-e-series");
  e.loop->encoder_bits = 0;
  e.loop->position_noise = VecN::Zero(1);
  e.loop->latency = 0.0013;
  e.loop->torque_rate_limit = 2e4;
  FrictionSpec f;
  f.viscous = VecN::Constant(1, 0.8);
  f.coulomb = VecN::Constant(1, 1.5);
  f.coulomb_velocity = 0.05;
  e.plant.friction = f;
  e.controller_model.friction = f;
  return e;
}

}  // namespace

TEST(Gradients, TheTangentRunKeepsTheValuesBits) {
  // the augmented integrator and the loop's tangent hooks leave every value as the value path has it
  for (const char* name : {"circle-uniform", "circle-uniform-ur-e-series", "panda-circle-uniform-fci"})
    for (const char* law : {"ctc", "smc-ierl", "stsmc"}) {
      const PreparedExperiment px(short_run(name, 0.2), "test");
      const GainsSpace space = space_of(paper_gains(law), {}, px.joints());
      Trace a, b;
      MetricsTangent d;
      const SimResult plain = simulate(px, space.base(), a);
      const SimResult tangent = simulate_tangent(px, space.base(), space.unit_tangent(start_of(space)), b, d);
      EXPECT_EQ(to_json(plain.metrics).dump(), to_json(tangent.metrics).dump()) << name << " " << law;
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a.q[k], b.q[k]) << name << " " << law << " sample " << k;
    }
}

TEST(Gradients, CtcMatchesCentralDifferences) {
  const PreparedExperiment px(short_run("circle-uniform"), "test");
  const GainsSpace space = space_of(paper_gains("ctc"), {});
  expect_rows_agree(jacobians(px, space, start_of(space), 1e-5), 1e-6, "ctc shared");
}

TEST(Gradients, PerJointCtcMatchesCentralDifferences) {
  // 18 parameters: three blocks of Jets (8 + 8 + 2 directions)
  const PreparedExperiment px(short_run("circle-disturbed", 0.2), "test");
  const GainsSpace space = space_of(paper_gains("ctc"), {"Kp", "Kd", "Ki"});
  ASSERT_EQ(space.size(), 18);
  expect_rows_agree(jacobians(px, space, start_of(space), 1e-5), 1e-6, "ctc per joint");
}

TEST(Gradients, SmcIerlInsideItsBoundaryLayerMatchesCentralDifferences) {
  // Delta = 0.9: phi = 0.66 rad/s, wider than every |s| of the run, so sat(s) = h s throughout; all
  // nine gains, the exponents and eps included
  Gains g = paper_gains("smc-ierl");
  g.set("Delta", 0.9);
  const PreparedExperiment px(short_run("circle-uniform"), "test");
  const GainsSpace space =
      space_of(g, {}, kDof, {"mu1", "mu2", "m_over_p", "k_over_l", "K1", "K2", "Delta", "alpha_over_beta", "eps"});
  Trace tr;
  simulate(px, g, tr);
  double s_max = 0;
  for (std::size_t k = 0; k < tr.size(); ++k) s_max = std::max(s_max, tr.s[k].cwiseAbs().maxCoeff());
  ASSERT_LT(s_max, std::pow(0.9, 4)) << "the run leaves the boundary layer: not a smooth point";
  expect_rows_agree(jacobians(px, space, start_of(space), 1e-5), 1e-6, "smc-ierl");
}

TEST(Gradients, PerJointSmcIerlOnARealLoopWithFrictionMatchesCentralDifferences) {
  // 27 parameters (mu1, mu2, K1, K2 per joint and three shared), a fractional latency, a rate
  // limit, the actuator lag, velocity by filtered difference and friction on both models
  Gains g = paper_gains("smc-ierl");
  g.set("Delta", 0.9);
  const PreparedExperiment px(smooth_real_loop(), "test");
  const GainsSpace space = space_of(g, {"mu1", "mu2", "K1", "K2"});
  ASSERT_EQ(space.size(), 27);
  expect_rows_agree(jacobians(px, space, start_of(space), 1e-5), 1e-6, "smc-ierl real loop");
}

TEST(Gradients, AUrdfArmMatchesCentralDifferences) {
  // the Panda (seven joints, the generic kernels) under its FCI loop without the encoder
  Experiment e = short_run("panda-circle-uniform-fci", 0.2);
  e.loop->encoder_bits = 0;
  e.loop->encoder_step = VecN::Zero(1);
  e.loop->position_noise = VecN::Zero(1);
  e.loop->velocity_noise = VecN::Zero(1);
  e.loop->velocity_step = VecN::Zero(1);
  const PreparedExperiment px(e, "test");
  const GainsSpace space = space_of(paper_gains("ctc"), {}, 7);
  expect_rows_agree(jacobians(px, space, start_of(space), 1e-5), 1e-6, "panda ctc");
}

TEST(Gradients, SignBasedLawsDifferentiateWithTheSignsHeld) {
  // SMC-ERL, ST-SMC and NFTSMC switch on sign(s), and the last two have cusps: sqrt(|s|) and
  // |de|^(2 - lambda2) (exponent 1/3 by default) have infinite slope at zero. The computed cost is
  // piecewise smooth, and the exact Jacobian is the derivative of the piece the gains lie in (every
  // sign held; docs/GRADIENTS.md). Once s chatters about zero, central differences meet samples near
  // a cusp or a sign change and their estimates move with the step. This prints, per law and
  // metric, how far the differences at h = 1e-5 and 1e-7 lie from the exact Jacobian over a 2 s run
  // (relative to the row's largest entry), checks that the exact one is finite and within 1e-3 of
  // the differences on the tool error, and that over the first 0.3 s (before the surface is
  // reached) the tool error's row agrees to 1e-6 as for the smooth laws.
  static const char* names[] = {"tool_rms", "effort", "variation", "applied"};
  for (const char* law : {"smc-erl", "stsmc", "nftsmc"}) {
    const GainsSpace space = space_of(paper_gains(law), {});
    const Eigen::VectorXd u = start_of(space);
    const Jacobians early = jacobians(PreparedExperiment(short_run("circle-uniform", 0.3), "test"), space, u, 1e-5);
    EXPECT_LT((early.exact.row(0) - early.central.row(0)).cwiseAbs().maxCoeff(),
              1e-6 * early.exact.row(0).cwiseAbs().maxCoeff())
        << law << " before the surface";
    const PreparedExperiment chattering(short_run("circle-uniform", 2.0), "test");
    for (const double h : {1e-5, 1e-7}) {
      const Jacobians j = jacobians(chattering, space, u, h);
      ASSERT_TRUE(j.exact.allFinite()) << law;
      std::printf("  %-7s 2 s, h = %.0e:", law, h);
      for (int r = 0; r < 4; ++r)
        std::printf("  %s %.1e", names[r],
                    (j.exact.row(r) - j.central.row(r)).cwiseAbs().maxCoeff() / j.exact.row(r).cwiseAbs().maxCoeff());
      std::printf("\n");
      EXPECT_LT((j.exact.row(0) - j.central.row(0)).cwiseAbs().maxCoeff(), 1e-3 * j.exact.row(0).cwiseAbs().maxCoeff())
          << law << " h = " << h;
    }
  }
}

TEST(Gradients, TheSaturationEdgeIsOneSided) {
  // CTC's torque is linear in Kp at the first sample (the state is the run's start): at Kp* joint
  // 2's command meets its limit. Just below, the effort's derivative includes that joint; just
  // above, its torque is clamped and contributes nothing (docs/GRADIENTS.md: one-sided, the clamped
  // side at |tau_cmd| >= limit). Central differences on either side agree with the exact value there.
  Experiment e = short_run("circle-uniform", 0.002);  // two samples: only the first torque counts twice
  e.initial_error = VecN::Constant(1, 0.05);
  const PreparedExperiment px(e, "test");
  Gains g = paper_gains("ctc");
  g.set("Ki", 0.0);
  Trace tr;
  const auto tau_cmd_at = [&](double kp) {
    g.set("Kp", kp);
    simulate(px, g, tr);
    return tr.tau_cmd[0];
  };
  const VecN limit = px.torque_limit();
  const VecN t0 = tau_cmd_at(1.0), t1 = tau_cmd_at(2.0);
  int joint = -1;
  double kp_edge = 1e300;
  for (int i = 0; i < kDof; ++i) {  // the first joint to meet its limit as Kp grows
    const double slope = t1[i] - t0[i];
    if (slope == 0) continue;
    const double kp = 1.0 + ((slope > 0 ? limit[i] : -limit[i]) - t0[i]) / slope;
    if (kp > 1.0 && kp < kp_edge) {
      kp_edge = kp;
      joint = i;
    }
  }
  ASSERT_GE(joint, 0);
  const GainsSpace space = space_of(g, {}, kDof, {"Kp"});
  const auto effort_slope = [&](double kp, double& central) {
    g.set("Kp", kp);
    const GainsSpace at = space_of(g, {}, kDof, {"Kp"});
    const Eigen::VectorXd u = start_of(at);
    MetricsTangent d;
    simulate_tangent(px, g, at.unit_tangent(u), tr, d);
    const double h = 1e-9;
    Eigen::VectorXd up = u, down = u;
    up[0] += h;
    down[0] -= h;
    central = (simulate(px, at.apply(at.space().from_unit(up)), tr).metrics.effort_total -
               simulate(px, at.apply(at.space().from_unit(down)), tr).metrics.effort_total) / (2 * h);
    return d.effort_total[0];
  };
  double below_fd = 0, above_fd = 0;
  const double below = effort_slope(kp_edge * (1 - 1e-6), below_fd);
  const double above = effort_slope(kp_edge * (1 + 1e-6), above_fd);
  EXPECT_NEAR(below, below_fd, 1e-5 * std::abs(below));
  EXPECT_NEAR(above, above_fd, 1e-5 * std::abs(below));
  EXPECT_GT(std::abs(below - above), 1e-3 * std::abs(below)) << "the clamped joint's share of the derivative";
  (void)space;
}

TEST(Gradients, TheCostsResidualJacobianAndAggregatedGradientsMatchCentralDifferences) {
  std::vector<ScenarioSpec> scenarios(3);
  for (ScenarioSpec& s : scenarios) {
    s.experiment = "circle-disturbed";
    s.duration = 0.2;
    s.steady_after = 0;
  }
  scenarios[1].disturbance_seed = 7;
  scenarios[2].experiment = "circle-uniform";
  CostWeights w;
  w.effort = 0.5;
  const GainsSpace space = space_of(paper_gains("ctc"), {});
  const Eigen::VectorXd u = start_of(space);
  for (const Aggregation a : {Aggregation::mean, Aggregation::worst, Aggregation::cvar}) {
    const ScenarioSet set(scenarios, w, a, Where("test"), 2);
    CostTangent t;
    const CostBreakdown b = set.tangent(space.apply(space.space().from_unit(u)), space.unit_tangent(u), t);
    EXPECT_EQ(to_json(b).dump(), to_json(set.evaluate(space.apply(space.space().from_unit(u)))).dump());
    const double h = 1e-5;
    for (int i = 0; i < space.size(); ++i) {
      Eigen::VectorXd up = u, down = u;
      up[i] += h;
      down[i] -= h;
      const CostBreakdown bu = set.evaluate(space.apply(space.space().from_unit(up)));
      const CostBreakdown bd = set.evaluate(space.apply(space.space().from_unit(down)));
      Eigen::VectorXd ru, rd;
      set.residuals(bu, ru);
      set.residuals(bd, rd);
      const Eigen::VectorXd central = (ru - rd) / (2 * h);
      EXPECT_LT((t.residuals.col(i) - central).cwiseAbs().maxCoeff(), 1e-6 * t.residuals.cwiseAbs().maxCoeff()) << i;
      EXPECT_NEAR(t.total[i], (bu.total - bd.total) / (2 * h), 1e-6 * t.total.cwiseAbs().maxCoeff())
          << to_string(a) << " " << i;
    }
  }
}

TEST(Gradients, UnitTangentIsTheDerivativeOfTheSpacesMap) {
  const GainsSpace space = space_of(paper_gains("smc-ierl"), {"K1"});
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(space.size(), 0.4);
  const GainsTangent dg = space.unit_tangent(u);
  const double h = 1e-6;
  for (int i = 0; i < space.size(); ++i) {
    Eigen::VectorXd up = u, down = u;
    up[i] += h;
    down[i] -= h;
    const Gains gu = space.apply(space.space().from_unit(up)), gd = space.apply(space.space().from_unit(down));
    for (std::size_t k = 0; k < dg.size(); ++k) {
      const char* key = gu.law().gains[k].key;
      const VecN central = (gu.for_joints(key, kDof) - gd.for_joints(key, kDof)) / (2 * h);
      EXPECT_LT((dg[k].col(i) - central).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, central.cwiseAbs().maxCoeff()))
          << key << " " << i;
    }
  }
}

TEST(Gradients, ExactStagesLowerTheCost) {
  // a two-scenario CTC job: Ceres with exact Jacobians, and ld_mma on the CVaR's epigraph
  for (const char* stage : {R"({"algorithm": "ceres", "jacobian": "exact", "max_evaluations": 12, "ceres_max_iterations": 4})",
                            R"({"algorithm": "ld_mma", "max_evaluations": 12})"}) {
    json job = {{"name", "exact"},
                {"controller", "ctc"},
                {"cost",
                 {{"scenarios",
                   {{{"experiment", "circle-disturbed"}, {"duration", 0.3}, {"steady_after", 0}},
                    {{"experiment", "circle-uniform"}, {"duration", 0.3}, {"steady_after", 0}}}},
                  {"aggregation", json::parse(stage)["algorithm"] == "ceres" ? "mean" : "cvar"}}},
                {"pipeline", json::array({json::parse(stage)})},
                {"threads", 2}};
    if (job["cost"]["aggregation"] == "cvar") job["cost"]["cvar_alpha"] = 0.5;
    const JobConfig config = job_from_json(job, Where("test"));
    JobHooks hooks;
    const JobOutcome out = run_job(config, hooks);
    EXPECT_LT(out.after.total, 0.9 * out.before.total) << stage;
  }
}

TEST(Gradients, JobsThatCannotBeDifferentiatedSayWhy) {
  const auto error_of = [](const json& patch) {
    json job = {{"name", "exact"},
                {"controller", "ctc"},
                {"cost", {{"scenarios", {{{"experiment", "circle-uniform"}, {"duration", 0.3}}}}}},
                {"pipeline", {{{"algorithm", "ceres"}, {"jacobian", "exact"}}}}};
    job.merge_patch(patch);
    try {
      job_from_json(job, Where("job.json"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of({{"cost", {{"scenarios", {{{"experiment", "circle-uniform-mujoco"}}}}}}}).find("plant.engine: exact derivatives need our engine"),
            std::string::npos);
  EXPECT_NE(error_of({{"cost", {{"weights", {{"chattering_measure", "averaged_power"}}}}}})
                .find("cost.weights.chattering_measure: exact derivatives cover"),
            std::string::npos);
  EXPECT_NE(error_of({{"pipeline", {{{"algorithm", "polish"}, {"jacobian", "exact"}}}}}).find("jacobian: applies to ceres stages only"),
            std::string::npos);
  EXPECT_NE(error_of({{"pipeline", {{{"algorithm", "ceres"}, {"jacobian", "analytic"}}}}}).find("jacobian"), std::string::npos);
  EXPECT_NE(error_of({{"pipeline", {{{"algorithm", "polish"}, {"ceres_initial_radius", 1.0}}}}})
                .find("ceres_initial_radius: applies to ceres stages only"),
            std::string::npos);
  EXPECT_NE(error_of({{"pipeline", {{{"algorithm", "ceres"}, {"ceres_initial_radius", 0.0}}}}}).find("ceres_initial_radius: must be in"),
            std::string::npos);
}

