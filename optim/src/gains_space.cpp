#include "smctune/gains_space.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"

namespace smctune {
namespace {

using nlohmann::json;

/// "K1[3]" -> ("K1", 3); "K1" -> ("K1", -1).
std::pair<std::string, int> split_name(const std::string& name) {
  const auto open = name.find('[');
  if (open == std::string::npos || name.back() != ']') return {name, -1};
  return {name.substr(0, open), std::stoi(name.substr(open + 1, name.size() - open - 2))};
}

void set_value(Gains& g, const std::string& name, double value, int joints) {
  const auto [gain, joint] = split_name(name);
  if (joint < 0) return g.set(gain, value);
  VecN v = g.for_joints(gain, joints);
  v[joint] = value;
  g.set(gain, v);
}

double get_value(const Gains& g, const std::string& name, int joints) {
  const auto [gain, joint] = split_name(name);
  return joint >= 0 ? g.for_joints(gain, joints)[joint] : g.vec(gain)[0];
}

const GainSpec& spec_of(const LawDescriptor& law, const std::string& name) {
  const int i = law.index(split_name(name).first);
  if (i < 0) throw std::invalid_argument("GainsSpace: " + std::string(law.name) + " has no gain \"" + name + "\"");
  return law.gains[static_cast<std::size_t>(i)];
}

}  // namespace

std::vector<Parameter> default_parameters(const LawDescriptor& law, double period, const ArmAuthority* arm) {
  std::vector<Parameter> out;
  for (const GainSpec& g : law.gains) {
    out.push_back({g.key, g.lower, g.upper, g.log_scale ? Scale::log : Scale::linear, g.why_lower, g.why_upper});
    if (g.authority_bound && arm) {
      Parameter& p = out.back();
      p.upper = arm->authority.acceleration;
      p.upper_reason = "min_i tau_max_i / M_ii(q0) = " + format_value(p.upper) + " rad/s^2 (joint " +
                       std::to_string(arm->authority.joint + 1) + " of " + arm->arm +
                       " at its first scenario's start): the switching term alone saturates a joint";
    }
    if (g.period_power > 0 && period != kBoundsPeriod) {
      Parameter& p = out.back();
      p.upper = g.upper * std::pow(kBoundsPeriod / period, g.period_power);
      p.upper_reason += " (stated for 1 ms; here the job's slowest control period, " + format_value(period) +
                        " s, scales it by (1 ms / period)^" + std::to_string(g.period_power) + ")";
    }
  }
  return out;
}

GainsSpace::GainsSpace(ParameterSpace space, Gains base, std::vector<std::string> per_joint, int joints)
    : space_(std::move(space)), base_(std::move(base)), per_joint_(std::move(per_joint)), joints_(joints) {
  base_.check_joints(joints_, Where("GainsSpace", "start"));
  // Programmer errors only: gains_space_from_json checks a file's space first, naming its fields.
  for (const Parameter& p : space_.parameters()) {
    const auto [gain, joint] = split_name(p.name);
    const GainSpec& s = spec_of(law(), p.name);
    if ((!s.per_joint && joint >= 0) || joint >= joints_)
      throw std::invalid_argument("GainsSpace: bad joint index in \"" + p.name + "\"");
    for (double v : {p.lower, p.upper}) {
      Gains g = base_;
      set_value(g, p.name, v, joints_);
      g.validate("GainsSpace bound of " + p.name);
    }
    const double start = get_value(base_, p.name, joints_);
    if (!(start >= p.lower && start <= p.upper))
      throw std::invalid_argument("GainsSpace: start value of " + p.name + " lies outside its bounds");
    if (s.per_joint && joint < 0 && base_.vec(gain).size() > 1)
      throw std::invalid_argument("GainsSpace: start gains of " + p.name + " differ between joints");
  }
}

const GainSpec& GainsSpace::spec(int i) const {
  return spec_of(law(), space_.parameters()[static_cast<std::size_t>(i)].name);
}

Gains GainsSpace::apply(const Eigen::VectorXd& x) const {
  Gains g = base_;
  for (int i = 0; i < size(); ++i) set_value(g, space_.parameters()[static_cast<std::size_t>(i)].name, x[i], joints_);
  g.validate("tuned gains");
  return g;
}

Eigen::VectorXd GainsSpace::extract(const Gains& gains) const {
  Eigen::VectorXd x(size());
  for (int i = 0; i < size(); ++i) x[i] = get_value(gains, space_.parameters()[static_cast<std::size_t>(i)].name, joints_);
  return x;
}

GainsTangent GainsSpace::unit_tangent(const Eigen::VectorXd& u) const {
  GainsTangent dg(law().gains.size(), TangentN::Zero(joints_, size()));
  const Eigen::VectorXd x = space_.from_unit(u);
  for (int i = 0; i < size(); ++i) {
    const Parameter& p = space_.parameters()[static_cast<std::size_t>(i)];
    const auto [gain, joint] = split_name(p.name);
    const double dx = p.scale == Scale::log ? x[i] * std::log(p.upper / p.lower) : p.upper - p.lower;
    TangentN& t = dg[static_cast<std::size_t>(law().index(gain))];
    if (joint < 0) t.col(i).setConstant(dx);
    else t(joint, i) = dx;
  }
  return dg;
}

GainsSpace default_gains_space(const LawDescriptor& law, const std::vector<std::string>& per_joint) {
  return gains_space_from_json(json{{"per_joint", per_joint}}, paper_gains(law), Where("default space", "space"));
}

GainsSpace gains_space_from_json(const json& node, const Gains& base, const Where& at, double period, int joints) {
  SpaceSpec spec;
  read_fields(node, at, spec);
  return resolve_space(spec, base, at, period, joints);
}

namespace {

/// The law's gain called `name`, or an InputError at `field` listing the valid ones.
const GainSpec& known_gain(const LawDescriptor& law, const std::string& name, const Where& field) {
  if (const int i = law.index(name); i >= 0) return law.gains[static_cast<std::size_t>(i)];
  std::string list;
  for (const GainSpec& g : law.gains) list += (list.empty() ? "" : ", ") + std::string(g.key);
  field.fail("unknown gain for " + std::string(law.name) + " (valid: " + list + ")", "\"" + name + "\"");
}

/// A list of gain names: each a gain of the law, each once.
void check_gain_names(const LawDescriptor& law, const std::vector<std::string>& names, const Where& field) {
  for (std::size_t i = 0; i < names.size(); ++i) known_gain(law, names[i], field[i]);
  check_unique(names, field);
}

/// The default bounds with the spec's moved; a bound the job moves loses the default's reason (a
/// recorded job restates the defaults).
std::vector<Parameter> bounds_of(const SpaceSpec& spec, const LawDescriptor& law, const Where& at, double period,
                                 const ArmAuthority* arm) {
  std::vector<Parameter> bounds = default_parameters(law, period, arm);
  for (const auto& [name, given] : spec.bounds) {
    const GainSpec& d = known_gain(law, name, at / "bounds" / name);
    for (Parameter& p : bounds)
      if (p.name == d.key) {
        const double lower = given.lower.value_or(p.lower), upper = given.upper.value_or(p.upper);
        if (lower != p.lower) p.lower_reason = "set by the job";
        if (upper != p.upper) p.upper_reason = "set by the job";
        p.lower = lower;
        p.upper = upper;
        p.scale = given.scale.value_or(p.scale);
      }
  }
  return bounds;
}

/// Every check a file can fail, with the file's own field names: the bounds of every gain the file
/// names (a bound on a gain it does not tune is as wrong as on one it does), the start of every
/// tuned gain.
void check_bounds(const SpaceSpec& spec, const std::vector<Parameter>& bounds, const std::vector<std::string>& tune,
                  const Gains& base, const Where& at, int joints) {
  const std::vector<std::string>& per_joint = spec.per_joint;
  for (const Parameter& p : bounds) {
    const bool tuned = std::find(tune.begin(), tune.end(), p.name) != tune.end();
    if (!tuned && !spec.bounds.count(p.name)) continue;
    const Where f = at / "bounds" / p.name;
    if (!(p.lower < p.upper)) (f / "lower").fail("must be below upper (" + format_value(p.upper) + ")", p.lower);
    if (p.scale == Scale::log && !(p.lower > 0)) (f / "lower").fail("must be > 0 on a log scale", p.lower);
    for (const auto& [which, v] : {std::pair<const char*, double>{"lower", p.lower}, {"upper", p.upper}}) {
      Gains g = base;
      g.set(p.name, v);
      try {
        g.validate(at);
      } catch (const InputError&) {
        (f / which).fail("is not a valid value of " + p.name + " (docs/CONTROL.md)", v);
      }
    }
    if (!tuned) continue;
    const GainSpec& s = known_gain(base.law(), p.name, f);
    const VecN start = s.per_joint ? base.for_joints(p.name, joints) : base.vec(p.name);
    const bool expand = std::find(per_joint.begin(), per_joint.end(), p.name) != per_joint.end();
    const Where start_at(at.file(), "start");
    for (int i = 0; i < start.size(); ++i) {
      const std::string name = s.per_joint ? p.name + "[" + std::to_string(i) + "]" : p.name;
      if (!(start[i] >= p.lower && start[i] <= p.upper))
        start_at.fail("the start value of " + name + " lies outside " + f.path() + " [" + format_value(p.lower) + ", " +
                          format_value(p.upper) + "]",
                      start[i]);
      if (s.per_joint && !expand && start[i] != start[0])
        start_at.fail("the start gains of " + p.name + " differ between joints; list " + p.name + " in " +
                          (at / "per_joint").path() + " to tune it per joint",
                      format_values(start));
    }
  }
}

/// The tuned parameters in the law's order, a gain tuned per joint as one per joint ("K1[0]" ...
/// "K1[5]" on six joints).
std::vector<Parameter> tuned_parameters(const std::vector<Parameter>& bounds, const std::vector<std::string>& tune,
                                        const std::vector<std::string>& per_joint, int joints) {
  std::vector<Parameter> params;
  for (const Parameter& p : bounds) {
    if (std::find(tune.begin(), tune.end(), p.name) == tune.end()) continue;
    if (std::find(per_joint.begin(), per_joint.end(), p.name) == per_joint.end()) {
      params.push_back(p);
      continue;
    }
    for (int i = 0; i < joints; ++i) {
      Parameter q = p;
      q.name = p.name + "[" + std::to_string(i) + "]";
      params.push_back(q);
    }
  }
  return params;
}

}  // namespace

GainsSpace resolve_space(const SpaceSpec& spec, const Gains& base, const Where& at, double period, int joints,
                         const ArmAuthority* arm) {
  const LawDescriptor& law = base.law();
  base.check_joints(joints, Where(at.file(), "start"));
  check_gain_names(law, spec.per_joint, at / "per_joint");
  for (std::size_t i = 0; i < spec.per_joint.size(); ++i)
    if (!known_gain(law, spec.per_joint[i], at).per_joint)
      (at / "per_joint")[i].fail("is one number for all joints and cannot be tuned per joint", "\"" + spec.per_joint[i] + "\"");
  std::vector<std::string> tune;
  if (spec.tune) {
    tune = *spec.tune;
    check_gain_names(law, tune, at / "tune");
  } else {
    for (const GainSpec& g : law.gains)
      if (g.tuned) tune.push_back(g.key);
  }
  const std::vector<Parameter> bounds = bounds_of(spec, law, at, period, arm);
  check_bounds(spec, bounds, tune, base, at, joints);
  const std::vector<Parameter> params = tuned_parameters(bounds, tune, spec.per_joint, joints);
  if (params.empty()) (at / "tune").fail("selects no gain to tune", "[]");
  return GainsSpace(ParameterSpace(params, at), base, spec.per_joint, joints);
}

SpaceSpec space_spec(const GainsSpace& s) {
  SpaceSpec spec;
  spec.per_joint = s.per_joint();
  spec.tune.emplace();
  for (const Parameter& p : s.space().parameters()) {
    const std::string gain = split_name(p.name).first;
    if (spec.bounds.count(gain)) continue;  // the other joints of a per-joint gain
    spec.tune->push_back(gain);
    spec.bounds[gain] = {p.lower, p.upper, p.scale};
  }
  return spec;
}

json to_json(const GainsSpace& s) { return to_json_fields(space_spec(s)); }

std::pair<double, double> domain_interval(GainDomain d) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  switch (d) {
    case GainDomain::above_one: return {1, inf};
    case GainDomain::unit_open: return {0, 1};
    case GainDomain::one_to_two: return {1, 2};
    case GainDomain::positive:
    case GainDomain::non_negative: break;
  }
  return {0, inf};
}

