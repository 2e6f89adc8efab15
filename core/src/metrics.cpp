// Figures of merit of one closed-loop run; every definition is in docs/METRICS.md.
#include "smctune/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/FFT>  // Eigen's FFT module (kissfft back end)

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"

namespace smctune {

using nlohmann::json;

namespace {


std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

template <typename V>
void check_samples(const std::vector<V>& v, const char* name, std::size_t n) {
  if (v.size() != n)
    throw std::invalid_argument("compute_metrics: trace." + std::string(name) + " has " +
                                std::to_string(v.size()) + " samples, trace.t has " +
                                std::to_string(n));
  for (std::size_t k = 0; k < n; ++k)
    if (!v[k].allFinite())
      throw std::invalid_argument("compute_metrics: trace." + std::string(name) + "[" +
                                  std::to_string(k) + "] is not finite");
}

void check_trace(const Trace& tr, const Vec6& torque_limit) {
  const std::size_t n = tr.size();
  check_samples(tr.q, "q", n);
  check_samples(tr.dq, "dq", n);
  check_samples(tr.q_d, "q_d", n);
  check_samples(tr.dq_d, "dq_d", n);
  check_samples(tr.tau, "tau", n);
  check_samples(tr.tau_cmd, "tau_cmd", n);
  check_samples(tr.tau_d, "tau_d", n);
  check_samples(tr.s, "s", n);
  check_samples(tr.p, "p", n);
  check_samples(tr.p_d, "p_d", n);
  if (tr.real_loop) {
    check_samples(tr.q_m, "q_m", n);
    check_samples(tr.dq_m, "dq_m", n);
    check_samples(tr.tau_applied, "tau_applied", n);
  }
  if (n > 0 && !(std::isfinite(tr.dt) && tr.dt > 0))
    throw std::invalid_argument("compute_metrics: trace.dt must be finite and > 0 (got " +
                                number(tr.dt) + ")");
  for (int i = 0; i < kDof; ++i)
    if (!(torque_limit[i] >= 0))  // also rejects NaN; +inf means "no limit"
      throw std::invalid_argument("compute_metrics: torque_limit[" + std::to_string(i) +
                                  "] must be >= 0 (got " + number(torque_limit[i]) + ")");
}

bool is_5_smooth(std::size_t m) {
  if (m == 0) return false;
  for (std::size_t p : {2u, 3u, 5u})
    while (m % p == 0) m /= p;
  return m == 1;
}

/// The spectrum of the mean-removed samples tau[from..n) of each joint, zero-padded to
/// chatter_fft_length(n - from): per joint, the power above the cutoff, the total (bins 1..M/2),
/// and the mean square of the part above the cutoff (by Parseval, (1 / (N M)) times the power of
/// the bins above it, each bin below M/2 counted twice for its mirror image, the Nyquist bin once).
struct Band {
  Vec6 high, total, mean_square;
};
Band band_power(const std::vector<Vec6>& tau, std::size_t from, double dt, double cutoff_hz) {
  const std::size_t n = tau.size() - from;
  const std::size_t len = chatter_fft_length(n);
  Vec6 mean = Vec6::Zero();
  for (std::size_t k = from; k < tau.size(); ++k) mean += tau[k];
  mean /= static_cast<double>(n);

  std::vector<double> x(len, 0.0);  // samples n..len-1 stay zero (padding)
  std::vector<std::complex<double>> spectrum(len / 2 + 1);
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);  // bins 0..len/2 of the real transform (unscaled)
  const double df = 1.0 / (static_cast<double>(len) * dt);  // bin spacing [Hz]
  const double scale = 1.0 / (static_cast<double>(n) * static_cast<double>(len));
  Band b;
  for (int i = 0; i < kDof; ++i) {
    for (std::size_t k = 0; k < n; ++k) x[k] = tau[from + k][i] - mean[i];
    fft.fwd(spectrum.data(), x.data(), static_cast<Eigen::Index>(len));
    double high = 0, total = 0, mean_square = 0;
    for (std::size_t j = 1; j <= len / 2; ++j) {
      const double power = std::norm(spectrum[j]);
      total += power;
      if (static_cast<double>(j) * df > cutoff_hz) {
        high += power;
        mean_square += (2 * j == len ? 1.0 : 2.0) * power;
      }
    }
    b.high[i] = high;
    b.total[i] = total;
    b.mean_square[i] = mean_square * scale;
  }
  return b;
}

}  // namespace

