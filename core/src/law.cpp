#include "smctune/law.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/catalogue.hpp"
#include "smctune/fields.hpp"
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
  for (const GainSpec& g : law.gains) values_.push_back(VecN::Constant(1, g.standard));
}

const char* Gains::name() const { return law_->name; }

int Gains::slot(const std::string& key) const {
  const int i = law_->index(key);
  if (i < 0) throw std::invalid_argument(std::string("Gains: ") + law_->name + " has no gain \"" + key + "\"");
  return i;
}

const VecN& Gains::vec(const std::string& key) const { return values_[static_cast<std::size_t>(slot(key))]; }
double Gains::scalar(const std::string& key) const { return vec(key)[0]; }

VecN Gains::for_joints(const std::string& key, int joints) const {
  const VecN& v = vec(key);
  if (v.size() == 1) return VecN::Constant(joints, v[0]);
  if (v.size() != joints)
    throw std::invalid_argument("Gains: " + key + " has " + std::to_string(v.size()) + " values for an arm of " +
                                std::to_string(joints) + " joints");
  return v;
}

void Gains::set(const std::string& key, const VecN& v) {
  if (v.size() < 1) throw std::invalid_argument("Gains: no value for " + key);
  VecN& to = values_[static_cast<std::size_t>(slot(key))];
  to = v;
  if ((to.array() == to[0]).all()) to.conservativeResize(1);
}
void Gains::set(const std::string& key, double v) { values_[static_cast<std::size_t>(slot(key))] = VecN::Constant(1, v); }

void Gains::normalise() {
  for (VecN& v : values_)
    if (v.size() > 1 && (v.array() == v[0]).all()) v.conservativeResize(1);
}

int Gains::joints() const {
  int n = 1;
  for (const VecN& v : values_) n = std::max(n, static_cast<int>(v.size()));
  return n;
}

void Gains::check_joints(int joints, const Where& at) const {
  for (std::size_t i = 0; i < values_.size(); ++i)
    if (values_[i].size() != 1 && values_[i].size() != joints)
      (at / "gains" / law_->gains[i].key)
          .fail("has " + std::to_string(values_[i].size()) + " values, the arm has " + std::to_string(joints) + " joints",
                format_values(values_[i]));
}

bool Gains::operator==(const Gains& o) const {
  if (law_ != o.law_) return false;
  for (std::size_t i = 0; i < values_.size(); ++i)
    if (values_[i].size() != o.values_[i].size() || values_[i] != o.values_[i]) return false;
  return true;
}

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

/// One gain as a field: a per-joint gain is one number or one per joint (written as one number
/// when all are equal), a one-number gain one number.
template <class V>
struct GainValue {
  V& value;
  bool per_joint;
};
void read_value(const json& v, const Where& at, GainValue<VecN> out) {
  if (out.per_joint) return read_value(v, at, per_joint(out.value));
  double x = 0;
  read_value(v, at, x);
  out.value = VecN::Constant(1, x);
}
json write_value(GainValue<const VecN> g) {
  if (g.value.size() == 1) return g.value[0];
  return std::vector<double>(g.value.data(), g.value.data() + g.value.size());
}

template <class G, class Archive>
void gain_fields(G& g, Archive& a) {
  for (std::size_t i = 0; i < g.law().gains.size(); ++i) {
    const GainSpec& s = g.law().gains[i];
    auto& v = g.at(static_cast<int>(i));
    a(s.key, GainValue<std::remove_reference_t<decltype(v)>>{v, s.per_joint});
  }
}

}  // namespace

void Gains::validate(const Where& at) const {
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const GainSpec& g = law_->gains[i];
    const VecN& v = values_[i];
    if (!g.per_joint && v.size() != 1)
      throw std::logic_error(std::string("Gains: one-number gain ") + g.key + " differs between joints");
    for (int j = 0; j < v.size(); ++j) {
      const Where gain = at / "gains" / g.key;
      if (!in_domain(g.domain, v[j])) (g.per_joint ? gain[static_cast<std::size_t>(j)] : gain).fail(domain_words(g.domain), v[j]);
    }
  }
  if (law_->check) law_->check(*this, at);
}

void read_value(const json& v, const Where& at, Gains& out) {
  FieldReader r(v, at, Presence::optional);
  std::string controller, note;
  r.required("controller", controller);
  r("note", note);
  Gains g(find_law(controller, at / "controller"));
  r.group("gains", [&](FieldReader& k) { gain_fields(g, k); }, true);
  r.finish();
  g.normalise();
  out = std::move(g);
}

json write_value(const Gains& g) {
  FieldWriter k;
  gain_fields(g, k);
  return {{"controller", g.name()}, {"gains", k.take()}};
}

Gains gains_from_json(const json& doc, const Where& at) {
  Gains g;
  read_value(doc, at, g);
  g.validate(at);
  return g;
}

Gains load_gains(const std::string& name_or_path, const Catalogue& c) {
  const Catalogue::Document d = c.document(DataKind::gains, name_or_path);
  if (d.doc.is_object() && d.doc.contains("tuned")) return gains_from_json(d.doc["tuned"], d.at / "tuned");
  return gains_from_json(d.doc, d.at);
}

json to_json(const Gains& g) { return write_value(g); }

Gains paper_gains(const LawDescriptor& law) { return Gains(law); }

Gains paper_gains(const std::string& name) {
  for (const LawDescriptor* l : laws())
    if (name == l->name) return Gains(*l);
  throw std::invalid_argument("paper_gains: no law \"" + name + "\"");
}

std::unique_ptr<Controller> make_controller(const RobotModel& model, const Gains& gains) {
  return gains.law().make(model, gains);
}

std::unique_ptr<ChainController> make_controller(const ChainArmModel& model, const Gains& gains) {
  return gains.law().make_chain(model, gains);
}

double signed_power(double x, double r) { return law_detail::spow(x, r); }

double reaching_sat(double s, double h) {
  return law_detail::sat(s, h);  // eq. (23) with phi = 1/h, so that sat is continuous at |s| = phi
}

}  // namespace smctune