std::vector<OddRatio> odd_ratios(double lo, double hi, int max_odd) {
  std::vector<OddRatio> all;
  for (int n = 1; n <= max_odd; n += 2)
    for (int d = 1; d <= max_odd; d += 2) {
      const OddRatio r{n, d};
      if (r.value() > lo && r.value() < hi) all.push_back(r);
    }
  std::sort(all.begin(), all.end(), [](const OddRatio& a, const OddRatio& b) {
    return a.value() < b.value() || (a.value() == b.value() && a.numerator < b.numerator);
  });
  std::vector<OddRatio> unique;  // 3/3 = 1/1, 9/3 = 3/1: keep the smallest fraction of a value
  for (const OddRatio& r : all)
    if (unique.empty() || r.value() != unique.back().value()) unique.push_back(r);
  return unique;
}

OddRatio nearest_odd_ratio(double r, double lo, double hi, int max_odd) {
  const std::vector<OddRatio> all = odd_ratios(lo, hi, max_odd);
  if (all.empty()) throw std::invalid_argument("nearest_odd_ratio: no ratio of odd integers in the interval");
  OddRatio best = all.front();
  for (const OddRatio& c : all)
    if (std::abs(c.value() - r) < std::abs(best.value() - r) - 1e-15) best = c;
  return best;
}

