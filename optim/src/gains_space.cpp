#include "smctune/gains_space.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"

namespace smctune {
namespace {

using nlohmann::json;

/// A tunable gain inside a Gains value: a per-joint vector or a scalar.
struct GainRef {
  Vec6* vec = nullptr;
  double* scalar = nullptr;
};

GainRef gain_ref(Gains& g, const std::string& name) {
  switch (g.kind) {
    case ControllerKind::ctc:
      if (name == "Kp") return {&g.ctc.kp};
      if (name == "Kd") return {&g.ctc.kd};
      if (name == "Ki") return {&g.ctc.ki};
      break;
    case ControllerKind::smc_erl:
      if (name == "K3") return {&g.smc_erl.k3};
      if (name == "K1") return {&g.smc_erl.k1};
      if (name == "K2") return {&g.smc_erl.k2};
      break;
    case ControllerKind::smc_ierl:
      if (name == "mu1") return {&g.smc_ierl.mu1};
      if (name == "mu2") return {&g.smc_ierl.mu2};
      if (name == "m_over_p") return {nullptr, &g.smc_ierl.r1};
      if (name == "k_over_l") return {nullptr, &g.smc_ierl.r2};
      if (name == "K1") return {&g.smc_ierl.k1};
      if (name == "K2") return {&g.smc_ierl.k2};
      if (name == "Delta") return {nullptr, &g.smc_ierl.delta};
      if (name == "alpha_over_beta") return {nullptr, &g.smc_ierl.alpha_beta};
      if (name == "eps") return {nullptr, &g.smc_ierl.eps};
      break;
  }
  return {};
}

/// "K1[3]" -> ("K1", 3); "K1" -> ("K1", -1).
std::pair<std::string, int> split_name(const std::string& name) {
  const auto open = name.find('[');
  if (open == std::string::npos || name.back() != ']') return {name, -1};
  return {name.substr(0, open), std::stoi(name.substr(open + 1, name.size() - open - 2))};
}

void set_value(Gains& g, const std::string& name, double value) {
  const auto [gain, joint] = split_name(name);
  const GainRef r = gain_ref(g, gain);
  if (r.scalar) *r.scalar = value;
  else if (joint >= 0) (*r.vec)[joint] = value;
  else r.vec->setConstant(value);
}

double get_value(const Gains& g, const std::string& name) {
  Gains copy = g;
  const auto [gain, joint] = split_name(name);
  const GainRef r = gain_ref(copy, gain);
  return r.scalar ? *r.scalar : (*r.vec)[joint >= 0 ? joint : 0];
}

}  // namespace

std::vector<Parameter> default_parameters(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::ctc:
      return {{"Kp", 1, 2000, Scale::log}, {"Kd", 0.5, 200, Scale::log}, {"Ki", 0.01, 100, Scale::log}};
    case ControllerKind::smc_erl:
      return {{"K3", 0.5, 100, Scale::log}, {"K1", 1, 200, Scale::log}, {"K2", 0.1, 50, Scale::log}};
    case ControllerKind::smc_ierl:
      return {{"mu1", 0.1, 50, Scale::log},         {"mu2", 0.1, 50, Scale::log},
              {"m_over_p", 1.05, 3, Scale::linear}, {"k_over_l", 0.2, 0.95, Scale::linear},
              {"K1", 1, 200, Scale::log},           {"K2", 0.1, 50, Scale::log},
              {"Delta", 0.05, 2, Scale::log},       {"alpha_over_beta", 1.05, 6, Scale::linear},
              {"eps", 1e-5, 0.1, Scale::log}};
  }
  return {};
}

GainsSpace::GainsSpace(ControllerKind kind, ParameterSpace space, Gains base,
                       std::vector<std::string> per_joint)
    : space_(std::move(space)), base_(std::move(base)), per_joint_(std::move(per_joint)) {
  base_.kind = kind;
  for (const Parameter& p : space_.parameters()) {
    const auto [gain, joint] = split_name(p.name);
    Gains probe = base_;
    const GainRef r = gain_ref(probe, gain);
    if (!r.vec && !r.scalar)
      throw InputError("space: unknown gain \"" + p.name + "\" for " + to_string(kind));
    if (r.scalar && joint >= 0)
      throw InputError("space: gain \"" + gain + "\" is one number, not per joint");
    if (joint >= kDof) throw InputError("space: joint index out of range in \"" + p.name + "\"");
    // both bounds must give valid gains (the constraints are per gain)
    for (double v : {p.lower, p.upper}) {
      Gains g = base_;
      set_value(g, p.name, v);
      g.validate("space bound of " + p.name);
    }
    // the start must be a point of the space, or the search would silently start elsewhere
    const double start = get_value(base_, p.name);
    if (!(start >= p.lower && start <= p.upper))
      throw InputError("start value of " + p.name + " (" + std::to_string(start) +
                       ") lies outside its bounds [" + std::to_string(p.lower) + ", " +
                       std::to_string(p.upper) + "]");
    if (r.vec && joint < 0 && !(r.vec->array() == (*r.vec)[0]).all())
      throw InputError("start gains differ between joints for " + p.name +
                       ", which is tuned as one value (list it in per_joint)");
  }
}

