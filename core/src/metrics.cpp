// Figures of merit of one closed-loop run; every definition is in docs/METRICS.md.
#include "smctune/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <type_traits>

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

/// No infinity or NaN among x[0..n): x - x is 0 for a finite x and NaN otherwise, and Eigen sums
/// the differences in packets (a floating-point test per entry with an early exit would not vectorise).
bool all_finite(const double* x, std::size_t n) {
  const Eigen::Map<const Eigen::ArrayXd> a(x, static_cast<Eigen::Index>(n));
  return (a - a).sum() == 0;
}

template <typename V>
void check_samples(const V& v, const char* name, std::size_t n, int joints) {
  if (v.size() != n)
    throw std::invalid_argument("compute_metrics: trace." + std::string(name) + " has " +
                                std::to_string(v.size()) + " samples, trace.t has " +
                                std::to_string(n));
  if constexpr (std::is_same_v<V, JointSeries>)
    if (n > 0 && v.joints() != joints)
      throw std::invalid_argument("compute_metrics: trace." + std::string(name) + " has " + std::to_string(v.joints()) +
                                  " joints, the torque limit " + std::to_string(joints));
  if constexpr (std::is_same_v<V, JointSeries>)  // one pass over the flat buffer first
    if (all_finite(v.data(), v.values())) return;
  for (std::size_t k = 0; k < n; ++k)
    if (!v[k].allFinite())
      throw std::invalid_argument("compute_metrics: trace." + std::string(name) + "[" +
                                  std::to_string(k) + "] is not finite");
}

void check_trace(const Trace& tr, const VecN& torque_limit) {
  const int j = static_cast<int>(torque_limit.size());
  const std::size_t n = tr.size();
  check_samples(tr.q, "q", n, j);
  check_samples(tr.dq, "dq", n, j);
  check_samples(tr.q_d, "q_d", n, j);
  check_samples(tr.dq_d, "dq_d", n, j);
  check_samples(tr.tau, "tau", n, j);
  check_samples(tr.tau_cmd, "tau_cmd", n, j);
  check_samples(tr.tau_d, "tau_d", n, j);
  check_samples(tr.s, "s", n, j);
  check_samples(tr.p, "p", n, j);
  check_samples(tr.p_d, "p_d", n, j);
  if (tr.real_loop) {
    check_samples(tr.q_m, "q_m", n, j);
    check_samples(tr.dq_m, "dq_m", n, j);
    check_samples(tr.tau_applied, "tau_applied", n, j);
  }
  if (n > 0 && !(std::isfinite(tr.dt) && tr.dt > 0))
    throw std::invalid_argument("compute_metrics: trace.dt must be finite and > 0 (got " +
                                number(tr.dt) + ")");
  if (j < 1) throw std::invalid_argument("compute_metrics: no torque limit");
  for (int i = 0; i < j; ++i)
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
  VecN high, total, mean_square;
};
Band band_power(const JointSeries& tau, std::size_t from, double dt, double cutoff_hz) {
  const std::size_t n = tau.size() - from;
  const std::size_t len = chatter_fft_length(n);
  const int joints = tau.joints();
  VecN mean = VecN::Zero(joints);
  for (std::size_t k = from; k < tau.size(); ++k) mean += tau[k];
  mean /= static_cast<double>(n);

  std::vector<double> x(len, 0.0);  // samples n..len-1 stay zero (padding)
  std::vector<std::complex<double>> spectrum(len / 2 + 1);
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);  // bins 0..len/2 of the real transform (unscaled)
  const double df = 1.0 / (static_cast<double>(len) * dt);  // bin spacing [Hz]
  const double scale = 1.0 / (static_cast<double>(n) * static_cast<double>(len));
  Band b{VecN(joints), VecN(joints), VecN(joints)};
  for (int i = 0; i < joints; ++i) {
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

/// The joint-space sums of compute_metrics over every sample (docs/METRICS.md).
struct JointSums {
  VecN joint_sq, joint_max, last_out, effort, saturated, sliding_sq;
  std::size_t saturated_any = 0;
};

/// One pass over the joint errors, torques and sliding variables, on N joints (N = Dynamic: the
/// trace's); fixed-size arithmetic for N known at compile time, the same operations either way.
template <int N>
JointSums joint_pass(const Trace& trace, const VecN& torque_limit, double joint_band) {
  using V = Eigen::Matrix<double, N, 1, 0, N == Eigen::Dynamic ? kMaxJoints : N, 1>;
  const int joints = static_cast<int>(torque_limit.size());
  const V limit = torque_limit * (1.0 + 1e-12);  // tolerance: a torque clamped to the limit
  V joint_sq = V::Zero(joints), joint_max = V::Zero(joints);
  V effort_sum = V::Zero(joints), saturated = V::Zero(joints), sliding_sq = V::Zero(joints);
  V last_out = V::Zero(joints);  // the last sample outside the band + 1, per joint (exact integers)
  std::size_t saturated_any = 0;
  for (std::size_t k = 0; k < trace.size(); ++k) {
    const V e = trace.q_d.sample<N>(k) - trace.q.sample<N>(k);
    joint_sq += e.cwiseAbs2();
    joint_max = joint_max.cwiseMax(e.cwiseAbs());
    for (int i = 0; i < joints; ++i)
      if (std::abs(e[i]) > joint_band) last_out[i] = static_cast<double>(k + 1);
    effort_sum += trace.tau.sample<N>(k).cwiseAbs2();
    const Eigen::Array<bool, N, 1, 0, N == Eigen::Dynamic ? kMaxJoints : N, 1> over =
        trace.tau_cmd.sample<N>(k).cwiseAbs().array() > limit.array();
    saturated += over.template cast<double>().matrix();
    if (over.any()) ++saturated_any;
    sliding_sq += trace.s.sample<N>(k).cwiseAbs2();
  }
  return {joint_sq, joint_max, last_out, effort_sum, saturated, sliding_sq, saturated_any};
}

/// The sum over joints. A 6-joint vector is summed as Eigen sums a Vec6 (its pairwise order), so
/// that the UR sets' totals keep the bits they had before arms of other sizes came (issue #20).
double joint_sum(const VecN& v) { return v.size() == kDof ? Vec6(v).sum() : v.sum(); }

}  // namespace

