#pragma once
// Control laws as data: each law is one descriptor (its gains: key, per joint or not, the values
// it accepts, the paper's or a documented default, default tuning bounds with their reasons, a
// one-line meaning with units) plus the function that builds its controller. Parsing, printing,
// validation, gain spaces and defaults all come from the descriptor; nothing else switches on the
// law. Adding a law is one source file in core/src/laws/, a line in laws(), its tests and gains file.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/types.hpp"
#include "smctune/where.hpp"

namespace smctune {

template <class Arm>
class BasicController;
struct UrArm;
struct ChainArm;
class RobotModel;
class ChainArmModel;
class Gains;
using Controller = BasicController<UrArm>;        ///< a law on a UR parameter set (control.hpp)
using ChainController = BasicController<ChainArm>;  ///< a law on a URDF arm (control.hpp)

/// The values a gain accepts (checked by Gains::validate and named in its messages).
enum class GainDomain {
  positive,      ///< > 0
  non_negative,  ///< >= 0
  above_one,     ///< > 1 (an exponent of a term stronger than linear)
  unit_open,     ///< in (0, 1) (an exponent of a term weaker than linear)
  one_to_two,    ///< in (1, 2) (NFTSMC's derivative exponent)
};

/// A gain's description, built by name (gain_spec(...).joint_wise().log_bounds(...)...).
struct GainSpec {
  const char* key = "";       ///< the gains-file key, e.g. "K1"
  bool per_joint = false;     ///< a value per joint (one number or six in a file), or one number
  double standard = 0;        ///< the default: the paper's value, or a documented choice
  GainDomain domain = GainDomain::positive;
  const char* meaning = "";   ///< one line, with units
  // default tuning space
  bool tuned = false;         ///< tuned by default
  double lower = 0, upper = 0;  ///< default bounds, inside the domain
  bool log_scale = false;
  const char* why_lower = "";
  const char* why_upper = "";
  /// An exponent conventionally a ratio of odd integers (m/p, k/l, p/q): results also give the
  /// nearest such ratio, and the polish stage tries the neighbouring ones.
  bool odd_ratio = false;
  /// The upper bound's reason is the control period (K dt = 1, omega_n = 1/dt): it is stated for
  /// kBoundsPeriod and scales as (kBoundsPeriod / period)^period_power for another period; 0: none.
  int period_power = 0;
  /// The upper bound's reason is the arm's authority, the switching acceleration at which the term
  /// alone saturates a joint (min_i tau_max_i / M_ii(q0)): a UR5 fact for the stated bound, derived
  /// from the arm itself for a URDF arm's job (ArmAuthority, gains_space.hpp).
  bool authority_bound = false;

  GainSpec joint_wise() const { return with([](GainSpec& g) { g.per_joint = true; }); }
  GainSpec tuned_by_default() const { return with([](GainSpec& g) { g.tuned = true; }); }
  GainSpec odd() const { return with([](GainSpec& g) { g.odd_ratio = true; }); }
  GainSpec scales_with_period(int power) const { return with([=](GainSpec& g) { g.period_power = power; }); }
  GainSpec bounded_by_authority() const { return with([](GainSpec& g) { g.authority_bound = true; }); }
  /// Default bounds on a linear or a log scale, with the reason for each.
  GainSpec linear_bounds(double lo, double hi, const char* why_lo, const char* why_hi) const { return bounds(lo, hi, false, why_lo, why_hi); }
  GainSpec log_bounds(double lo, double hi, const char* why_lo, const char* why_hi) const { return bounds(lo, hi, true, why_lo, why_hi); }

