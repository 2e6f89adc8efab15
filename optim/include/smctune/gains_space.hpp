#pragma once
// Which gains of a controller are tuned, within which bounds: a ParameterSpace bound to a Gains
// value that supplies everything not tuned. Names, bounds and their reasons come from the law's
// descriptor (law.hpp).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "smctune/arm.hpp"
#include "smctune/control.hpp"
#include "smctune/law.hpp"
#include "smctune/space.hpp"

namespace smctune {

class Where;

/// Parameter names are the gains-file keys ("mu1", "K1", "m_over_p", ...); a gain tuned per joint
/// appears as one parameter per joint of the arm, "K1[0]" ... "K1[5]" on six joints.
class GainsSpace {
 public:
  GainsSpace() = default;
  /// `joints`: the arm's (the base gains must fit it: Gains::check_joints).
  GainsSpace(ParameterSpace space, Gains base, std::vector<std::string> per_joint, int joints = kDof);

  const LawDescriptor& law() const { return base_.law(); }
  const ParameterSpace& space() const { return space_; }
  const Gains& base() const { return base_; }
  const std::vector<std::string>& per_joint() const { return per_joint_; }
  int joints() const { return joints_; }
  int size() const { return space_.size(); }
  /// The law's description of parameter i (its gain, per joint or not).
  const GainSpec& spec(int i) const;

  /// Physical parameter vector -> gains (validated; throws InputError naming the parameter).
  Gains apply(const Eigen::VectorXd& x) const;
  /// Gains -> physical parameter vector (the inverse of apply on the tuned entries).
  Eigen::VectorXd extract(const Gains& gains) const;
  /// The tangent of apply(from_unit(u)) (control.hpp): per gain of the law, joints x size(), the
  /// derivative of its value on each joint with respect to each unit coordinate u_i (dx_i/du_i by
  /// the parameter's scale; a gain shared by the joints moves on all of them).
  GainsTangent unit_tangent(const Eigen::VectorXd& u) const;

 private:
  ParameterSpace space_;
  Gains base_;
  std::vector<std::string> per_joint_;
  int joints_ = kDof;
};

/// A job's arm when it is a URDF arm: the upper bounds the law states for the UR5's authority
/// (GainSpec::authority_bound: 200 rad/s^2, the UR5's joint 2 saturating at 180) follow the arm's
/// own, computed at its first scenario's start (switching_authority, arm.hpp).
struct ArmAuthority {
  std::string arm;  ///< the arm's name (reasons)
  Authority authority;
};

/// The law's gains in descriptor order with their default bounds, scales and reasons, for a loop
/// whose control period is `period` [s] (the slowest of a job's scenarios): upper bounds whose
/// reason is the period (GainSpec::period_power) follow it, and with `arm` those whose reason is
/// the arm's authority follow the arm's.
std::vector<Parameter> default_parameters(const LawDescriptor& law, double period = kBoundsPeriod,
                                          const ArmAuthority* arm = nullptr);
/// Default space: every gain the descriptor tunes by default, shared by all joints unless listed in
/// `per_joint`; base gains are the law's defaults.
GainsSpace default_gains_space(const LawDescriptor& law, const std::vector<std::string>& per_joint = {});

/// A job file's space as written: {"per_joint": ["K1", "K2"], "tune": ["mu1", ...] (default: the
/// descriptor's), "bounds": {"mu1": {"lower": 0.1, "upper": 50, "scale": "log"}, ...}} (each key
/// optional). resolve_space checks it against a law and its start gains.
struct SpaceSpec {
  struct Bound {
    std::optional<double> lower, upper;  ///< unset: the default's
    std::optional<Scale> scale;
    static constexpr bool kHasFields = true;
    template <class Self, class Archive>
    static void fields(Self& s, Archive& a) {
      a("lower", s.lower);
      a("upper", s.upper);
      a("scale", s.scale);
    }
  };
  std::vector<std::string> per_joint;
  std::optional<std::vector<std::string>> tune;
  std::map<std::string, Bound> bounds;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("per_joint", s.per_joint);
    a("tune", s.tune);
    a("bounds", s.bounds);
  }
};
/// The space `spec` names for `base`'s law, the gains not tuned and the start taken from `base`, at
/// a control period of `period` (default_parameters). Every check names its field below `at`.
/// `joints`: the arm's (the scenarios' joint count); `arm`: a URDF arm's authority (default_parameters).
GainsSpace resolve_space(const SpaceSpec& spec, const Gains& base, const Where& at, double period = kBoundsPeriod,
                         int joints = kDof, const ArmAuthority* arm = nullptr);
/// read_fields then resolve_space.
GainsSpace gains_space_from_json(const nlohmann::json& node, const Gains& base, const Where& at,
                                 double period = kBoundsPeriod, int joints = kDof);
/// The spec of a space, in full: every tuned gain, its bounds and scale (a recorded job).
SpaceSpec space_spec(const GainsSpace& space);
nlohmann::json to_json(const GainsSpace& space);  ///< to_json_fields(space_spec(space))

/// A ratio of odd integers n/d.
struct OddRatio {
  int numerator = 1, denominator = 1;
  double value() const { return static_cast<double>(numerator) / denominator; }
};
/// Every ratio n/d of odd integers (1 <= n, d <= max_odd) in the open interval (lo, hi), ascending,
/// each value once (its smallest fraction).
std::vector<OddRatio> odd_ratios(double lo, double hi, int max_odd);
/// The nearest of them to r (ties: the smaller value); the interval must hold one.
OddRatio nearest_odd_ratio(double r, double lo, double hi, int max_odd = 15);
/// The open interval of a gain domain: (1, inf), (0, 1), (1, 2), (0, inf), [0, inf).
std::pair<double, double> domain_interval(GainDomain d);

/// The tuned gains of `gains` that the law writes as ratios of odd integers, each set to its nearest
/// one (within the gain's domain): the gains and a note ("m_over_p = 9/7, k_over_l = 11/13"), or no
/// note when `space` tunes none of them.
std::pair<Gains, std::string> snap_odd_ratios(const GainsSpace& space, const Gains& gains, int max_odd);

/// The polish stage's candidates for a point u of `space` (unit coordinates): the tuned odd-ratio
/// exponents set to their nearest ratio of odd integers (at most max_odd) and to its neighbours on
/// either side, every combination inside the bounds, the other coordinates unchanged. Empty when
/// no such exponent is tuned.
std::vector<Eigen::VectorXd> snapped_exponent_candidates(const GainsSpace& space, const Eigen::VectorXd& u,
                                                         int max_odd);

}  // namespace smctune