Chattering chattering_of(const std::vector<Vec6>& tau, double dt, double cutoff_hz, std::size_t steady_from) {
  Chattering c;
  Vec6 variation = Vec6::Zero();
  for (std::size_t k = 1; k < tau.size(); ++k) variation += (tau[k] - tau[k - 1]).cwiseAbs();
  c.torque_variation = variation / (static_cast<double>(tau.size()) * dt);
  c.torque_variation_total = c.torque_variation.sum();
  // the share over the run (docs/METRICS.md, "High-frequency power share"); the averaged power
  // over the steady window (the whole run when the window is empty)
  const Band run = band_power(tau, 0, dt, cutoff_hz);
  double high_all = 0, total_all = 0;
  for (int i = 0; i < kDof; ++i) {
    c.hf_power_share[i] = run.total[i] > 0 ? run.high[i] / run.total[i] : 0.0;
    high_all += run.high[i];
    total_all += run.total[i];
  }
  c.hf_power_share_total = total_all > 0 ? high_all / total_all : 0.0;
  c.averaged_power = steady_from > 0 && steady_from < tau.size()
                         ? band_power(tau, steady_from, dt, cutoff_hz).mean_square
                         : run.mean_square;
  c.averaged_power_total = c.averaged_power.sum();
  return c;
}


void MetricOptions::validate(const Where& at) const {
  if (!(std::isfinite(tool_band) && tool_band >= 0)) (at / "tool_band").fail("must be finite and >= 0", tool_band);
  if (!(std::isfinite(joint_band) && joint_band >= 0)) (at / "joint_band").fail("must be finite and >= 0", joint_band);
  if (!(std::isfinite(chatter_cutoff_hz) && chatter_cutoff_hz > 0))
    (at / "chatter_cutoff_hz").fail("must be finite and > 0", chatter_cutoff_hz);
  if (!(std::isfinite(steady_after) && steady_after >= 0))
    (at / "steady_after").fail("must be finite and >= 0", steady_after);
}

std::size_t chatter_fft_length(std::size_t samples) {
  std::size_t m = std::max<std::size_t>(samples, 1);
  m = (m + 3) / 4 * 4;  // a multiple of 4 takes Eigen's fast real-input path
  while (!is_5_smooth(m / 4)) m += 4;
  return m;
}

