// Metrics of a run (docs/METRICS.md) checked against values computed by hand for synthetic traces.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/metric_columns.hpp"
#include "smctune/metrics.hpp"

using namespace smctune;
using nlohmann::json;

namespace {


/// A trace of n samples with every signal zero.
Trace zero_trace(std::size_t n, double dt = 1e-3) {
  Trace tr;
  tr.dt = dt;
  tr.reserve(n, kDof);
  for (std::size_t k = 0; k < n; ++k) {
    tr.t.push_back(static_cast<double>(k) * dt);
    for (auto* v : {&tr.q, &tr.dq, &tr.q_d, &tr.dq_d, &tr.tau, &tr.tau_cmd, &tr.tau_d, &tr.s})
      v->push_back(Vec6::Zero());
    tr.p.push_back(Vec3::Zero());
    tr.p_d.push_back(Vec3::Zero());
  }
  return tr;
}

const Vec6 kNoLimit = Vec6::Constant(1e9);

Metrics metrics_of(const Trace& tr, const MetricOptions& o = {}) {
  return compute_metrics(tr, kNoLimit, o);
}

double sine(double amplitude, double f, double t) { return amplitude * std::sin(2 * kPi * f * t); }

/// Share of the power of a mean-removed signal above `cutoff`, by a direct DFT of length
/// chatter_fft_length(n) (the definition in docs/METRICS.md, without the FFT).
double naive_share(const std::vector<double>& x, double dt, double cutoff) {
  const std::size_t n = x.size(), len = chatter_fft_length(n);
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  double high = 0, total = 0;
  for (std::size_t j = 1; j <= len / 2; ++j) {
    std::complex<double> X = 0;
    for (std::size_t k = 0; k < n; ++k)
      X += (x[k] - mean) * std::polar(1.0, -2 * kPi * static_cast<double>(j * k % len) /
                                               static_cast<double>(len));
    total += std::norm(X);
    if (static_cast<double>(j) / (static_cast<double>(len) * dt) > cutoff) high += std::norm(X);
  }
  return total > 0 ? high / total : 0;
}

Trace random_trace(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Trace tr = zero_trace(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (auto* v : {&tr.q, &tr.dq, &tr.q_d, &tr.dq_d, &tr.tau, &tr.tau_cmd, &tr.tau_d, &tr.s})
      for (int i = 0; i < kDof; ++i) (*v)[k][i] = u(gen) * 0.01;
    for (int i = 0; i < 3; ++i) {
      tr.p[k][i] = u(gen);
      tr.p_d[k][i] = tr.p[k][i] + 1e-3 * u(gen);
    }
    tr.tau[k] *= 1e4;
    tr.tau_cmd[k] *= 1e4;
  }
  return tr;
}

}  // namespace

TEST(Trace, ClearAndReserveActOnEveryVector) {
  Trace tr = zero_trace(5);
  tr.clear();
  EXPECT_EQ(tr.size(), 0u);
  EXPECT_TRUE(tr.q.empty() && tr.dq.empty() && tr.q_d.empty() && tr.dq_d.empty() &&
              tr.tau.empty() && tr.tau_cmd.empty() && tr.tau_d.empty() && tr.s.empty() &&
              tr.p.empty() && tr.p_d.empty());
  tr.reserve(100, kDof);
  EXPECT_GE(tr.t.capacity(), 100u);
  EXPECT_GE(tr.s.capacity(), 100u);
  EXPECT_GE(tr.p_d.capacity(), 100u);
}

TEST(Metrics, ConstantToolErrorHasEqualRmsMeanMaxAndZeroVariance) {
  const double c = 0.02;
  Trace tr = zero_trace(1000);
  for (auto& p : tr.p) p = Vec3(0.3, -0.2, 0.5);
  for (auto& pd : tr.p_d) pd = Vec3(0.3 + 0.6 * c, -0.2, 0.5 + 0.8 * c);  // distance c
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.tool_rms, c, 1e-14);
  EXPECT_NEAR(m.tool_mean, c, 1e-14);
  EXPECT_NEAR(m.tool_max, c, 1e-14);
  EXPECT_NEAR(m.tool_variance, 0, 1e-28);
  EXPECT_EQ(m.samples, 1000u);
  EXPECT_DOUBLE_EQ(m.duration, 1.0);
}