Gains GainsSpace::apply(const Eigen::VectorXd& x) const {
  Gains g = base_;
  for (int i = 0; i < size(); ++i) set_value(g, space_.parameters()[i].name, x[i]);
  g.validate("tuned gains");
  return g;
}

Eigen::VectorXd GainsSpace::extract(const Gains& gains) const {
  Eigen::VectorXd x(size());
  for (int i = 0; i < size(); ++i) x[i] = get_value(gains, space_.parameters()[i].name);
  return x;
}

GainsSpace default_gains_space(ControllerKind kind, const std::vector<std::string>& per_joint) {
  return gains_space_from_json(json{{"per_joint", per_joint}}, kind, paper_gains(kind), "default space",
                               "space");
}

GainsSpace gains_space_from_json(const json& node, ControllerKind kind, const Gains& base,
                                 const std::string& source, const std::string& prefix) {
  const JsonReader r(node, source, prefix);
  r.allow_keys({"per_joint", "tune", "bounds"});
  const std::vector<Parameter> defaults = default_parameters(kind);
  auto known = [&](const std::string& name, const std::string& field) {
    for (const Parameter& p : defaults)
      if (p.name == name) return p;
    std::string list;
    for (const Parameter& p : defaults) list += (list.empty() ? "" : ", ") + p.name;
    fail(source, field, "unknown gain for " + std::string(to_string(kind)) + " (valid: " + list + ")",
         "\"" + name + "\"");
  };
  auto names = [&](const char* key) {
    std::vector<std::string> out;
    const json& a = r.array(key);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string f = r.field(key) + "[" + std::to_string(i) + "]";
      if (!a[i].is_string()) fail(source, f, "must be a gain name", a[i].dump());
      known(a[i].get<std::string>(), f);
      out.push_back(a[i].get<std::string>());
    }
    return out;
  };
  const std::vector<std::string> per_joint = r.has("per_joint") ? names("per_joint") : std::vector<std::string>{};
  std::vector<std::string> tune;
  if (r.has("tune")) {
    tune = names("tune");
  } else {
    for (const Parameter& p : defaults)
      if (p.name != "eps") tune.push_back(p.name);
  }
  std::vector<Parameter> bounds = defaults;
  if (r.has("bounds")) {
    const JsonReader b = r.object("bounds");
    for (const auto& item : b.node().items()) {
      const Parameter d = known(item.key(), b.field(item.key()));
      const JsonReader one(item.value(), source, b.field(item.key()));
      one.allow_keys({"lower", "upper", "scale"});
      for (Parameter& p : bounds)
        if (p.name == d.name) {
          p.lower = one.get_number("lower", p.lower);
          p.upper = one.get_number("upper", p.upper);
          if (one.has("scale")) p.scale = scale_from_string(one.get_string("scale"), source, one.field("scale"));
        }
    }
  }
  std::vector<Parameter> params;
  for (const Parameter& p : bounds) {
    bool tuned = false, expand = false;
    for (const auto& t : tune) tuned = tuned || t == p.name;
    for (const auto& j : per_joint) expand = expand || j == p.name;
    if (!tuned) continue;
    if (!expand) params.push_back(p);
    else
      for (int i = 0; i < kDof; ++i) params.push_back({p.name + "[" + std::to_string(i) + "]", p.lower, p.upper, p.scale});
  }
  if (params.empty()) fail(source, r.field("tune"), "selects no gain to tune", "[]");
  try {
    return GainsSpace(kind, ParameterSpace(params, source), base, per_joint);
  } catch (const InputError& e) {
    if (std::string(e.what()).rfind(source, 0) == 0) throw;
    throw InputError(source + ": " + prefix + ": " + e.what());
  }
}

json to_json(const GainsSpace& s) {
  // the job-file form, so that a recorded job can be run again
  json tune = json::array(), bounds = json::object();
  for (const Parameter& p : s.space().parameters()) {
    const std::string gain = split_name(p.name).first;
    if (bounds.contains(gain)) continue;  // the other joints of a per-joint gain
    tune.push_back(gain);
    bounds[gain] = {{"lower", p.lower}, {"upper", p.upper}, {"scale", to_string(p.scale)}};
  }
  return {{"per_joint", s.per_joint()}, {"tune", tune}, {"bounds", bounds}};
}

OddRatio nearest_odd_ratio(double r, bool above_one, int max_odd) {
  OddRatio best;
  double best_err = INFINITY;
  for (int n = 1; n <= max_odd; n += 2)
    for (int d = 1; d <= max_odd; d += 2) {
      const double v = static_cast<double>(n) / d;
      if (above_one ? !(v > 1) : !(v < 1)) continue;
      const double err = std::abs(v - r);
      // ties go to the smaller fraction (found first with smaller numerator)
      if (err < best_err - 1e-15) {
        best_err = err;
        best = {n, d};
      }
    }
  return best;
}

}  // namespace smctune