Metrics compute_metrics(const Trace& trace, const Vec6& torque_limit, const MetricOptions& options) {
  options.validate(Where("metric options", "metrics"));
  check_trace(trace, torque_limit);
  Metrics m;
  m.options = options;
  const std::size_t n = trace.size();
  if (n == 0) return m;

  const double dt = trace.dt;
  const double nd = static_cast<double>(n);
  m.samples = n;
  m.duration = nd * dt;

  // Tool-point error: first pass sums, max and the last sample outside the band.
  double sum = 0, sum_sq = 0, max = 0, steady_sq = 0, steady_max = 0;
  std::size_t tool_last_out = 0;  // index of the last outside sample + 1 (0: none)
  std::size_t steady_n = 0, steady_from = n;  // the steady window: samples steady_from.. (t_k >= steady_after)
  for (std::size_t k = 0; k < n; ++k) {
    const double e = (trace.p_d[k] - trace.p[k]).norm();
    sum += e;
    sum_sq += e * e;
    max = std::max(max, e);
    if (e > options.tool_band) tool_last_out = k + 1;
    if (static_cast<double>(k) * dt >= options.steady_after) {
      if (steady_n == 0) steady_from = k;
      steady_sq += e * e;
      steady_max = std::max(steady_max, e);
      ++steady_n;
    }
  }
  m.tool_mean = sum / nd;
  m.tool_rms = std::sqrt(sum_sq / nd);
  m.tool_max = max;
  m.tool_steady_rms = steady_n ? std::sqrt(steady_sq / static_cast<double>(steady_n)) : m.tool_rms;
  m.tool_steady_max = steady_n ? steady_max : m.tool_max;
  double dev_sq = 0;  // second pass: population variance without cancellation
  for (std::size_t k = 0; k < n; ++k) {
    const double d = (trace.p_d[k] - trace.p[k]).norm() - m.tool_mean;
    dev_sq += d * d;
  }
  m.tool_variance = dev_sq / nd;
  m.tool_convergence_time = static_cast<double>(tool_last_out) * dt;
  m.tool_converged = tool_last_out < n;

  // One pass over the joint-space quantities.
  const Vec6 limit = torque_limit * (1.0 + 1e-12);  // tolerance: a torque clamped to the limit
  Vec6 joint_sq = Vec6::Zero(), joint_max = Vec6::Zero();
  Vec6 effort_sum = Vec6::Zero(), saturated = Vec6::Zero(), sliding_sq = Vec6::Zero();
  Vec6 joint_last_out = Vec6::Zero();  // as tool_last_out, per joint (exact integers)
  std::size_t saturated_any = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec6 e = trace.q_d[k] - trace.q[k];
    joint_sq += e.cwiseAbs2();
    joint_max = joint_max.cwiseMax(e.cwiseAbs());
    for (int i = 0; i < kDof; ++i)
      if (std::abs(e[i]) > options.joint_band) joint_last_out[i] = static_cast<double>(k + 1);
    const Vec6& tau = trace.tau[k];
    effort_sum += tau.cwiseAbs2();
    const Eigen::Array<bool, kDof, 1> over = trace.tau_cmd[k].cwiseAbs().array() > limit.array();
    saturated += over.cast<double>().matrix();
    if (over.any()) ++saturated_any;
    sliding_sq += trace.s[k].cwiseAbs2();
  }
  m.joint_rms = (joint_sq / nd).cwiseSqrt();
  m.joint_max = joint_max;
  m.joint_convergence_time = joint_last_out * dt;
  m.effort = effort_sum * dt;
  m.effort_total = m.effort.sum();
  m.saturation_time = saturated * dt;
  m.saturation_time_any = static_cast<double>(saturated_any) * dt;
  m.sliding_rms = (sliding_sq / nd).cwiseSqrt();
  m.sliding_rms_total = std::sqrt(sliding_sq.sum() / nd);

  m.chattering = chattering_of(trace.tau, dt, options.chatter_cutoff_hz, steady_from);
  if (trace.real_loop) m.applied = chattering_of(trace.tau_applied, dt, options.chatter_cutoff_hz, steady_from);
  return m;
}

double chattering_value(const Metrics& m, ChatteringMeasure measure) {
  switch (measure) {
    case ChatteringMeasure::torque_variation: return m.chattering.torque_variation_total;
    case ChatteringMeasure::averaged_power: return m.chattering.averaged_power_total;
    case ChatteringMeasure::applied_torque_variation:
      return m.applied ? m.applied->torque_variation_total : m.chattering.torque_variation_total;
    case ChatteringMeasure::applied_averaged_power:
      return m.applied ? m.applied->averaged_power_total : m.chattering.averaged_power_total;
  }
  return m.chattering.torque_variation_total;
}

json to_json(const Metrics& m) { return to_json_fields(m); }

Metrics metrics_from_json(const json& node, const Where& where) {
  Metrics m;
  read_fields(node, where, m, Presence::required);
  m.options.validate(where / "options");
  return m;
}

}  // namespace smctune
