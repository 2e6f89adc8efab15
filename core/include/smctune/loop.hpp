#pragma once
// The loop between the controller and the plant, as a real arm has it (docs/SIMULATION.md, "The
// loop"): the control rate, a latency between the sample and the torque taking effect, encoder
// quantisation and measurement noise, measured or estimated joint velocities, a torque-rate limit
// on the command and a first-order actuator lag. Every element is off by default: the ideal loop
// (exact state every period, torque at once) is today's loop, bit for bit. simulate() runs the
// stages; the value types here hold the settings and the per-run state of each one.
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/names.hpp"
#include "smctune/types.hpp"

namespace smctune {

class Where;

/// Where the controller's joint velocities come from.
enum class VelocitySource {
  measured,    ///< a velocity sensor: the true velocity, quantised and with noise of its own
  difference,  ///< backward difference of the measured positions, optionally low-passed
};
inline constexpr EnumName<VelocitySource> kVelocitySources[] = {{VelocitySource::measured, "measured"},
                                                               {VelocitySource::difference, "difference"}};
constexpr const auto& enum_names(VelocitySource) { return kVelocitySources; }

inline constexpr double kMaxLatency = 0.1;           ///< [s]
inline constexpr int kMaxLatencyPeriods = 100;       ///< latency / period
inline constexpr double kMaxActuatorLag = 1.0;       ///< [s]
inline constexpr int kMaxEncoderBits = 40;

/// A loop profile: an experiment's "loop" (a shipped name from data/loops/, a file, or inline).
struct LoopProfile {
  std::string name;  ///< the shipped profile's name ("" inline); recorded, not used
  std::string description;
  /// Control rate [Hz]; unset: the reference's. When set, the experiment's reference.dt must be
  /// 1 / rate_hz (the reference is sampled at the control instants).
  std::optional<double> rate_hz;
  /// [s] from the sample at t_k to the torque taking effect: the command from t_k acts on
  /// [t_k + L, t_{k+1} + L). On [0, L) the arm is held by the gravity torque at q(0).
  double latency = 0;
  /// Encoder: q_m = step round(q / step) per joint; step 2 pi / 2^bits from encoder_bits, or
  /// encoder_step [rad] (give one of the two; 0 = exact).
  int encoder_bits = 0;
  VecN encoder_step = VecN::Zero(1);
  VecN position_noise = VecN::Zero(1);  ///< standard deviation of Gaussian noise on q_m [rad]
  VelocitySource velocity = VelocitySource::measured;
  VecN velocity_noise = VecN::Zero(1);  ///< measured velocity: standard deviation [rad/s]
  VecN velocity_step = VecN::Zero(1);   ///< measured velocity: quantisation step [rad/s] (0 = exact)
  /// difference: first-order low-pass of the difference quotient, cutoff [Hz] (0 = none),
  /// y_k = y_{k-1} + a (x_k - y_{k-1}), a = 1 - exp(-2 pi f_c h).
  double velocity_cutoff_hz = 0;
  std::uint64_t noise_seed = 1;  ///< the sensor noise's own generator
  /// Actuator: T_a dtau_a/dt = tau_held - tau_a, integrated with the plant [s] (0 = none).
  double actuator_time_constant = 0;
  /// |tau_k - tau_{k-1}| <= R h on the command after saturation [N m / s] (unset: none).
  std::optional<double> torque_rate_limit;

  static constexpr bool kHasFields = true;  ///< fields.hpp: a "loop" object (data/loops/*.json)
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("name", s.name);
    a("description", s.description);
    a("rate_hz", s.rate_hz);
    a("latency", s.latency);
    a("encoder_bits", s.encoder_bits);
    a("encoder_step", per_joint(s.encoder_step));
    a("position_noise", per_joint(s.position_noise));
    a("velocity", s.velocity);
    a("velocity_noise", per_joint(s.velocity_noise));
    a("velocity_step", per_joint(s.velocity_step));
    a("velocity_cutoff_hz", s.velocity_cutoff_hz);
    a("noise_seed", s.noise_seed);
    a("actuator_time_constant", s.actuator_time_constant);
    a("torque_rate_limit", s.torque_rate_limit);
  }
  /// Each field's range (one line naming the field and the value).
  void validate(const Where& at) const;
  /// The quantisation step per joint [rad] (from the bits or the step; zero: exact): one value
  /// (every joint) or one per joint, as the per-joint fields.
  VecN position_step() const;
  /// Every per-joint field (one value, or one per joint) fits an arm of `joints` joints: an
  /// InputError naming the field below `at` otherwise.
  void check_joints(int joints, const Where& at) const;
  bool exact_sensor() const;  ///< the controller reads the true state
  bool ideal() const;         ///< every element off: today's loop
};

