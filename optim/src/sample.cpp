#include "smctune/sample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/model.hpp"

namespace smctune {

using nlohmann::json;

namespace {

/// The domain of each sampled field: draws and ranges must stay inside (validated where parsed).
struct Domain {
  double lo, hi;
};
constexpr Domain kMassScale{1e-3, kMaxMassScale}, kPayloadMass{0, kMaxMass}, kCom{-kMaxLength, kMaxLength},
    kArmature{0, kMaxInertia}, kViscous{0, kMaxViscous}, kCoulomb{0, kMaxTorque}, kInitialError{-kPi, kPi};

/// Field ids of the per-sample streams (never renumber: recorded sets must expand the same).
enum Stream : unsigned {
  mass_scale_stream = 1, payload_mass_stream, payload_com_stream, armature_stream, viscous_stream,
  coulomb_stream, initial_error_stream, disturbance_seed_stream, noise_seed_stream, engine_stream
};

std::mt19937_64 stream(std::uint64_t seed, std::size_t index, Stream field) {
  const auto lo = [](std::uint64_t v) { return static_cast<std::uint32_t>(v & 0xffffffffu); };
  const auto hi = [](std::uint64_t v) { return static_cast<std::uint32_t>(v >> 32); };
  const std::uint64_t i = index;
  std::seed_seq seq{lo(seed), hi(seed), lo(i), hi(i), static_cast<std::uint32_t>(field)};
  return std::mt19937_64(seq);
}


SampleDistribution distribution_from_json(const json& v, const std::string& source, const std::string& field,
                                          Domain d) {
  SampleDistribution s;
  if (v.is_number()) {
    read_value(v, Where(source, field), s.value);
    check_range(source, field, s.value, d.lo, d.hi);
    return s;
  }
  if (!v.is_object())
    fail(source, field, "must be a number or {\"distribution\": \"uniform\" | \"normal\", ...}", format_json(v));
  const std::string prefix = field;
  const JsonReader r(v, source, prefix);
  const std::string kind = r.get_string("distribution");
  const auto sub = [&](const char* key) { return prefix + "." + key; };
  if (kind == "uniform") {
    r.allow_keys({"distribution", "min", "max"});
    s.kind = SampleDistribution::Kind::uniform;
    s.min = r.get_number("min");
    s.max = r.get_number("max");
  } else if (kind == "normal") {
    r.allow_keys({"distribution", "mean", "sd", "min", "max"});
    s.kind = SampleDistribution::Kind::normal;
    s.mean = r.get_number("mean");
    check_range(source, sub("mean"), s.mean, d.lo, d.hi);
    s.sd = r.get_number("sd");
    check_range(source, sub("sd"), s.sd, 0, d.hi - d.lo, true);
    s.min = r.get_number("min", d.lo);
    s.max = r.get_number("max", d.hi);
  } else {
    fail(source, sub("distribution"), "unknown distribution (valid: uniform, normal)", format_json(r.node().at("distribution")));
  }
  check_range(source, sub("min"), s.min, d.lo, d.hi);
  check_range(source, sub("max"), s.max, d.lo, d.hi);
  if (!(s.min < s.max))
    fail(source, sub("max"), "must be above min (" + format_value(s.min) + "): the range is empty or inverted", s.max);
  return s;
}

/// One distribution for every component (drawn independently) or an array of `n`.
std::vector<SampleDistribution> components_from_json(const JsonReader& r, const char* key, int n, Domain d) {
  if (!r.has(key)) return {};
  const json& v = r.node().at(key);
  std::vector<SampleDistribution> out;
  if (v.is_array()) {
    if (v.size() != static_cast<std::size_t>(n))
      fail(r.source(), r.field(key), "must be one distribution or an array of " + std::to_string(n), format_json(v));
    for (int i = 0; i < n; ++i)
      out.push_back(distribution_from_json(v[static_cast<std::size_t>(i)], r.source(),
                                           r.field(key) + "[" + std::to_string(i) + "]", d));
  } else {
    out.assign(static_cast<std::size_t>(n), distribution_from_json(v, r.source(), r.field(key), d));
  }
  return out;
}

json to_json(const SampleDistribution& s) {
  switch (s.kind) {
    case SampleDistribution::Kind::fixed: return s.value;
    case SampleDistribution::Kind::uniform: return {{"distribution", "uniform"}, {"min", s.min}, {"max", s.max}};
    case SampleDistribution::Kind::normal:
      return {{"distribution", "normal"}, {"mean", s.mean}, {"sd", s.sd}, {"min", s.min}, {"max", s.max}};
  }
  return nullptr;
}

json components_json(const std::vector<SampleDistribution>& v) {
  json a = json::array();
  for (const SampleDistribution& s : v) a.push_back(to_json(s));
  return a;
}

template <int N>
Eigen::Matrix<double, N, 1> draw_components(const std::vector<SampleDistribution>& d, std::mt19937_64 rng) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = d[static_cast<std::size_t>(i)].draw(rng);
  return v;
}

}  // namespace

