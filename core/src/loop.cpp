#include "smctune/loop.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/model.hpp"

namespace smctune {

using nlohmann::json;

namespace {

void check_each(const VecN& v, double hi, const Where& at) {
  for (int i = 0; i < v.size(); ++i) at[static_cast<std::size_t>(i)].check_range(v[i], 0, hi);
}

// The latency in whole periods and its remainder [s] (a remainder within 1e-9 of a period of
// either end is none: 0.004 s is two 2 ms periods whatever the rounding of the quotient).
std::pair<int, double> split_latency(double latency, double period) {
  const double periods = latency / period;
  int whole = static_cast<int>(std::floor(periods + 1e-9));
  double rest = latency - whole * period;
  if (rest < 1e-9 * period) rest = 0;
  return {whole, rest};
}

}  // namespace

void LoopProfile::validate(const Where& at) const {
  if (rate_hz) (at / "rate_hz").check_range(*rate_hz, 0, 1e5, true);
  (at / "latency").check_range(latency, 0, kMaxLatency);
  if (encoder_bits < 0 || encoder_bits > kMaxEncoderBits)
    (at / "encoder_bits").fail("must be in [0, " + std::to_string(kMaxEncoderBits) + "]", encoder_bits);
  check_each(encoder_step, 1, at / "encoder_step");
  if (encoder_bits > 0 && (encoder_step.array() != 0).any())
    (at / "encoder_step").fail("give encoder_bits or encoder_step, not both", format_values(encoder_step));
  check_each(position_noise, 1, at / "position_noise");
  check_each(velocity_noise, 100, at / "velocity_noise");
  check_each(velocity_step, 10, at / "velocity_step");
  (at / "velocity_cutoff_hz").check_range(velocity_cutoff_hz, 0, 1e5);
  if (velocity == VelocitySource::difference) {
    if ((velocity_noise.array() != 0).any())
      (at / "velocity_noise").fail("applies to velocity \"measured\" only", format_values(velocity_noise));
    if ((velocity_step.array() != 0).any())
      (at / "velocity_step").fail("applies to velocity \"measured\" only", format_values(velocity_step));
  } else if (velocity_cutoff_hz != 0) {
    (at / "velocity_cutoff_hz").fail("applies to velocity \"difference\" only", velocity_cutoff_hz);
  }
  (at / "actuator_time_constant").check_range(actuator_time_constant, 0, kMaxActuatorLag);
  if (torque_rate_limit) (at / "torque_rate_limit").check_range(*torque_rate_limit, 0, 1e9, true);
}

VecN LoopProfile::position_step() const {
  return encoder_bits > 0 ? VecN::Constant(1, 2 * kPi / std::ldexp(1.0, encoder_bits)) : encoder_step;
}

void LoopProfile::check_joints(int joints, const Where& at) const {
  for_joints(encoder_step, joints, at / "encoder_step");
  for_joints(position_noise, joints, at / "position_noise");
  for_joints(velocity_noise, joints, at / "velocity_noise");
  for_joints(velocity_step, joints, at / "velocity_step");
}

bool LoopProfile::exact_sensor() const {
  return encoder_bits == 0 && (encoder_step.array() == 0).all() && (position_noise.array() == 0).all() &&
         velocity == VelocitySource::measured && (velocity_noise.array() == 0).all() &&
         (velocity_step.array() == 0).all();
}

bool LoopProfile::ideal() const {
  return exact_sensor() && latency == 0 && actuator_time_constant == 0 && !torque_rate_limit;
}

void read_value(const json& v, const Where& at, LoopProfile& out) {
  if (v.is_string()) {
    const std::string name = v.get<std::string>();
    try {
      out = load_loop_profile(name, catalogue(at));
    } catch (const InputError& e) {
      at.fail(e.what(), "\"" + name + "\"");
    }
    return;
  }
  if (!v.is_object()) at.fail("must be a loop profile's name, a file or an object", format_json(v));
  out = read_config(v, at, LoopProfile{});
}

json write_value(const LoopProfile& profile) { return to_json_fields(profile); }

LoopProfile load_loop_profile(const std::string& name_or_path, const Catalogue& c) {
  const Catalogue::Document d = c.document(DataKind::loop, name_or_path);
  return read_config(d.doc, d.at, LoopProfile{});
}

void check_loop_period(const LoopProfile& loop, double period, const Where& at) {
  if (loop.rate_hz && !(std::abs(1.0 / *loop.rate_hz - period) <= 1e-9 * period))
    (at / "rate_hz")
        .fail("gives a control period of " + format_value(1.0 / *loop.rate_hz) + " s but reference.dt is " +
                  format_value(period) + " s (set reference.dt to the profile's period)",
              *loop.rate_hz);
  if (loop.latency > kMaxLatencyPeriods * period * (1 + 1e-12))
    (at / "latency")
        .fail("must be at most " + std::to_string(kMaxLatencyPeriods) + " control periods (" +
                  format_value(kMaxLatencyPeriods * period) + " s)",
              loop.latency);
}

// ---- sensor -------------------------------------------------------------------------------------

template <class Vec>
BasicSensor<Vec>::BasicSensor(const LoopProfile& loop, double period, int joints)
    : loop_(loop),
      step_(for_joints(loop.position_step(), joints, Where("loop", "encoder_step"))),
      position_noise_(for_joints(loop.position_noise, joints, Where("loop", "position_noise"))),
      velocity_noise_(for_joints(loop.velocity_noise, joints, Where("loop", "velocity_noise"))),
      velocity_step_(for_joints(loop.velocity_step, joints, Where("loop", "velocity_step"))),
      h_(period),
      a_(loop.velocity_cutoff_hz > 0 ? 1.0 - std::exp(-2 * kPi * loop.velocity_cutoff_hz * period) : 1.0),
      rng_(loop.noise_seed),
      q_prev_(Vec::Zero(joints)),
      v_filtered_(Vec::Zero(joints)) {}

template <class Vec>
void BasicSensor<Vec>::read(const Vec& q, const Vec& dq, Vec& q_m, Vec& dq_m) {
  const int n = static_cast<int>(q.size());
  q_m = quantise(q, step_);
  if ((position_noise_.array() != 0).any())
    for (int i = 0; i < n; ++i) q_m[i] += position_noise_[i] * normal_(rng_);
  if (loop_.velocity == VelocitySource::measured) {
    dq_m = quantise(dq, velocity_step_);
    if ((velocity_noise_.array() != 0).any())
      for (int i = 0; i < n; ++i) dq_m[i] += velocity_noise_[i] * normal_(rng_);
  } else {
    const Vec x = first_ ? dq : Vec((q_m - q_prev_) / h_);  // backward difference
    v_filtered_ = first_ ? x : Vec(v_filtered_ + a_ * (x - v_filtered_));
    dq_m = v_filtered_;
  }
  q_prev_ = q_m;
  first_ = false;
}

// ---- command shaping and transport --------------------------------------------------------------

template <class Vec>
BasicTransport<Vec>::BasicTransport(const LoopProfile& loop, double period, const Vec& hold)
    : rate_(loop.torque_rate_limit), h_(period), hold_(hold) {
  std::tie(whole_, split_) = split_latency(loop.latency, period);
  queue_.assign(static_cast<std::size_t>(whole_ + 2), hold);
}

template <class Vec>
const Vec& BasicTransport<Vec>::at(int age) const {
  if (age >= pushed_) return hold_;
  const long slot = (pushed_ - 1 - age) % static_cast<long>(queue_.size());
  return queue_[static_cast<std::size_t>(slot)];
}

template <class Vec>
void BasicTransport<Vec>::push(const Vec& command) {
  const Vec& previous = at(0);
  Vec shaped = command;
  if (rate_) {
    const double step = *rate_ * h_;
    for (int i = 0; i < command.size(); ++i)
      shaped[i] = std::min(std::max(command[i], previous[i] - step), previous[i] + step);
  }
  queue_[static_cast<std::size_t>(pushed_ % static_cast<long>(queue_.size()))] = shaped;
  ++pushed_;
}

template class BasicSensor<Vec6>;
template class BasicSensor<VecN>;
template class BasicTransport<Vec6>;
template class BasicTransport<VecN>;

}  // namespace smctune