Chattering chattering_of(const JointSeries& tau, double dt, double cutoff_hz, std::size_t steady_from) {
  Chattering c;
  const int joints = tau.joints();
  VecN variation = VecN::Zero(joints);
  for (std::size_t k = 1; k < tau.size(); ++k) variation += (tau[k] - tau[k - 1]).cwiseAbs();
  c.torque_variation = variation / (static_cast<double>(tau.size()) * dt);
  c.torque_variation_total = joint_sum(c.torque_variation);
  // the share over the run (docs/METRICS.md, "High-frequency power share"); the averaged power
  // over the steady window (the whole run when the window is empty)
  const Band run = band_power(tau, 0, dt, cutoff_hz);
  double high_all = 0, total_all = 0;
  c.hf_power_share.resize(joints);
  for (int i = 0; i < joints; ++i) {
    c.hf_power_share[i] = run.total[i] > 0 ? run.high[i] / run.total[i] : 0.0;
    high_all += run.high[i];
    total_all += run.total[i];
  }
  c.hf_power_share_total = total_all > 0 ? high_all / total_all : 0.0;
  c.averaged_power = steady_from > 0 && steady_from < tau.size()
                         ? band_power(tau, steady_from, dt, cutoff_hz).mean_square
                         : run.mean_square;
  c.averaged_power_total = joint_sum(c.averaged_power);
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

Metrics compute_metrics(const Trace& trace, const VecN& torque_limit, const MetricOptions& options) {
  options.validate(Where("metric options", "metrics"));
  check_trace(trace, torque_limit);
  const int joints = static_cast<int>(torque_limit.size());
  Metrics m;
  m.options = options;
  for (VecN* v : {&m.joint_rms, &m.joint_max, &m.joint_convergence_time, &m.effort, &m.saturation_time, &m.sliding_rms,
                  &m.chattering.torque_variation, &m.chattering.hf_power_share, &m.chattering.averaged_power})
    v->setZero(joints);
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

  // One pass over the joint-space quantities (six joints at compile time on a UR set).
  JointSums sums = joints == kDof ? joint_pass<kDof>(trace, torque_limit, options.joint_band)
                                  : joint_pass<Eigen::Dynamic>(trace, torque_limit, options.joint_band);
  const VecN &joint_sq = sums.joint_sq, &joint_max = sums.joint_max, &joint_last_out = sums.last_out;
  const VecN &effort_sum = sums.effort, &saturated = sums.saturated, &sliding_sq = sums.sliding_sq;
  const std::size_t saturated_any = sums.saturated_any;
  m.joint_rms = (joint_sq / nd).cwiseSqrt();
  m.joint_max = joint_max;
  m.joint_convergence_time = joint_last_out * dt;
  m.effort = effort_sum * dt;
  m.effort_total = joint_sum(m.effort);
  m.saturation_time = saturated * dt;
  m.saturation_time_any = static_cast<double>(saturated_any) * dt;
  m.sliding_rms = (sliding_sq / nd).cwiseSqrt();
  m.sliding_rms_total = std::sqrt(joint_sum(sliding_sq) / nd);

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
  // every per-joint array is one value per joint of the same arm
  const auto joints = m.joint_rms.size();
  const std::pair<const char*, const VecN*> per_joint[] = {
      {"joint_error.rms", &m.joint_rms}, {"joint_error.max", &m.joint_max},
      {"joint_error.convergence_time", &m.joint_convergence_time}, {"effort.per_joint", &m.effort},
      {"saturation_time.per_joint", &m.saturation_time}, {"sliding.rms", &m.sliding_rms},
      {"chattering.torque_variation", &m.chattering.torque_variation},
      {"chattering.hf_power_share", &m.chattering.hf_power_share},
      {"chattering.averaged_power", &m.chattering.averaged_power}};
  if (joints < 1) (where / "joint_error.rms").fail("must have one value per joint", "[]");
  for (const auto& [field, v] : per_joint)
    if (v->size() != joints)
      (where / field).fail("must have one value per joint, as joint_error.rms (" + std::to_string(joints) + ")",
                           format_values(*v));
  return m;
}

}  // namespace smctune
