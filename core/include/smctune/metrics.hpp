#pragma once
// What a closed-loop run recorded, and the figures of merit computed from it (docs/METRICS.md).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/names.hpp"
#include "smctune/trace.hpp"

namespace smctune {
class Where;
}

namespace smctune {

struct MetricOptions {
  double tool_band = 1e-3;         ///< [m] convergence band of the tool-point error, finite, >= 0
  double joint_band = 1e-3;        ///< [rad] convergence band of each joint error, finite, >= 0
  double chatter_cutoff_hz = 15.0; ///< torque power above this frequency counts as chattering, > 0
  /// [s] start of the steady-state window of the tool error (after the initial transient), >= 0
  double steady_after = 2.0;

  static constexpr bool kHasFields = true;  ///< fields.hpp: the keys of a "metrics" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("tool_band", s.tool_band);
    a("joint_band", s.joint_band);
    a("chatter_cutoff_hz", s.chatter_cutoff_hz);
    a("steady_after", s.steady_after);
  }
  /// Throws InputError "<file>: <at>.<field>: ..." for a value outside the ranges above.
  void validate(const Where& at) const;
};

/// The chattering measures of one torque signal (docs/METRICS.md): the command's are a result's
/// "chattering" object, the applied torque's (a non-ideal loop only) its "applied_chattering".
struct Chattering {
  VecN torque_variation = VecN::Zero(kDof);  ///< total variation of tau per second [N m / s]
  double torque_variation_total = 0;     ///< sum over joints
  VecN hf_power_share = VecN::Zero(kDof);    ///< share of (mean-removed) torque power above the cutoff
  double hf_power_share_total = 0;       ///< same, powers summed over joints
  /// Averaged power of the chattering: the mean square over the steady window (t >= steady_after)
  /// of the torque's part above the cutoff [N^2 m^2] (docs/METRICS.md, after Perez-Ventura and
  /// Fridman's AP criterion)
  VecN averaged_power = VecN::Zero(kDof);
  double averaged_power_total = 0;       ///< sum over joints

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("torque_variation", s.torque_variation);
    a("torque_variation_total", s.torque_variation_total);
    a("hf_power_share", s.hf_power_share);
    a("hf_power_share_total", s.hf_power_share_total);
    a("averaged_power", s.averaged_power);
    a("averaged_power_total", s.averaged_power_total);
  }
};
/// The chattering measures of `tau` sampled every `dt` [s] (at least one sample); the averaged
/// power over the samples from `steady_from` on (all of them when that is 0 or past the end).
Chattering chattering_of(const JointSeries& tau, double dt, double cutoff_hz, std::size_t steady_from = 0);

struct Metrics {
  MetricOptions options;  ///< the options these metrics were computed with (bands, cutoff)
  std::size_t samples = 0;
  double duration = 0;  ///< [s] covered by the trace
  // tool-point position error e_p(t) = ||p_d - p|| [m]
  double tool_rms = 0, tool_mean = 0, tool_variance = 0, tool_max = 0;
  /// RMS and max over samples at t >= options.steady_after (the whole run if it ended before)
  double tool_steady_rms = 0, tool_steady_max = 0;
  // joint errors e = q_d - q [rad]
  VecN joint_rms = VecN::Zero(kDof), joint_max = VecN::Zero(kDof);  ///< one per joint
  /// Earliest time after which the error stays inside the band until the end [s]; equals
  /// `duration` (and converged = false) when it never settles.
  double tool_convergence_time = 0;
  bool tool_converged = false;
  VecN joint_convergence_time = VecN::Zero(kDof);
  Chattering chattering;  ///< of the command (Trace::tau)
  /// The same measures on the torque that acts on the joints (Trace::tau_applied), when the loop
  /// is not ideal.
  std::optional<Chattering> applied;
  // effort and saturation
  VecN effort = VecN::Zero(kDof);            ///< integral of tau_i^2 dt [N^2 m^2 s]
  double effort_total = 0;
  VecN saturation_time = VecN::Zero(kDof);   ///< time with |tau_cmd_i| above its limit [s]
  double saturation_time_any = 0;        ///< time with any joint saturated [s]
  // sliding variable
  VecN sliding_rms = VecN::Zero(kDof);
  double sliding_rms_total = 0;          ///< sqrt(mean over time of ||s||^2)

