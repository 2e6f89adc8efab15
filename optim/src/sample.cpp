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


/// `d` within its field's domain: a fixed value inside it, a range inside it and not empty, a
/// normal's mean inside it and its sd in (0, the domain's width].
void check_distribution(const SampleDistribution& d, const Where& at, Domain dom) {
  if (const double* v = std::get_if<double>(&d)) return at.check_range(*v, dom.lo, dom.hi);
  double min = 0, max = 0;
  if (const UniformDraw* u = std::get_if<UniformDraw>(&d)) {
    min = u->min;
    max = u->max;
  } else {
    const NormalDraw& n = std::get<NormalDraw>(d);
    (at / "mean").check_range(n.mean, dom.lo, dom.hi);
    (at / "sd").check_range(n.sd, 0, dom.hi - dom.lo, true);
    min = n.min.value_or(dom.lo);
    max = n.max.value_or(dom.hi);
  }
  (at / "min").check_range(min, dom.lo, dom.hi);
  (at / "max").check_range(max, dom.lo, dom.hi);
  if (!(min < max))
    (at / "max").fail("must be above min (" + format_value(min) + "): the range is empty or inverted", max);
}

/// Each distribution of a block with its field's domain and its place in the block.
template <class Spec, class Each>
void for_each_distribution(Spec& s, const Where& at, Each each) {
  if (s.mass_scale) each(*s.mass_scale, at / "mass_scale", kMassScale);
  if (s.payload_mass) each(*s.payload_mass, at / "payload_mass", kPayloadMass);
  const auto components = [&](auto& c, const char* key, Domain dom) {  // one given: named without an index
    if (c)
      for (std::size_t i = 0; i < c->each.size(); ++i) each(c->each[i], c->one ? at / key : (at / key)[i], dom);
  };
  components(s.payload_com, "payload_com", kCom);
  components(s.armature, "armature", kArmature);
  components(s.viscous_friction, "viscous_friction", kViscous);
  components(s.coulomb_friction, "coulomb_friction", kCoulomb);
  components(s.initial_error, "initial_error", kInitialError);
}

template <int N>
Eigen::Matrix<double, N, 1> draw_components(const std::vector<SampleDistribution>& d, std::mt19937_64 rng) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = draw(d[static_cast<std::size_t>(i)], rng);
  return v;
}

/// One draw per joint of an arm of `joints` joints, in joint order from one generator (one
/// distribution: each joint's own draw of it), as draw_components. InputError at `at` for a
/// per-joint list of another length.
VecN draw_joints(const Components<Eigen::Dynamic>& c, int joints, std::mt19937_64 rng, const Where& at) {
  if (!c.one && static_cast<int>(c.each.size()) != joints)
    at.fail("has " + std::to_string(c.each.size()) + " distributions, the arm has " + std::to_string(joints) + " joints",
            format_json(write_any(c.each)));
  VecN v(joints);
  for (int i = 0; i < joints; ++i) v[i] = draw(c.each[c.one ? 0 : static_cast<std::size_t>(i)], rng);
  return v;
}

}  // namespace

double draw(const SampleDistribution& d, std::mt19937_64& rng) {
  if (const UniformDraw* u = std::get_if<UniformDraw>(&d)) return u->min + (u->max - u->min) * uniform01(rng);
  if (const NormalDraw* n = std::get_if<NormalDraw>(&d)) {
    const double u1 = 1.0 - uniform01(rng);  // (0, 1]: the logarithm is finite
    const double u2 = uniform01(rng);
    const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);  // Box-Muller
    return std::clamp(n->mean + n->sd * z, *n->min, *n->max);
  }
  return std::get<double>(d);
}

template <int N>
void read_value(const json& v, const Where& at, Components<N>& out) {
  if constexpr (N == Eigen::Dynamic) {
    if (v.is_array() && (v.empty() || v.size() > static_cast<std::size_t>(kMaxJoints)))
      at.fail("must be one distribution or an array of 1 to " + std::to_string(kMaxJoints) + ", one per joint",
              format_json(v));
  } else if (v.is_array() && v.size() != static_cast<std::size_t>(N)) {
    at.fail("must be one distribution or an array of " + std::to_string(N), format_json(v));
  }
  out.one = !v.is_array();
  if (out.one) {
    SampleDistribution d;
    read_any(v, at, d, Presence::optional);
    out.each.assign(N == Eigen::Dynamic ? 1 : static_cast<std::size_t>(N), d);
    return;
  }
  read_any(v, at, out.each, Presence::optional);
}