 private:
  template <class F>
  GainSpec with(F f) const {
    GainSpec g = *this;
    f(g);
    return g;
  }
  GainSpec bounds(double lo, double hi, bool log, const char* why_lo, const char* why_hi) const {
    return with([=](GainSpec& g) {
      g.lower = lo;
      g.upper = hi;
      g.log_scale = log;
      g.why_lower = why_lo;
      g.why_upper = why_hi;
    });
  }
};
/// A gain with its key, default, domain and meaning; the rest by name.
inline GainSpec gain_spec(const char* key, double standard, GainDomain domain, const char* meaning) {
  GainSpec g;
  g.key = key;
  g.standard = standard;
  g.domain = domain;
  g.meaning = meaning;
  return g;
}
/// The control period the default bounds and their reasons are stated for [s].
inline constexpr double kBoundsPeriod = 1e-3;

struct LawDescriptor {
  const char* name;    ///< "smc-ierl": file key, CLI value, result field
  const char* title;   ///< "SMC-IERL": tables and figures
  const char* colour;  ///< figures, "#rrggbb"
  const char* source;  ///< where the law and its defaults come from (docs/CONTROL.md has more)
  std::vector<GainSpec> gains;
  /// Constraints between gains, after each gain's own domain (may be null). Throws InputError.
  void (*check)(const Gains& gains, const Where& at);
  /// The controller, bound to the controller's own model (which must outlive it): on a UR set, and
  /// on a URDF arm (the same law, instantiated for n joints).
  std::unique_ptr<Controller> (*make)(const RobotModel& model, const Gains& gains);
  std::unique_ptr<ChainController> (*make_chain)(const ChainArmModel& model, const Gains& gains);
  int index(const std::string& key) const;  ///< -1 if the law has no such gain
};

/// Every law, in a fixed order (tables, figures, compare): ctc, smc-erl, smc-ierl, stsmc, nftsmc.
const std::vector<const LawDescriptor*>& laws();
/// The law called `name`; an InputError "<source>: <field>: unknown controller (valid: ...)" else.
const LawDescriptor& find_law(const std::string& name, const Where& at);

/// The gain values of one law, independent of the arm. A gain's values are one number (a
/// one-number gain, or a per-joint gain equal on every joint) or, for a per-joint gain, one per
/// joint of an arm (2 to kMaxJoints values). Values equal on every joint are always stored as one
/// number, so two Gains that act alike compare equal.
class Gains {
 public:
  Gains();  ///< SMC-IERL's defaults (the paper's)
  explicit Gains(const LawDescriptor& law);  ///< the law's defaults
  const LawDescriptor& law() const { return *law_; }
  const char* name() const;  ///< the law's name

  /// By key: the stored values (one, or one per joint); a key the law does not have is a
  /// programming error (std::invalid_argument).
  const VecN& vec(const std::string& key) const;
  double scalar(const std::string& key) const;  ///< the first value
  /// A gain's values on an arm of `joints` joints: the one value repeated, or the per-joint ones
  /// (std::invalid_argument if they are another count: check_joints says so first, as an InputError).
  VecN for_joints(const std::string& key, int joints) const;
  void set(const std::string& key, const VecN& v);  ///< one value, or one per joint of an arm
  void set(const std::string& key, double v);
  /// The joints the per-joint values are given for: 1 if every gain is one number.
  int joints() const;
  /// Every gain fits an arm of `joints` joints (one value or `joints`): InputError naming
  /// "<at>.gains.<key>" and its count otherwise.
  void check_joints(int joints, const Where& at) const;

  /// Each gain in its domain, finite, and the law's own cross-checks; InputError naming
  /// "<at>.gains.<key>[<joint>]" and the value.
  void validate(const Where& at) const;
  bool operator==(const Gains& o) const;

  /// The stored values of the i-th gain of law().gains (reading and writing files).
  const VecN& at(int i) const { return values_[static_cast<std::size_t>(i)]; }
  VecN& at(int i) { return values_[static_cast<std::size_t>(i)]; }
  void normalise();  ///< values equal on every joint as one number (after writing through at())

 private:
  int slot(const std::string& key) const;
  const LawDescriptor* law_;
  std::vector<VecN> values_;
};

/// {"controller": "<law>", "gains": {...}, "note"?}; per-joint gains may be one number or one per joint,
/// missing gains take the law's defaults; unknown keys are errors. A field of that shape (fields.hpp)
/// reads and writes through these (types only); gains_from_json also validates.
void read_value(const nlohmann::json& v, const Where& at, Gains& out);
nlohmann::json write_value(const Gains& gains);
Gains gains_from_json(const nlohmann::json& doc, const Where& at);
/// Shipped gains (data/gains/NAME.json) or a gains file, or the "tuned" gains of a result (a tuned
/// result or a picked point), from catalogue `c`, validated.
Gains load_gains(const std::string& name_or_path, const Catalogue& c = shipped_catalogue());
nlohmann::json to_json(const Gains& gains);
/// The defaults of a law (data/gains/<law>.json holds the same numbers).
Gains paper_gains(const LawDescriptor& law);
Gains paper_gains(const std::string& name);  ///< by name (a programming error if unknown)

/// The controller of `gains`' law on `model` (which must outlive it); the gains must fit the arm
/// (Gains::check_joints).
std::unique_ptr<Controller> make_controller(const RobotModel& model, const Gains& gains);
std::unique_ptr<ChainController> make_controller(const ChainArmModel& model, const Gains& gains);

/// The descriptors of the laws (defined in core/src/laws/*.cpp; reach them through laws()).
const LawDescriptor& ctc_law();
const LawDescriptor& smc_erl_law();
const LawDescriptor& smc_ierl_law();
const LawDescriptor& stsmc_law();
const LawDescriptor& nftsmc_law();

}  // namespace smctune