  /// The layout of a result's "metrics" object (docs/METRICS.md).
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("samples", s.samples);
    a("duration", s.duration);
    a("options", s.options);
    a.group("tool_error", [&](auto& g) {
      g("rms", s.tool_rms);
      g("mean", s.tool_mean);
      g("variance", s.tool_variance);
      g("max", s.tool_max);
      g("steady_rms", s.tool_steady_rms);
      g("steady_max", s.tool_steady_max);
      g("convergence_time", s.tool_convergence_time);
      g("converged", s.tool_converged);
    });
    a.group("joint_error", [&](auto& g) {
      g("rms", s.joint_rms);
      g("max", s.joint_max);
      g("convergence_time", s.joint_convergence_time);
    });
    a("chattering", s.chattering);
    a("applied_chattering", s.applied);
    a.group("effort", [&](auto& g) {
      g("per_joint", s.effort);
      g("total", s.effort_total);
    });
    a.group("saturation_time", [&](auto& g) {
      g("per_joint", s.saturation_time);
      g("any", s.saturation_time_any);
    });
    a.group("sliding", [&](auto& g) {
      g("rms", s.sliding_rms);
      g("total", s.sliding_rms_total);
    });
  }
};

/// A chattering measure as a number, for cost functions and fronts: the total torque variation
/// [N m/s] or averaged power [N^2 m^2] of the command, or of the applied torque (for an ideal loop
/// the applied torque is the command, and these give the command's).
enum class ChatteringMeasure { torque_variation, averaged_power, applied_torque_variation, applied_averaged_power };
inline constexpr EnumName<ChatteringMeasure> kChatteringMeasures[] = {
    {ChatteringMeasure::torque_variation, "torque_variation"},
    {ChatteringMeasure::averaged_power, "averaged_power"},
    {ChatteringMeasure::applied_torque_variation, "applied_torque_variation"},
    {ChatteringMeasure::applied_averaged_power, "applied_averaged_power"}};
constexpr const auto& enum_names(ChatteringMeasure) { return kChatteringMeasures; }
double chattering_value(const Metrics& metrics, ChatteringMeasure measure);

/// Computes every metric; all results are finite for any finite trace (an empty trace gives zeros).
/// `torque_limit` [N m], >= 0 (+inf: no limit), one per joint of the trace. A trace whose vectors differ in length from `t`, a
/// non-finite sample, dt <= 0 or a negative limit throw std::invalid_argument (a caller's bug); bad
/// options throw InputError. Allocates only the FFT buffers, once per spectrum (two: the run, and
/// the steady window of the averaged power).
Metrics compute_metrics(const Trace& trace, const VecN& torque_limit, const MetricOptions& options);

/// Length of the FFT used for hf_power_share of an N-sample trace: the smallest M >= N of the form
/// 4 * 2^a 3^b 5^c (M = N for the usual N = 10000); the mean-removed torque is zero-padded to M.
std::size_t chatter_fft_length(std::size_t samples);

/// A result's "metrics" object: to_json_fields(metrics) (the layout is in docs/METRICS.md).
nlohmann::json to_json(const Metrics& metrics);
/// The metrics of a result file (its "metrics" object, as to_json_fields writes it), strict: every
/// key is required and unknown keys are InputErrors naming the file and the field; the options are
/// validated. Doubles round-trip exactly through a dump/parse.
Metrics metrics_from_json(const nlohmann::json& node, const Where& where);

}  // namespace smctune
