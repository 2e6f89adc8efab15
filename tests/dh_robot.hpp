#pragma once
// A DH parameter set as a URDF arm would give it (tests that run a UR set through the generic
// chain kernels: test_arm_loop, test_mjcf_chain): chain_from_dh, with the set's limits and
// friction beside the chain (a Chain holds neither), base "base", tip and tool the last link.
#include "smctune/chain.hpp"
#include "smctune/urdf.hpp"

namespace smctune {

inline UrdfRobot dh_robot(const RobotParams& p) {
  UrdfRobot r;
  r.name = p.name;
  r.chain = chain_from_dh(p);
  r.limits.position_min = p.position_min;
  r.limits.position_max = p.position_max;
  r.limits.velocity = p.velocity_limit;
  r.limits.effort = p.torque_limit;
  r.friction.viscous = p.friction.viscous;
  r.friction.coulomb = p.friction.coulomb;
  r.base = "base";
  r.tip = r.tool = r.chain.joints.back().link;
  return r;
}

}  // namespace smctune