template <int N>
json write_value(const Components<N>& c) {
  if (N == Eigen::Dynamic && c.one) return write_any(c.each[0]);
  return write_any(c.each);
}

void SampleSpec::validate(const Where& at) const {
  base.validate(at);
  (at / "count").check_range(static_cast<double>(count), 1, static_cast<double>(kMaxSampleCount));
  if (engines && engines->empty()) (at / "engines").fail("must list at least one engine", "[]");
  for_each_distribution(*this, at, check_distribution);
}

SampleSpec sample_spec_from_json(const json& node, const Where& at) {
  SampleSpec s;
  read_fields(node, at, s);
  for_each_distribution(s, at, [](SampleDistribution& d, const Where&, Domain dom) {
    if (NormalDraw* n = std::get_if<NormalDraw>(&d)) {  // an unset range is the field's whole domain
      n->min = n->min.value_or(dom.lo);
      n->max = n->max.value_or(dom.hi);
    }
  });
  s.validate(at);
  return s;
}

json to_json(const SampleSpec& s) { return to_json_fields(s); }

std::vector<ScenarioSpec> expand_sample(const std::shared_ptr<const SampleSpec>& spec, const Where& at) {
  const SampleSpec& s = *spec;
  std::vector<ScenarioSpec> out;
  out.reserve(static_cast<std::size_t>(s.count));
  const ModelSpec base_plant = s.base.plant ? *s.base.plant : s.base.base->plant;
  // resolved where the experiment or plant was parsed: a DH set, or a URDF arm
  const int joints = base_plant.urdf ? base_plant.urdf->robot().chain.dof() : kDof;
  // the base plant's own payload and friction, which a draw of one of their fields keeps the rest of
  const Payload base_payload = base_plant.set ? base_plant.set->payload : Payload{};
  const FrictionSpec base_friction = base_plant.set ? FrictionSpec::of(base_plant.set->friction)
                                                    : FrictionSpec::of(base_plant.urdf->robot().friction);
  for (std::size_t i = 0; i < static_cast<std::size_t>(s.count); ++i) {
    ScenarioSpec sc = s.base;
    sc.sample = spec;
    sc.sample_index = i;
    ModelSpec p = base_plant;
    if (s.mass_scale) {
      auto rng = stream(s.seed, i, mass_scale_stream);
      p.mass_scale = draw(*s.mass_scale, rng);
    }
    if (s.payload_mass || s.payload_com) {
      Payload pl = p.payload ? *p.payload : base_payload;
      if (s.payload_mass) {
        auto rng = stream(s.seed, i, payload_mass_stream);
        pl.mass = draw(*s.payload_mass, rng);
      }
      if (s.payload_com) pl.com = draw_components<3>(s.payload_com->each, stream(s.seed, i, payload_com_stream));
      p.payload = pl;
    }
    if (s.armature) p.armature = draw_joints(*s.armature, joints, stream(s.seed, i, armature_stream), at / "armature");
    if (s.viscous_friction || s.coulomb_friction) {
      FrictionSpec f = p.friction ? *p.friction : base_friction;
      if (s.viscous_friction)
        f.viscous = draw_joints(*s.viscous_friction, joints, stream(s.seed, i, viscous_stream), at / "viscous_friction");
      if (s.coulomb_friction)
        f.coulomb = draw_joints(*s.coulomb_friction, joints, stream(s.seed, i, coulomb_stream), at / "coulomb_friction");
      p.friction = f;
    }
    if (s.engines) {
      auto rng = stream(s.seed, i, engine_stream);
      p.engine = (*s.engines)[static_cast<std::size_t>(uniform01(rng) * static_cast<double>(s.engines->size()))];
    }
    sc.plant = p;
    if (s.initial_error)
      sc.initial_error =
          draw_joints(*s.initial_error, joints, stream(s.seed, i, initial_error_stream), at / "initial_error");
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
