// The control laws against hand-computed values (Python/calculator, digits in the comments), the
// reaching-law saturation, the eps regularisation, torque saturation and the gains files.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Cholesky>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/control.hpp"
#include "smctune/json_io.hpp"

using namespace smctune;
using nlohmann::json;

namespace {


struct LawFixture : ::testing::Test {
  RobotModel model{resolve_robot_params("paper")};
  Workspace ws;
  ControlInput in;
  LawFixture() {
    in.q << 0, 11 * kPi / 18, 5 * kPi / 6, -kPi / 2, kPi / 2, 0;
    in.dq << 0.1, -0.2, 0.3, -0.1, 0.2, 0.05;
    in.qdd_d = Vec6::Constant(0.5);
  }
  /// Sets e = q_d - q and de = dq_d - dq equal on every joint.
  void set_error(double e, double de) {
    in.q_d = in.q + Vec6::Constant(e);
    in.dq_d = in.dq + Vec6::Constant(de);
  }
  /// The commanded joint acceleration v of tau = M v + C dq + G, recovered from the torque.
  Vec6 acceleration_command(const ControlOutput& out) {
    const Mat6 M = mass_matrix(model, ws, in.q);
    return M.llt().solve(out.tau_cmd - nonlinear_effects(model, ws, in.q, in.dq) + in.tau_d_known);
  }
  ControlOutput run(const Gains& g) {
    auto c = make_controller(model, g);
    ControlOutput out;
    c->compute(in, 1e-3, out);
    return out;
  }
};

}  // namespace

TEST(ReachingLaw, SaturationIsLinearInsideTheBoundaryLayerAndSignOutside) {
  const double h = 16;  // paper: Delta = 0.5, alpha/beta = 4 -> h = 16, phi = 1/16
  EXPECT_DOUBLE_EQ(reaching_sat(0.01, h), 0.16);
  EXPECT_DOUBLE_EQ(reaching_sat(-0.03, h), -0.48);
  EXPECT_DOUBLE_EQ(reaching_sat(0.1, h), 1.0);
  EXPECT_DOUBLE_EQ(reaching_sat(-0.1, h), -1.0);
  EXPECT_DOUBLE_EQ(reaching_sat(0.0, h), 0.0);
  EXPECT_DOUBLE_EQ(reaching_sat(1.0 / 16, h), 1.0);  // continuous at |s| = phi
  EXPECT_NEAR(reaching_sat(1.0 / 16 - 1e-12, h), 1.0, 1e-10);
}

TEST(ReachingLaw, PaperBoundaryLayerParametersGiveH16) {
  const Gains g = paper_gains(smc_ierl_law());  // h = 1/Delta^(alpha/beta), phi = 1/h
  const double h = 1.0 / std::pow(g.scalar("Delta"), g.scalar("alpha_over_beta"));
  EXPECT_DOUBLE_EQ(h, 16.0);
  EXPECT_DOUBLE_EQ(1.0 / h, 0.0625);
}

TEST(SignedPower, KeepsTheSignAndMatchesOddRatiosOfIntegers) {
  EXPECT_DOUBLE_EQ(signed_power(-8.0, 1.0 / 3.0), -2.0);  // = cbrt(-8): m/p odd/odd
  EXPECT_DOUBLE_EQ(signed_power(0.0, 5.0 / 7.0), 0.0);
  EXPECT_NEAR(signed_power(-0.1, 1.4), -std::pow(0.1, 1.4), 1e-16);
}

TEST_F(LawFixture, SmcIerlOutsideTheBoundaryLayerMatchesHandValues) {
  // e = 0.1, de = -0.2: s = -0.2 + 0.1^1.4 + 3 * 0.1^(5/7) = 0.41902003572032476 > phi
  // v = 0.5 + (1.4 * 0.1^0.4 + 3 * 5/7 * 0.1^(-2/7)) * (-0.2) + 20 s + 2 = 9.94148882284441
  set_error(0.1, -0.2);
  const ControlOutput out = run(paper_gains(smc_ierl_law()));
  const Vec6 v = acceleration_command(out);
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(out.s[i], 0.41902003572032476, 1e-14);
    EXPECT_NEAR(v[i], 9.94148882284441, 1e-9);
  }
}

