#include "smctune/arm.hpp"

#include <cmath>

namespace smctune {

ChainArmModel::ChainArmModel(UrdfRobot robot) : robot_(std::move(robot)), chain_(robot_.chain) {
  const Where at(robot_.name.empty() ? "arm" : robot_.name);
  robot_.limits.validate(robot_.chain, at);
  robot_.friction.validate(robot_.chain, at);
  friction_ = (robot_.friction.viscous.array() != 0).any() || (robot_.friction.coulomb.array() != 0).any();
}

VecN ChainArmModel::friction_torque(const VecN& dq) const {
  const double v0 = robot_.friction.coulomb_velocity;
  VecN f(dof());
  for (int i = 0; i < dof(); ++i)
    f[i] = robot_.friction.viscous[i] * dq[i] + robot_.friction.coulomb[i] * std::tanh(dq[i] / v0);
  return f;
}

VecN ChainArmModel::friction_slope(const VecN& dq) const {
  const double v0 = robot_.friction.coulomb_velocity;
  VecN f(dof());
  for (int i = 0; i < dof(); ++i) {
    const double t = std::tanh(dq[i] / v0);
    f[i] = robot_.friction.viscous[i] + robot_.friction.coulomb[i] * (1 - t * t) / v0;
  }
  return f;
}

Authority switching_authority(const ChainArmModel& model, const VecN& q) {
  ChainWorkspace ws;
  const MatN M = mass_matrix(model.chain(), ws, q);
  Authority a{model.torque_limit()[0] / M(0, 0), 0};
  for (int i = 1; i < model.dof(); ++i)
    if (model.torque_limit()[i] / M(i, i) < a.acceleration) a = {model.torque_limit()[i] / M(i, i), i};
  return a;
}

}  // namespace smctune