std::pair<Gains, std::string> snap_odd_ratios(const GainsSpace& space, const Gains& gains, int max_odd) {
  Gains g = gains;
  std::string note;
  for (int i = 0; i < space.size(); ++i) {
    const GainSpec& s = space.spec(i);
    if (!s.odd_ratio) continue;
    const auto [lo, hi] = domain_interval(s.domain);
    const OddRatio r = nearest_odd_ratio(g.scalar(s.key), lo, hi, max_odd);
    g.set(s.key, r.value());
    note += (note.empty() ? "" : ", ") + std::string(s.key) + " = " + std::to_string(r.numerator) + "/" +
            std::to_string(r.denominator);
  }
  return {g, note};
}

std::vector<Eigen::VectorXd> snapped_exponent_candidates(const GainsSpace& space, const Eigen::VectorXd& u,
                                                         int max_odd) {
  std::vector<Eigen::VectorXd> out;
  const ParameterSpace& ps = space.space();
  const Eigen::VectorXd x = ps.from_unit(u);
  // per tuned exponent: the unit coordinates of its nearest odd ratio and the neighbours
  std::vector<std::pair<int, std::vector<double>>> choices;
  for (int i = 0; i < space.size(); ++i) {
    const GainSpec& s = space.spec(i);
    if (!s.odd_ratio) continue;
    const Parameter& p = ps.parameters()[static_cast<std::size_t>(i)];
    const auto [lo, hi] = domain_interval(s.domain);
    const std::vector<OddRatio> ratios = odd_ratios(lo, hi, max_odd);
    const OddRatio near = nearest_odd_ratio(x[i], lo, hi, max_odd);
    std::size_t k = 0;
    while (ratios[k].value() != near.value()) ++k;
    std::vector<double> values;
    for (std::size_t j = k > 0 ? k - 1 : 0; j <= std::min(k + 1, ratios.size() - 1); ++j)
      if (ratios[j].value() >= p.lower && ratios[j].value() <= p.upper)
        values.push_back(std::clamp(ps.to_unit(i, ratios[j].value()), 0.0, 1.0));
    if (!values.empty()) choices.emplace_back(i, values);
  }
  if (choices.empty()) return out;
  std::vector<std::size_t> pick(choices.size(), 0);  // every combination
  while (true) {
    Eigen::VectorXd c = u;
    for (std::size_t j = 0; j < choices.size(); ++j) c[choices[j].first] = choices[j].second[pick[j]];
    out.push_back(c);
    std::size_t j = 0;
    while (j < pick.size() && ++pick[j] == choices[j].second.size()) pick[j++] = 0;
    if (j == pick.size()) break;
  }
  return out;
}

}  // namespace smctune