double SampleDistribution::draw(std::mt19937_64& rng) const {
  switch (kind) {
    case Kind::fixed: return value;
    case Kind::uniform: return min + (max - min) * uniform01(rng);
    case Kind::normal: {
      const double u1 = 1.0 - uniform01(rng);  // (0, 1]: the logarithm is finite
      const double u2 = uniform01(rng);
      const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);  // Box-Muller
      return std::clamp(mean + sd * z, min, max);
    }
  }
  return value;
}

SampleSpec sample_spec_from_json(const json& node, const Where& at) {
  const std::string& source = at.file();
  const JsonReader r(node, at);
  r.allow_keys({"count", "seed", "experiment", "duration", "steady_after", "disturbance", "plant", "mass_scale",
                "payload_mass", "payload_com", "armature", "viscous_friction", "coulomb_friction",
                "initial_error", "disturbance_seeds", "noise_seeds", "engines", "loop"});
  SampleSpec s;
  json base = json::object();
  for (const char* key : {"experiment", "duration", "steady_after", "disturbance", "plant", "loop"})
    if (r.has(key)) base[key] = r.node().at(key);
  if (!r.has("experiment")) r.get_string("experiment");  // throws "is required"
  s.base = read_config(base, at, ScenarioSpec{});
  if (!r.has("count")) r.get_integer("count");  // throws "is required"
  s.count = static_cast<std::size_t>(r.get_integer_in("count", 0, 1, static_cast<long long>(kMaxSampleCount)));
  s.seed = r.get_seed("seed", s.seed);
  if (r.has("mass_scale")) s.mass_scale = distribution_from_json(r.node().at("mass_scale"), source, r.field("mass_scale"), kMassScale);
  if (r.has("payload_mass"))
    s.payload_mass = distribution_from_json(r.node().at("payload_mass"), source, r.field("payload_mass"), kPayloadMass);
  s.payload_com = components_from_json(r, "payload_com", 3, kCom);
  s.armature = components_from_json(r, "armature", kDof, kArmature);
  s.viscous_friction = components_from_json(r, "viscous_friction", kDof, kViscous);
  s.coulomb_friction = components_from_json(r, "coulomb_friction", kDof, kCoulomb);
  s.initial_error = components_from_json(r, "initial_error", kDof, kInitialError);
  s.disturbance_seeds = r.get_bool("disturbance_seeds", false);
  s.noise_seeds = r.get_bool("noise_seeds", false);
  if (r.has("engines")) {
    const json& a = r.array("engines");
    if (a.empty()) fail(source, r.field("engines"), "must list at least one engine", "[]");
    for (std::size_t i = 0; i < a.size(); ++i) s.engines.push_back(plant_engine_from_json(a[i], r.where("engines")[i]));
  }
  return s;
}