TEST(Metrics, SteadyStateWindowStartsAtSteadyAfter) {
  // 4 s at 1 kHz: error 0.05 m before t = 2 s, 0.001 m after; steady window = the last 2000 samples
  Trace tr = zero_trace(4000);
  for (std::size_t k = 0; k < tr.size(); ++k) tr.p_d[k] = Vec3(k < 2000 ? 0.05 : 0.001, 0, 0);
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.tool_steady_rms, 0.001, 1e-15);
  EXPECT_NEAR(m.tool_steady_max, 0.001, 1e-15);
  EXPECT_NEAR(m.tool_rms, std::sqrt((0.05 * 0.05 + 0.001 * 0.001) / 2), 1e-13);  // 4000-term sum
  // a run that ends before the window falls back to the whole run
  Trace short_run = zero_trace(1000);
  for (auto& pd : short_run.p_d) pd = Vec3(0.02, 0, 0);
  const Metrics s = metrics_of(short_run);
  EXPECT_EQ(s.tool_steady_rms, s.tool_rms);
  EXPECT_EQ(s.tool_steady_max, s.tool_max);
}

TEST(Metrics, AlternatingToolErrorHasTheTwoPointMeanAndPopulationVariance) {
  const double a = 0.01, b = 0.03;  // e_k = a, b, a, b, ...
  Trace tr = zero_trace(100);
  for (std::size_t k = 0; k < tr.size(); ++k) tr.p_d[k] = Vec3(0, k % 2 ? b : a, 0);
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.tool_mean, 0.02, 1e-15);
  EXPECT_NEAR(m.tool_variance, 1e-4, 1e-17);  // ((b - a) / 2)^2, population
  EXPECT_NEAR(m.tool_rms, std::sqrt((a * a + b * b) / 2), 1e-15);
  EXPECT_EQ(m.tool_max, b);
}

TEST(Metrics, LinearlyDecayingJointErrorConvergesAtTheAnalyticTime) {
  // e_2(t) = max(0.1 - 0.05 t, 0) rad enters the 1e-3 band at t* = (0.1 - 1e-3) / 0.05 = 1.98 s.
  const double dt = 1e-3;
  Trace tr = zero_trace(3000, dt);
  for (std::size_t k = 0; k < tr.size(); ++k) {
    tr.q_d[k][2] = 0.5;
    tr.q[k][2] = 0.5 - std::max(0.1 - 0.05 * tr.t[k], 0.0);
  }
  MetricOptions o;
  o.joint_band = 1e-3;
  const Metrics m = metrics_of(tr, o);
  EXPECT_GE(m.joint_convergence_time[2], 1.98 - 1e-9);
  EXPECT_LE(m.joint_convergence_time[2], 1.98 + dt + 1e-9);  // first sample inside the band
  EXPECT_EQ(m.joint_convergence_time[0], 0.0);               // always inside
  EXPECT_NEAR(m.joint_max[2], 0.1, 1e-15);
  // RMS of the ramp over [0, 2] then zero to 3 s: sqrt(0.1^2 * 2 / 3 / 3), to the sampling error
  EXPECT_NEAR(m.joint_rms[2], std::sqrt(0.01 * 2.0 / 9.0), 1e-4);
  EXPECT_TRUE(m.tool_converged);
  EXPECT_EQ(m.tool_convergence_time, 0.0);
}

TEST(Metrics, NeverConvergingErrorReportsTheDurationAndNotConverged) {
  Trace tr = zero_trace(500);
  for (auto& pd : tr.p_d) pd = Vec3(0.01, 0, 0);  // 1 cm > 1 mm band throughout
  tr.q_d.back()[4] = 0.5;                          // joint 4 leaves the band on the last sample
  tr.q_d.front()[1] = 0.5;                         // joint 1 is outside only at t = 0
  const Metrics m = metrics_of(tr);
  EXPECT_FALSE(m.tool_converged);
  EXPECT_EQ(m.tool_convergence_time, m.duration);
  EXPECT_DOUBLE_EQ(m.duration, 0.5);
  EXPECT_EQ(m.joint_convergence_time[4], m.duration);
  EXPECT_DOUBLE_EQ(m.joint_convergence_time[1], 1e-3);
  EXPECT_TRUE(std::isfinite(m.tool_convergence_time));
}

TEST(Metrics, SinusoidalTorqueVariationIsFourAmplitudeTimesFrequency) {
  // 10 s at 1 kHz, integer periods; 2 Hz and 50 Hz put the peaks on samples.
  Trace tr = zero_trace(10000);
  for (std::size_t k = 0; k < tr.size(); ++k) {
    tr.tau[k][0] = sine(5.0, 2.0, tr.t[k]);
    tr.tau[k][1] = sine(2.0, 50.0, tr.t[k]);
  }
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.chattering.torque_variation[0], 4 * 5.0 * 2.0, 40.0 * 1e-3);
  EXPECT_NEAR(m.chattering.torque_variation[1], 4 * 2.0 * 50.0, 400.0 * 1e-3);
  EXPECT_EQ(m.chattering.torque_variation[2], 0.0);
  EXPECT_NEAR(m.chattering.torque_variation_total, 440.0, 440.0 * 1e-3);
}