TEST_F(LawFixture, SmcIerlInsideTheBoundaryLayerUsesTheLinearBranch) {
  // e = 0.01, de = -0.09341270480190933: s = 0.02 < phi = 0.0625, sat = 16 s = 0.32
  // v = 0.7731203780014597
  set_error(0.01, -0.09341270480190933);
  const ControlOutput out = run(paper_gains(smc_ierl_law()));
  const Vec6 v = acceleration_command(out);
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(out.s[i], 0.02, 1e-14);
    EXPECT_NEAR(v[i], 0.7731203780014597, 1e-9);
  }
}

TEST_F(LawFixture, SmcIerlFloorsTheErrorAtEpsInTheSingularTerm) {
  // e = -1e-5 < eps = 1e-3: |e|^(r2-1) -> eps^(r2-1) = 1e-3^(-2/7); s = 0.2991950912614161
  // v = 13.114652580235727 (without the floor the term would be 3.7x larger)
  set_error(-1e-5, 0.3);
  const ControlOutput out = run(paper_gains(smc_ierl_law()));
  const Vec6 v = acceleration_command(out);
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(out.s[i], 0.2991950912614161, 1e-14);
    EXPECT_NEAR(v[i], 13.114652580235727, 1e-9);
  }
}

TEST_F(LawFixture, SmcIerlIsFiniteAtZeroError) {
  set_error(0.0, 0.0);
  const ControlOutput out = run(paper_gains(smc_ierl_law()));
  EXPECT_TRUE(out.tau.allFinite());
  EXPECT_TRUE(out.s.isZero());
  // zero error, zero s: pure feed-forward v = qdd_d
  EXPECT_LT((acceleration_command(out) - in.qdd_d).norm(), 1e-9);
}

TEST_F(LawFixture, SmcErlMatchesHandValues) {
  // s = 5 * 0.1 - 0.2 = 0.3; v = 0.5 + 5 * (-0.2) + 20 * 0.3 + 2 * sign(0.3) = 7.5
  set_error(0.1, -0.2);
  const ControlOutput out = run(paper_gains(smc_erl_law()));
  const Vec6 v = acceleration_command(out);
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(out.s[i], 0.3, 1e-15);
    EXPECT_NEAR(v[i], 7.5, 1e-9);
  }
}

TEST_F(LawFixture, CtcIntegratesTheErrorOverSamples) {
  // v = qdd_d + Kp e + Kd de + Ki int e; the integral holds the samples before the current one
  set_error(0.1, -0.2);
  auto c = make_controller(model, paper_gains(ctc_law()));
  ControlOutput out;
  c->compute(in, 1e-3, out);
  EXPECT_NEAR(acceleration_command(out)[2], 0.5 + 100 * 0.1 + 20 * -0.2, 1e-9);
  c->compute(in, 1e-3, out);
  EXPECT_NEAR(acceleration_command(out)[2], 0.5 + 100 * 0.1 + 20 * -0.2 + 1 * 0.1e-3, 1e-9);
  c->reset();
  c->compute(in, 1e-3, out);
  EXPECT_NEAR(acceleration_command(out)[2], 0.5 + 100 * 0.1 + 20 * -0.2, 1e-9);
}

TEST_F(LawFixture, KnownDisturbanceIsSubtractedFromTheTorque) {
  set_error(0.1, -0.2);
  const ControlOutput plain = run(paper_gains(smc_erl_law()));
  in.tau_d_known << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const ControlOutput known = run(paper_gains(smc_erl_law()));
  EXPECT_LT((plain.tau_cmd - known.tau_cmd - in.tau_d_known).norm(), 1e-12);
}

TEST_F(LawFixture, TorqueIsClampedToTheModelLimits) {
  set_error(2.0, 50.0);  // large error: every law commands far beyond 150 / 28 N m
  for (const LawDescriptor* k : laws()) {
    const ControlOutput out = run(paper_gains(*k));
    const Vec6& lim = model.params().torque_limit;
    for (int i = 0; i < kDof; ++i) {
      EXPECT_LE(std::abs(out.tau[i]), lim[i]);
      if (std::abs(out.tau_cmd[i]) > lim[i]) EXPECT_EQ(std::abs(out.tau[i]), lim[i]);
      else EXPECT_EQ(out.tau[i], out.tau_cmd[i]);
    }
    EXPECT_GT((out.tau_cmd - out.tau).cwiseAbs().maxCoeff(), 1.0) << k->name;
  }
}

