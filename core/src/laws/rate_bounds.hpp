#pragma once
// Internal to the laws: the reasons of the default tuning bounds the laws share (docs/TUNING.md,
// "Bounds"). Rates span from a time constant of the whole 10 s run (0.1 1/s: no effect) to the 1 ms
// control period (1000 1/s: a sampled first-order loop s_{k+1} = (1 - K dt) s_k overshoots beyond
// K dt = 1); switching accelerations reach where the term alone saturates the weakest joint.
#include "smctune/law.hpp"

namespace smctune::law_detail {

inline constexpr const char* kSlowest = "1/T for the 10 s run: a slower term has no effect within a run";
inline constexpr const char* kSampled = "1/dt for the 1 ms period: the sampled loop overshoots beyond K dt = 1";
inline constexpr const char* kNegligibleK2 =
    "the switching term then commands below 1e-3 M_ii rad/s^2 (under 1 mN m on joint 1)";
inline constexpr const char* kSaturatingK2 =
    "min_i tau_max_i / M_ii(q0) = 180 rad/s^2 (joint 2): the switching term alone saturates a joint";

/// A per-joint rate gain [1/s], tuned by default on a log scale from 1/T to 1/dt (0.1 to 1000 at
/// 1 ms; the upper bound follows the period).
inline GainSpec rate_gain(const char* key, double standard, const char* meaning) {
  return gain_spec(key, standard, GainDomain::positive, meaning)
      .joint_wise()
      .log_bounds(0.1, 1000, kSlowest, kSampled)
      .tuned_by_default()
      .scales_with_period(1);
}

/// A per-joint switching acceleration [rad/s^2], tuned by default on a log scale from negligible to
/// the term alone saturating a joint (1e-3 to 200).
inline GainSpec switching_gain(const char* key, double standard, const char* meaning) {
  return gain_spec(key, standard, GainDomain::positive, meaning)
      .joint_wise()
      .log_bounds(1e-3, 200, kNegligibleK2, kSaturatingK2)
      .bounded_by_authority()
      .tuned_by_default();
}

}  // namespace smctune::law_detail