TEST(Metrics, HighFrequencyShareSeparatesSinesAboveAndBelowTheCutoff) {
  Trace tr = zero_trace(10000);
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const double t = tr.t[k];
    tr.tau[k][0] = 7.0 + sine(1.0, 40.0, t);                  // mean is removed first
    tr.tau[k][1] = sine(1.0, 2.0, t);
    tr.tau[k][2] = sine(3.0, 2.0, t) + sine(1.0, 40.0, t);    // share 1 / (9 + 1)
    tr.tau[k][3] = 12.5;                                      // constant: no power at all
  }
  MetricOptions o;
  o.chatter_cutoff_hz = 15.0;
  const Metrics m = metrics_of(tr, o);
  EXPECT_NEAR(m.chattering.hf_power_share[0], 1.0, 1e-6);
  EXPECT_NEAR(m.chattering.hf_power_share[1], 0.0, 1e-6);
  EXPECT_NEAR(m.chattering.hf_power_share[2], 0.1, 1e-3);
  EXPECT_EQ(m.chattering.hf_power_share[3], 0.0);
  // pooled: powers 1, 1, 10 (in A^2 units), high parts 1, 0, 1
  EXPECT_NEAR(m.chattering.hf_power_share_total, 2.0 / 12.0, 1e-3);
}

TEST(Metrics, HighFrequencyShareOfAPrimeLengthTraceIsPadded) {
  // 10007 samples (prime): zero-padded to chatter_fft_length = 10240; off-bin leakage is small.
  // (Speed is a benchmark matter, not a test's: padding makes this ~1000x faster than the raw FFT.)
  EXPECT_EQ(chatter_fft_length(10007), 10240u);
  Trace tr = zero_trace(10007);
  for (std::size_t k = 0; k < tr.size(); ++k)
    tr.tau[k][0] = sine(3.0, 2.0, tr.t[k]) + sine(1.0, 40.0, tr.t[k]);
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.chattering.hf_power_share[0], 0.1, 5e-3);
}

TEST(Metrics, HighFrequencyShareAgreesWithADirectDft) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t n : {37u, 40u, 30u, 101u, 250u}) {  // padded and unpadded, odd and even
    Trace tr = zero_trace(n, 0.01);
    std::vector<double> x(n);
    for (std::size_t k = 0; k < n; ++k) tr.tau[k][5] = x[k] = u(gen) + 0.1 * static_cast<double>(k);
    MetricOptions o;
    o.chatter_cutoff_hz = 12.0;
    const Metrics m = metrics_of(tr, o);
    EXPECT_NEAR(m.chattering.hf_power_share[5], naive_share(x, 0.01, 12.0), 1e-12) << "n = " << n;
    EXPECT_NEAR(m.chattering.hf_power_share_total, m.chattering.hf_power_share[5], 1e-15);
  }
}

TEST(Metrics, ChatterFftLengthIsTheSmallestMultipleOfFourWithFactorsTwoThreeFive) {
  EXPECT_EQ(chatter_fft_length(10000), 10000u);
  EXPECT_EQ(chatter_fft_length(10001), 10240u);
  EXPECT_EQ(chatter_fft_length(1), 4u);
  EXPECT_EQ(chatter_fft_length(9), 12u);
  auto valid = [](std::size_t m) {
    if (m % 4) return false;
    m /= 4;
    for (std::size_t p : {2u, 3u, 5u})
      while (m % p == 0) m /= p;
    return m == 1;
  };
  for (std::size_t n = 1; n < 3000; ++n) {
    const std::size_t len = chatter_fft_length(n);
    ASSERT_GE(len, n);
    ASSERT_TRUE(valid(len)) << n;
    for (std::size_t shorter = n; shorter < len; ++shorter) ASSERT_FALSE(valid(shorter)) << n;
  }
}

TEST(Metrics, EffortOfAConstantTorqueIsItsSquareTimesTheDuration) {
  Trace tr = zero_trace(2000);
  for (std::size_t k = 0; k < tr.size(); ++k) tr.tau[k] << 3.0, -2.0, 0, 0, 0, 1.5;
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.effort[0], 9.0 * 2.0, 1e-12);
  EXPECT_NEAR(m.effort[1], 4.0 * 2.0, 1e-12);
  EXPECT_NEAR(m.effort[5], 2.25 * 2.0, 1e-12);
  EXPECT_NEAR(m.effort_total, (9.0 + 4.0 + 2.25) * 2.0, 1e-12);
  EXPECT_EQ(m.chattering.torque_variation_total, 0.0);
  EXPECT_EQ(m.chattering.hf_power_share_total, 0.0);
}

