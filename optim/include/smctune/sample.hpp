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
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/cost.hpp"

namespace smctune {

class Where;

inline constexpr std::size_t kMaxSampleCount = 100000;

/// One sampled quantity: a fixed value, uniform on [min, max] (min < max), or normal with mean and
/// sd > 0 clamped to [min, max] (by default the field's whole domain).
struct SampleDistribution {
  enum class Kind { fixed, uniform, normal };
  Kind kind = Kind::fixed;
  double value = 0;             ///< fixed
  double mean = 0, sd = 0;      ///< normal
  double min = 0, max = 0;      ///< uniform range; normal clamp
  /// A draw from `rng` (own transforms of its 64-bit output: the same numbers with any standard library).
  double draw(std::mt19937_64& rng) const;
};

/// A "sample" block. Every distribution is optional; an absent one keeps the base scenario's value.
struct SampleSpec {
  ScenarioSpec base;  ///< experiment (resolved), duration, steady_after, disturbance, plant, loop
  std::size_t count = 0;      ///< in [1, 100000]
  std::uint64_t seed = 1;
  std::optional<SampleDistribution> mass_scale;        ///< [0.001, 1000]
  std::optional<SampleDistribution> payload_mass;      ///< [kg], [0, 1e4]
  std::vector<SampleDistribution> payload_com;         ///< 3 or none: [m], [-100, 100]
  std::vector<SampleDistribution> armature;            ///< 6 or none: [kg m^2], [0, 1e4]
  std::vector<SampleDistribution> viscous_friction;    ///< 6 or none: [N m s/rad], [0, 1e4]
  std::vector<SampleDistribution> coulomb_friction;    ///< 6 or none: [N m], [0, 1e6]
  std::vector<SampleDistribution> initial_error;       ///< 6 or none: [rad], [-pi, pi]
  bool disturbance_seeds = false;  ///< a drawn disturbance seed per sample
  bool noise_seeds = false;        ///< a drawn path-noise seed per sample
  std::vector<PlantEngine> engines;  ///< drawn with equal probability; empty: the base plant's
};

/// Parses the object under "sample" (`prefix` names it in messages); InputErrors name the field and value.
SampleSpec sample_spec_from_json(const nlohmann::json& node, const Where& at);
nlohmann::json to_json(const SampleSpec& spec);

/// The `count` scenarios of a block, in index order; each points back to `spec`.
std::vector<ScenarioSpec> expand_sample(const std::shared_ptr<const SampleSpec>& spec);

/// What was drawn for each sampled scenario of `scenarios` (others are skipped): [{"scenario",
/// "sample", "mass_scale", "payload", "armature", "friction", "initial_error", "disturbance_seed",
/// "noise_seed", "engine"}]; empty when none is sampled.
nlohmann::json sample_draws_json(const std::vector<ScenarioSpec>& scenarios);

}  // namespace smctune
