#include "smctune/space.hpp"

#include <cmath>
#include <set>

#include "smctune/json_io.hpp"

namespace smctune {

ParameterSpace::ParameterSpace(std::vector<Parameter> parameters, const Where& at) : params_(std::move(parameters)) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const Parameter& p = params_[i];
    const Where f = (at / "parameters")[i];
    if (p.name.empty()) (f / "name").fail("must not be empty", "\"\"");
    if (!seen.insert(p.name).second) (f / "name").fail("is repeated", "\"" + p.name + "\"");
    if (!std::isfinite(p.lower)) (f / "lower").fail("must be finite", p.lower);
    if (!std::isfinite(p.upper)) (f / "upper").fail("must be finite", p.upper);
    if (!(p.lower < p.upper)) (f / "lower").fail("must be below upper (" + std::to_string(p.upper) + ")", p.lower);
    if (p.scale == Scale::log && !(p.lower > 0)) (f / "lower").fail("must be > 0 on a log scale", p.lower);
  }
}

int ParameterSpace::index_of(const std::string& name) const {
  for (std::size_t i = 0; i < params_.size(); ++i)
    if (params_[i].name == name) return static_cast<int>(i);
  return -1;
}

double ParameterSpace::to_unit(int i, double x) const {
  const Parameter& p = params_[static_cast<std::size_t>(i)];
  return p.scale == Scale::log ? std::log(x / p.lower) / std::log(p.upper / p.lower)
                               : (x - p.lower) / (p.upper - p.lower);
}

Eigen::VectorXd ParameterSpace::to_unit(const Eigen::VectorXd& x) const {
  Eigen::VectorXd u(size());
  for (int i = 0; i < size(); ++i) u[i] = to_unit(i, x[i]);
  return u;
}

Eigen::VectorXd ParameterSpace::from_unit(const Eigen::VectorXd& u) const {
  Eigen::VectorXd x(size());
  for (int i = 0; i < size(); ++i) {
    const Parameter& p = params_[i];
    x[i] = p.scale == Scale::log ? p.lower * std::pow(p.upper / p.lower, u[i])
                                 : p.lower + u[i] * (p.upper - p.lower);
  }
  return x;
}

}  // namespace smctune