json to_json(const SampleSpec& s) {
  json j = to_json_fields(s.base);  // experiment (inline), duration, steady_after, disturbance, plant, loop
  j["count"] = s.count;
  j["seed"] = s.seed;
  if (s.mass_scale) j["mass_scale"] = to_json(*s.mass_scale);
  if (s.payload_mass) j["payload_mass"] = to_json(*s.payload_mass);
  const std::pair<const char*, const std::vector<SampleDistribution>*> lists[] = {
      {"payload_com", &s.payload_com}, {"armature", &s.armature}, {"viscous_friction", &s.viscous_friction},
      {"coulomb_friction", &s.coulomb_friction}, {"initial_error", &s.initial_error}};
  for (const auto& [key, list] : lists)
    if (!list->empty()) j[key] = components_json(*list);
  j["disturbance_seeds"] = s.disturbance_seeds;
  j["noise_seeds"] = s.noise_seeds;
  if (!s.engines.empty()) {
    json e = json::array();
    for (PlantEngine p : s.engines) e.push_back(to_string(p));
    j["engines"] = e;
  }
  return j;
}

std::vector<ScenarioSpec> expand_sample(const std::shared_ptr<const SampleSpec>& spec) {
  const SampleSpec& s = *spec;
  std::vector<ScenarioSpec> out;
  out.reserve(s.count);
  const ModelSpec base_plant = s.base.plant ? *s.base.plant : s.base.base->plant;
  const RobotParams& set = *base_plant.set;  // resolved where the experiment or plant was parsed
  for (std::size_t i = 0; i < s.count; ++i) {
    ScenarioSpec sc = s.base;
    sc.sample = spec;
    sc.sample_index = i;
    ModelSpec p = base_plant;
    if (s.mass_scale) {
      auto rng = stream(s.seed, i, mass_scale_stream);
      p.mass_scale = s.mass_scale->draw(rng);
    }
    if (s.payload_mass || !s.payload_com.empty()) {
      Payload pl = p.payload ? *p.payload : set.payload;
      if (s.payload_mass) {
        auto rng = stream(s.seed, i, payload_mass_stream);
        pl.mass = s.payload_mass->draw(rng);
      }
      if (!s.payload_com.empty()) pl.com = draw_components<3>(s.payload_com, stream(s.seed, i, payload_com_stream));
      p.payload = pl;
    }
    if (!s.armature.empty()) p.armature = draw_components<kDof>(s.armature, stream(s.seed, i, armature_stream));
    if (!s.viscous_friction.empty() || !s.coulomb_friction.empty()) {
      JointFriction f = p.friction ? *p.friction : set.friction;
      if (!s.viscous_friction.empty())
        f.viscous = draw_components<kDof>(s.viscous_friction, stream(s.seed, i, viscous_stream));
      if (!s.coulomb_friction.empty())
        f.coulomb = draw_components<kDof>(s.coulomb_friction, stream(s.seed, i, coulomb_stream));
      p.friction = f;
    }
    if (!s.engines.empty()) {
      auto rng = stream(s.seed, i, engine_stream);
      p.engine = s.engines[static_cast<std::size_t>(uniform01(rng) * static_cast<double>(s.engines.size()))];
    }
    sc.plant = p;
    if (!s.initial_error.empty())
      sc.initial_error = draw_components<kDof>(s.initial_error, stream(s.seed, i, initial_error_stream));
    if (s.disturbance_seeds) sc.disturbance_seed = stream(s.seed, i, disturbance_seed_stream)();
    if (s.noise_seeds) sc.noise_seed = stream(s.seed, i, noise_seed_stream)();
    out.push_back(std::move(sc));
  }
  return out;
}

json sample_draws_json(const std::vector<ScenarioSpec>& scenarios) {
  json list = json::array();
  for (const ScenarioSpec& s : scenarios) {
    if (!s.sample) continue;
    const ModelSpec& p = *s.plant;
    json j = {{"scenario", s.label()}, {"sample", s.sample_index}, {"mass_scale", p.mass_scale},
              {"engine", to_string(p.engine)}};
    if (p.payload) j["payload"] = to_json_fields(*p.payload);
    if (p.armature) j["armature"] = vec_json(*p.armature);
    if (p.friction) j["friction"] = to_json_fields(*p.friction);
    if (s.initial_error) j["initial_error"] = vec_json(*s.initial_error);
    if (s.disturbance_seed) j["disturbance_seed"] = *s.disturbance_seed;
    if (s.noise_seed) j["noise_seed"] = *s.noise_seed;
    list.push_back(j);
  }
  return list;
}

}  // namespace smctune