TEST(GainsFiles, ShippedPaperGainsEqualTheBuiltInDefaults) {
  for (const LawDescriptor* k : laws()) {
    const std::string path = data_dir() + "/gains/" + k->name + ".json";
    const Gains g = gains_from_json(read_json_file(path), path);
    EXPECT_EQ(to_json(g), to_json(paper_gains(*k))) << path;
  }
}

TEST(GainsFiles, RoundTripThroughJsonWithPerJointValues) {
  Gains g = paper_gains(smc_ierl_law());
  g.set("K1", (Vec6() << 1, 2, 3, 4, 5, 6).finished());
  g.set("m_over_p", 1.7);
  const Gains back = gains_from_json(to_json(g), "round trip");
  EXPECT_EQ(to_json(back), to_json(g));
  EXPECT_EQ(back.vec("K1")[5], 6);
}

namespace {

std::string gains_error(const std::string& text) {
  try {
    gains_from_json(json::parse(text), "g.json");
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_EQ(std::string(e.what()).rfind("g.json: ", 0), 0u) << e.what();
    return e.what();
  }
  return "";
}

}  // namespace

TEST(GainsFiles, GainsFitAnyArmAndSayWhenTheyDoNot) {
  // one number serves every arm; per-joint values fit only an arm of as many joints
  Gains g = gains_from_json(json::parse(R"({"controller": "smc-erl", "gains": {"K1": [1, 2, 3, 4, 5, 6, 7]}})"), "g.json");
  EXPECT_EQ(g.joints(), 7);
  EXPECT_EQ(g.for_joints("K3", 7), VecN::Constant(7, 5));
  EXPECT_EQ(g.for_joints("K1", 7)[6], 7);
  EXPECT_NO_THROW(g.check_joints(7, "exp.json"));
  try {
    g.check_joints(6, "exp.json");
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "exp.json: gains.K1: has 7 values, the arm has 6 joints (got [1, 2, 3, 4, 5, 6, 7])");
  }
  EXPECT_THROW(g.for_joints("K1", 6), std::invalid_argument);
  // values equal on every joint are one number: the same gains compare equal however written
  const Gains same = gains_from_json(json::parse(R"({"controller": "smc-erl", "gains": {"K2": [2, 2, 2, 2, 2, 2]}})"), "g");
  EXPECT_EQ(same.vec("K2").size(), 1);
  EXPECT_EQ(same, Gains(smc_erl_law()));
  EXPECT_EQ(to_json(same)["gains"]["K2"], json(2.0));
}

TEST(GainsFiles, RejectsEachBrokenConstraintNamingTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"controller": "smc-ierl", "gains": {"mu1": 0}})", "gains.mu1[0]"},
      {R"({"controller": "smc-ierl", "gains": {"mu2": -1}})", "gains.mu2[0]"},
      {R"({"controller": "smc-ierl", "gains": {"m_over_p": 1.0}})", "gains.m_over_p"},
      {R"({"controller": "smc-ierl", "gains": {"k_over_l": 1.0}})", "gains.k_over_l"},
      {R"({"controller": "smc-ierl", "gains": {"k_over_l": 0}})", "gains.k_over_l"},
      {R"({"controller": "smc-ierl", "gains": {"K1": [1, 1, 1, 1, 1, 0]}})", "gains.K1[5]"},
      {R"({"controller": "smc-ierl", "gains": {"K2": [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]}})", "gains.K2"},
      {R"({"controller": "smc-ierl", "gains": {"Delta": 0}})", "gains.Delta"},
      {R"({"controller": "smc-ierl", "gains": {"alpha_over_beta": 1}})", "gains.alpha_over_beta"},
      {R"({"controller": "smc-ierl", "gains": {"eps": 0}})", "gains.eps"},
      {R"({"controller": "smc-ierl", "gains": {"K11": 3}})", "gains.K11"},
      {R"({"controller": "smc-erl", "gains": {"K3": 0}})", "gains.K3[0]"},
      {R"({"controller": "ctc", "gains": {"Kd": -2}})", "gains.Kd[0]"},
      {R"({"controller": "ctc", "gains": {"Ki": -1}})", "gains.Ki[0]"},
      {R"({"controller": "pid", "gains": {}})", "smc-ierl"},
      {R"({"controller": "ctc"})", "gains"},
  };
  for (const auto& [text, field] : cases) {
    const std::string msg = gains_error(text);
    EXPECT_NE(msg.find(field), std::string::npos) << text << " -> " << msg;
  }
}
