#include "smctune/law.hpp"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "smctune/control.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"
#include "laws/model_based.hpp"

namespace smctune {

using nlohmann::json;

const std::vector<const LawDescriptor*>& laws() {
  static const std::vector<const LawDescriptor*> all = {&ctc_law(), &smc_erl_law(), &smc_ierl_law(),
                                                        &stsmc_law(), &nftsmc_law()};
  return all;
}

const LawDescriptor& find_law(const std::string& name, const Where& at) {
  std::string valid;
  for (const LawDescriptor* l : laws()) {
    if (name == l->name) return *l;
    valid += (valid.empty() ? "" : ", ") + std::string(l->name);
  }
  at.fail("unknown controller (valid: " + valid + ")", "\"" + name + "\"");
}

int LawDescriptor::index(const std::string& key) const {
  for (std::size_t i = 0; i < gains.size(); ++i)
    if (key == gains[i].key) return static_cast<int>(i);
  return -1;
}

Gains::Gains() : Gains(smc_ierl_law()) {}

Gains::Gains(const LawDescriptor& law) : law_(&law) {
  for (const GainSpec& g : law.gains) values_.push_back(Vec6::Constant(g.standard));
}

const char* Gains::name() const { return law_->name; }

int Gains::slot(const std::string& key) const {
  const int i = law_->index(key);
  if (i < 0) throw std::invalid_argument(std::string("Gains: ") + law_->name + " has no gain \"" + key + "\"");
  return i;
}

const Vec6& Gains::vec(const std::string& key) const { return values_[static_cast<std::size_t>(slot(key))]; }
double Gains::scalar(const std::string& key) const { return vec(key)[0]; }
void Gains::set(const std::string& key, const Vec6& v) { values_[static_cast<std::size_t>(slot(key))] = v; }
void Gains::set(const std::string& key, double v) { values_[static_cast<std::size_t>(slot(key))].setConstant(v); }

namespace {

const char* domain_words(GainDomain d) {
  switch (d) {
    case GainDomain::positive: return "must be > 0";
    case GainDomain::non_negative: return "must be >= 0";
    case GainDomain::above_one: return "must be > 1";
    case GainDomain::unit_open: return "must be in (0, 1)";
    case GainDomain::one_to_two: return "must be in (1, 2)";
  }
  return "?";
}

bool in_domain(GainDomain d, double v) {
  if (!std::isfinite(v)) return false;
  switch (d) {
    case GainDomain::positive: return v > 0;
    case GainDomain::non_negative: return v >= 0;
    case GainDomain::above_one: return v > 1;
    case GainDomain::unit_open: return v > 0 && v < 1;
    case GainDomain::one_to_two: return v > 1 && v < 2;
  }
  return false;
}

json joint_json(const Vec6& v) {
  if ((v.array() == v[0]).all()) return v[0];
  return std::vector<double>(v.data(), v.data() + kDof);
}

}  // namespace

void Gains::validate(const std::string& source) const {
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const GainSpec& g = law_->gains[i];
    const Vec6& v = values_[i];
    if (!g.per_joint && !(v.array() == v[0]).all())
      throw std::logic_error(std::string("Gains: one-number gain ") + g.key + " differs between joints");
    for (int j = 0; j < (g.per_joint ? kDof : 1); ++j)
      if (!in_domain(g.domain, v[j]))
        fail(source, std::string("gains.") + g.key + (g.per_joint ? "[" + std::to_string(j) + "]" : ""),
             domain_words(g.domain), v[j]);
  }
  if (law_->check) law_->check(*this, source);
}

Gains gains_from_json(const json& doc, const std::string& source) {
  const JsonReader r(doc, source);
  r.allow_keys({"controller", "gains", "note"});
  const LawDescriptor& law = find_law(r.get_string("controller"), r.where("controller"));
  Gains g(law);
  const JsonReader k = r.object("gains");
  for (const auto& item : k.node().items())
    if (law.index(item.key()) < 0) {
      std::string list;
      for (const GainSpec& s : law.gains) list += (list.empty() ? "" : ", ") + std::string(s.key);
      fail(source, k.field(item.key()), "unknown key (allowed: " + list + ")", format_json(item.value()));
    }
  for (const GainSpec& s : law.gains) {
    if (!k.has(s.key)) continue;
    if (s.per_joint) g.set(s.key, k.get_joint_values(s.key, g.vec(s.key)));
    else g.set(s.key, k.get_number(s.key));
  }
  g.validate(source);
  return g;
}

json to_json(const Gains& g) {
  json k = json::object();
  for (std::size_t i = 0; i < g.law().gains.size(); ++i) {
    const GainSpec& s = g.law().gains[i];
    k[s.key] = s.per_joint ? joint_json(g.at(static_cast<int>(i))) : json(g.at(static_cast<int>(i))[0]);
  }
  return {{"controller", g.name()}, {"gains", k}};
}

Gains paper_gains(const LawDescriptor& law) { return Gains(law); }

Gains paper_gains(const std::string& name) {
  for (const LawDescriptor* l : laws())
    if (name == l->name) return Gains(*l);
  throw std::invalid_argument("paper_gains: no law \"" + name + "\"");
}

std::unique_ptr<Controller> make_controller(const RobotModel& model, const Gains& gains) {
  return gains.law().make(model, gains);
}

double signed_power(double x, double r) { return law_detail::sign(x) * std::pow(std::abs(x), r); }

double reaching_sat(double s, double h) {
  // eq. (23) with phi = 1/h, so that sat is continuous at |s| = phi
  return std::abs(s) * h >= 1.0 ? law_detail::sign(s) : h * s;
}

}  // namespace smctune