TEST(Metrics, SaturationTimeCountsCommandsAboveTheLimit) {
  const double dt = 1e-3;
  Trace tr = zero_trace(100, dt);
  const Vec6 limit = Vec6::Constant(10.0);
  for (std::size_t k = 10; k < 17; ++k) tr.tau_cmd[k][0] = 12.0;   // 7 samples
  for (std::size_t k = 15; k < 20; ++k) tr.tau_cmd[k][3] = -15.0;  // 5 samples, 2 shared
  for (std::size_t k = 50; k < 60; ++k) tr.tau_cmd[k][1] = 10.0;   // at the limit: not counted
  for (std::size_t k = 60; k < 70; ++k) tr.tau_cmd[k][2] = 10.0 * (1 + 1e-13);  // within tolerance
  const Metrics m = compute_metrics(tr, limit, {});
  EXPECT_NEAR(m.saturation_time[0], 7 * dt, 1e-15);
  EXPECT_NEAR(m.saturation_time[3], 5 * dt, 1e-15);
  EXPECT_EQ(m.saturation_time[1], 0.0);
  EXPECT_EQ(m.saturation_time[2], 0.0);
  EXPECT_NEAR(m.saturation_time_any, 10 * dt, 1e-15);
}

TEST(Metrics, SlidingRmsIsPerJointAndOfTheNorm) {
  Trace tr = zero_trace(400);
  for (std::size_t k = 0; k < tr.size(); ++k) {
    tr.s[k][0] = k % 2 ? 3.0 : -3.0;
    tr.s[k][1] = 4.0;
    tr.s[k][2] = k < 100 ? 2.0 : 0.0;  // sqrt(4 / 4) = 1
  }
  const Metrics m = metrics_of(tr);
  EXPECT_NEAR(m.sliding_rms[0], 3.0, 1e-14);
  EXPECT_NEAR(m.sliding_rms[1], 4.0, 1e-14);
  EXPECT_NEAR(m.sliding_rms[2], 1.0, 1e-14);
  EXPECT_NEAR(m.sliding_rms_total, std::sqrt(9.0 + 16.0 + 1.0), 1e-14);
}

TEST(Metrics, EmptyTraceGivesZeros) {
  const Metrics m = metrics_of(Trace{});
  EXPECT_EQ(m.samples, 0u);
  EXPECT_EQ(m.duration, 0.0);
  EXPECT_FALSE(m.tool_converged);
  const double scalars[] = {m.tool_rms, m.tool_mean, m.tool_variance, m.tool_max,
                            m.tool_convergence_time, m.chattering.torque_variation_total,
                            m.chattering.hf_power_share_total, m.effort_total, m.saturation_time_any,
                            m.sliding_rms_total};
  for (double x : scalars) EXPECT_EQ(x, 0.0);
  for (const VecN* v : {&m.joint_rms, &m.joint_max, &m.joint_convergence_time, &m.chattering.torque_variation,
                        &m.chattering.hf_power_share, &m.effort, &m.saturation_time, &m.sliding_rms})
    EXPECT_TRUE(v->isZero(0));
}

TEST(Metrics, MalformedTracesAreProgrammingErrors) {
  Trace tr = zero_trace(10);
  tr.tau.pop_back();
  try {
    metrics_of(tr);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("trace.tau has 9 samples, trace.t has 10"),
              std::string::npos)
        << e.what();
  }
  tr = zero_trace(10);
  tr.s[3][2] = std::nan("");
  EXPECT_THROW(metrics_of(tr), std::invalid_argument);
  tr = zero_trace(10);
  tr.dt = 0;
  EXPECT_THROW(metrics_of(tr), std::invalid_argument);
  EXPECT_THROW(compute_metrics(zero_trace(10), -kNoLimit, {}), std::invalid_argument);
}

