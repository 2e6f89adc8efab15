#pragma once
// Named, bounded tuning parameters and their map to the unit box the optimisers search.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "smctune/names.hpp"
#include "smctune/where.hpp"

namespace smctune {

enum class Scale { linear, log };
inline constexpr EnumName<Scale> kScales[] = {{Scale::linear, "linear"}, {Scale::log, "log"}};
constexpr const auto& enum_names(Scale) { return kScales; }
inline const char* to_string(Scale scale) { return enum_name(scale); }

struct Parameter {
  std::string name;
  double lower = 0, upper = 1;  ///< physical bounds, lower < upper (and lower > 0 on a log scale)
  Scale scale = Scale::linear;
  /// Why each bound is where it is (the physical or numerical limit), reported when a tuned value
  /// ends on it; "set by the job" for bounds a job file chose.
  std::string lower_reason, upper_reason;
};

/// An ordered set of parameters. The optimisers work in unit coordinates u in [0,1]^n: u = 0 at the
/// lower bound, 1 at the upper, linear in x or in log x according to the scale.
class ParameterSpace {
 public:
  ParameterSpace() = default;
  explicit ParameterSpace(std::vector<Parameter> parameters, const Where& at = "space");

  int size() const { return static_cast<int>(params_.size()); }
  const std::vector<Parameter>& parameters() const { return params_; }
  int index_of(const std::string& name) const;  ///< -1 if absent

  Eigen::VectorXd to_unit(const Eigen::VectorXd& x) const;
  double to_unit(int i, double x) const;  ///< one coordinate
  Eigen::VectorXd from_unit(const Eigen::VectorXd& u) const;

 private:
  std::vector<Parameter> params_;
};

}  // namespace smctune