/// A "loop" value: a shipped name or file (string) or an inline object; an InputError at `at`.
void read_value(const nlohmann::json& v, const Where& at, LoopProfile& out);
nlohmann::json write_value(const LoopProfile& profile);
/// A shipped profile (data/loops/NAME.json) or a file, from catalogue `c`.
LoopProfile load_loop_profile(const std::string& name_or_path, const Catalogue& c = shipped_catalogue());

/// The profile's constraints against the run's control period h [s]: rate_hz = 1/h (to 1e-9
/// relative), latency <= kMaxLatencyPeriods h. `at` is the "loop" field.
void check_loop_period(const LoopProfile& loop, double period, const Where& at);

// ---- stages, one run each (allocated at the start of a run, nothing per period) ----------------

/// Sensor: the measured positions and velocities the controller sees at a sample. A template on
/// the joint vector (Vec6 on a UR set, VecN on a URDF arm; loop.cpp has both).
template <class Vec>
class BasicSensor {
 public:
  /// `joints`: the arm's (the profile fits it: LoopProfile::check_joints).
  BasicSensor(const LoopProfile& loop, double period, int joints);
  /// The reading of the true state (q, dq) at the next sample. The difference estimator has no
  /// previous sample at the first one: it then reads the true velocity (the run's initial state).
  void read(const Vec& q, const Vec& dq, Vec& q_m, Vec& dq_m);
  /// The difference estimator's low-pass coefficient a (1: none); the reading's tangent needs it.
  double smoothing() const { return a_; }

 private:
  const LoopProfile& loop_;
  Vec step_, position_noise_, velocity_noise_, velocity_step_;  ///< the profile's, per joint
  double h_, a_;
  std::mt19937_64 rng_;
  StandardNormal normal_;
  bool first_ = true;
  Vec q_prev_, v_filtered_;
};
using Sensor = BasicSensor<Vec6>;

/// Encoder quantisation: step round(x / step) per joint, x where the step is zero.
template <class Vec>
Vec quantise(const Vec& x, const Vec& step) {
  Vec out(x.size());
  for (int i = 0; i < x.size(); ++i) out[i] = step[i] > 0 ? step[i] * std::round(x[i] / step[i]) : x[i];
  return out;
}

/// Command shaping and transport: the rate limit, then a queue of the last commands from which
/// the latency picks the torque held on each part of a period.
template <class Vec>
class BasicTransport {
 public:
  /// `hold`: the torque before the first command takes effect (and the rate limiter's previous).
  BasicTransport(const LoopProfile& loop, double period, const Vec& hold);
  /// Pushes the (saturated) command of sample k, rate-limited.
  void push(const Vec& command);
  /// The fraction of the period [s] during which the older command still acts (0: one segment).
  double split() const { return split_; }
  /// Torque held on [t_k, t_k + split) (older) and on [t_k + split, t_{k+1}) (newer), after push(k).
  const Vec& older() const { return at(whole_ + 1); }
  const Vec& newer() const { return at(whole_); }
  const Vec& latest() const { return at(0); }  ///< the last command pushed (rate-limited), or the hold
  int whole_periods() const { return whole_; }  ///< the latency in whole periods

 private:
  const Vec& at(int age) const;  ///< the command pushed `age` samples ago (the hold before any)
  std::optional<double> rate_;
  double h_;
  int whole_ = 0;      ///< latency in whole periods
  double split_ = 0;   ///< latency's remainder [s]
  Vec hold_;
  std::vector<Vec> queue_;
  long pushed_ = 0;
};
using Transport = BasicTransport<Vec6>;

}  // namespace smctune
