#pragma once
// Sampled scenario sets: a "sample" block of a scenario list (jobs, robustness sets) expands into
// `count` scenarios whose plant, initial error and seeds are drawn from stated distributions.
// Sample i's draws come from generators seeded with (seed, i, field) only, so the expansion never
// depends on the order of evaluation, the thread or rank count, or on which other fields are drawn.
// docs/TUNING.md ("Sampled scenarios") documents every key.
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/cost.hpp"

namespace smctune {

class Where;

inline constexpr std::size_t kMaxSampleCount = 100000;

/// One sampled quantity: a fixed value (a plain number), uniform on [min, max] (min < max), or
/// normal with mean and sd > 0 clamped to [min, max] (by default the field's whole domain).
struct UniformDraw {
  static constexpr const char* kVariantKey = "distribution";
  static constexpr const char* kTag = "uniform";
  double min = 0, max = 0;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("min", s.min);
    a.required("max", s.max);
  }
};
struct NormalDraw {
  static constexpr const char* kVariantKey = "distribution";
  static constexpr const char* kTag = "normal";
  double mean = 0, sd = 0;
  std::optional<double> min, max;  ///< unset: the field's domain (filled in where read)
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("mean", s.mean);
    a.required("sd", s.sd);
    a("min", s.min);
    a("max", s.max);
  }
};
using SampleDistribution = std::variant<double, UniformDraw, NormalDraw>;
/// A draw from `rng` (own transforms of its 64-bit output: the same numbers with any standard library).
double draw(const SampleDistribution& d, std::mt19937_64& rng);

/// A distribution per component of an N-vector: one (drawn independently per component) or an
/// array of N; read as N, written as the array. N = Eigen::Dynamic: per joint of any arm, one
/// distribution (kept as one, written as one) or an array of 1 to kMaxJoints, one per joint.
template <int N>
struct Components {
  std::vector<SampleDistribution> each;
  bool one = false;  ///< given as one distribution (messages name it without an index)
};
template <int N>
void read_value(const nlohmann::json& v, const Where& at, Components<N>& out);
template <int N>
nlohmann::json write_value(const Components<N>& c);

/// A "sample" block. Every distribution is optional; an absent one keeps the base scenario's value.
struct SampleSpec {
  ScenarioSpec base;  ///< experiment (resolved), duration, steady_after, disturbance, plant, loop
  long count = 0;     ///< in [1, 100000]
  std::uint64_t seed = 1;
  std::optional<SampleDistribution> mass_scale;        ///< [0.001, 1000]
  std::optional<SampleDistribution> payload_mass;      ///< [kg], [0, 1e4]
  std::optional<Components<3>> payload_com;            ///< [m], [-100, 100]
  std::optional<Components<Eigen::Dynamic>> armature;  ///< [kg m^2], [0, 1e4], per joint
  std::optional<Components<Eigen::Dynamic>> viscous_friction;  ///< [N m s/rad], [0, 1e4], per joint
  std::optional<Components<Eigen::Dynamic>> coulomb_friction;  ///< [N m], [0, 1e6], per joint
  std::optional<Components<Eigen::Dynamic>> initial_error;  ///< [rad], [-pi, pi], per joint
  bool disturbance_seeds = false;  ///< a drawn disturbance seed per sample
  bool noise_seeds = false;        ///< a drawn path-noise seed per sample
  std::optional<std::vector<PlantEngine>> engines;  ///< drawn with equal probability; unset: the base plant's

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    // the base scenario's keys sit beside the block's own
    a.required("experiment", experiment_field(s.base.experiment, s.base.base));
    a("duration", s.base.duration);
    a("steady_after", s.base.steady_after);
    a("disturbance", s.base.disturbance);
    a("plant", s.base.plant);
    a("loop", s.base.loop);
    a.required("count", s.count);
    a("seed", s.seed);
    a("mass_scale", s.mass_scale);
    a("payload_mass", s.payload_mass);
    a("payload_com", s.payload_com);
    a("armature", s.armature);
    a("viscous_friction", s.viscous_friction);
    a("coulomb_friction", s.coulomb_friction);
    a("initial_error", s.initial_error);
    a("disturbance_seeds", s.disturbance_seeds);
    a("noise_seeds", s.noise_seeds);
    a("engines", s.engines);
  }
  /// The ranges of every distribution (each field's domain), the count, the engines, the base.
  void validate(const Where& at) const;
};

/// Reads the object under "sample" (SampleSpec::fields), fills each normal's unset range with its
/// field's domain, and validates; InputErrors name the field and value.
SampleSpec sample_spec_from_json(const nlohmann::json& node, const Where& at);
nlohmann::json to_json(const SampleSpec& spec);

/// The `count` scenarios of a block, in index order; each points back to `spec`. InputError at `at`
/// (the block) for a draw the base plant cannot take (a per-joint list of another joint count).
std::vector<ScenarioSpec> expand_sample(const std::shared_ptr<const SampleSpec>& spec, const Where& at);

/// What was drawn for each sampled scenario of `scenarios` (others are skipped): [{"scenario",
/// "sample", "mass_scale", "payload", "armature", "friction", "initial_error", "disturbance_seed",
/// "noise_seed", "engine"}]; empty when none is sampled.
nlohmann::json sample_draws_json(const std::vector<ScenarioSpec>& scenarios);

}  // namespace smctune