TEST(Metrics, BadOptionsAreInputErrorsNamingTheField) {
  MetricOptions o;
  o.chatter_cutoff_hz = -1;
  try {
    metrics_of(zero_trace(10), o);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.chatter_cutoff_hz"), std::string::npos)
        << e.what();
  }
  const MetricOptions read = read_config(json{{"tool_band", 0.002}}, Where("exp.json", "metrics"), MetricOptions{});
  EXPECT_EQ(read.tool_band, 0.002);
  EXPECT_EQ(read.chatter_cutoff_hz, MetricOptions{}.chatter_cutoff_hz);
  EXPECT_THROW(read_config(json{{"cutoff", 10}}, Where("exp.json", "metrics"), MetricOptions{}), InputError);
  // the reader checks types, validate() the ranges: both name the file and the field
  try {
    read_config(json{{"joint_band", -1}}, Where("exp.json", "metrics"), MetricOptions{});
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "exp.json: metrics.joint_band: must be finite and >= 0 (got -1)");
  }
}

TEST(Metrics, JsonRoundTripIsExact) {
  const Trace tr = random_trace(777, 3);
  Vec6 limit = Vec6::Constant(60.0);
  MetricOptions o;
  o.tool_band = 1.3e-4;
  o.chatter_cutoff_hz = 11.0;
  const Metrics m = compute_metrics(tr, limit, o);
  ASSERT_GT(m.saturation_time_any, 0.0);
  const json doc = to_json(m);
  for (const char* key : {"samples", "duration", "options", "tool_error", "joint_error",
                          "chattering", "effort", "saturation_time", "sliding"})
    EXPECT_TRUE(doc.contains(key)) << key;
  const Metrics back = metrics_from_json(json::parse(doc.dump()), Where("golden.json"));
  EXPECT_EQ(to_json(back), doc);
  EXPECT_EQ(back.tool_variance, m.tool_variance);
  EXPECT_EQ(back.chattering.hf_power_share, m.chattering.hf_power_share);
  EXPECT_EQ(back.joint_convergence_time, m.joint_convergence_time);
  EXPECT_EQ(back.tool_converged, m.tool_converged);
  EXPECT_EQ(back.samples, m.samples);
  EXPECT_EQ(back.options.tool_band, o.tool_band);
}

TEST(Metrics, MetricsFromJsonRejectsUnknownAndMissingKeys) {
  const json doc = to_json(metrics_of(random_trace(50, 1)));
  json typo = doc;
  typo["tool_error"]["rsm"] = 0.1;
  try {
    metrics_from_json(typo, Where("golden.json"));
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("golden.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find("tool_error.rsm"), std::string::npos) << msg;
    EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
  }
  json missing = doc;
  missing["sliding"].erase("total");
  try {
    metrics_from_json(missing, Where("golden.json"));
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sliding.total: is required"), std::string::npos)
        << e.what();
  }
  json top = doc;
  top["extra"] = 1;
  EXPECT_THROW(metrics_from_json(top, Where("golden.json")), InputError);
  json short_vec = doc;
  short_vec["effort"]["per_joint"].erase(0);
  EXPECT_THROW(metrics_from_json(short_vec, Where("golden.json")), InputError);
}

TEST(MetricColumns, EachColumnIsItsMetricInTheUnitItsNameGives) {
  Metrics m;
  m.tool_rms = 0.002;
  m.tool_mean = 0.001;
  m.tool_variance = 3e-6;
  m.tool_max = 0.025;
  m.tool_steady_rms = 4e-5;
  m.tool_convergence_time = 0.5;
  m.chattering.torque_variation_total = 120;
  m.chattering.hf_power_share_total = 0.25;
  m.effort_total = 6000;
  m.saturation_time_any = 0.125;
  m.sliding_rms_total = 0.03;
  // name -> value in that unit, and the table's (a share in %)
  const std::vector<std::tuple<std::string, double, double>> expected = {
      {"tool_rms_mm", 2, 2},
      {"tool_mean_mm", 1, 1},
      {"tool_variance_mm2", 3, 3},
      {"tool_max_mm", 25, 25},
      {"tool_steady_rms_mm", 0.04, 0.04},
      {"convergence_time_s", 0.5, 0.5},
      {"torque_variation_Nm_per_s", 120, 120},
      {"hf_power_share", 0.25, 25},
      {"effort_N2m2s", 6000, 6000},
      {"saturation_time_s", 0.125, 0.125},
      {"sliding_rms", 0.03, 0.03}};
  const std::vector<MetricColumn>& columns = metric_columns();
  ASSERT_EQ(columns.size(), expected.size());
  for (std::size_t k = 0; k < columns.size(); ++k) {
    EXPECT_EQ(columns[k].name, std::get<0>(expected[k]));
    EXPECT_NEAR(columns[k].value(m), std::get<1>(expected[k]), 1e-12) << columns[k].name;
    EXPECT_NEAR(columns[k].table_value(m), std::get<2>(expected[k]), 1e-12) << columns[k].name;
  }
}
