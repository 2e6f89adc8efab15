#pragma once
// MJCF of a generic serial arm (issue #20: MuJoCo loads the same arm with torque motors, never the
// position servos that Menagerie's arms ship; docs/CHAIN.md "MJCF of a chain"). Plain text: nothing
// here calls MuJoCo. The written model's bodies, joints, inertias and tool site are those of the
// chain kernels (chain.hpp), so MuJoCo 2.2.2 and the kernels agree on M, C dq + G and forward
// dynamics to round-off (tests/test_mjcf_chain.cpp).
#include <string>

#include "smctune/plant.hpp"
#include "smctune/urdf.hpp"

namespace smctune {

/// MJCF text of `robot` for MuJoCo 2.2.2 (Chain conventions: docs/CHAIN.md):
/// - one body per chain link, nested base to tip, at its joint's origin (pos, quat), named after
///   the link; a hinge (revolute) or slide (prismatic) joint through the body origin about the
///   joint's axis, named after the joint, with ChainJoint::armature as armature, the viscous and
///   Coulomb friction of UrdfRobot::friction as damping and frictionloss, and the position limits
///   recorded as range but not enforced (limited="false"; no range for a continuous joint);
/// - each link's inertial as <inertial pos quat mass diaginertia> in principal axes computed here
///   (Eigen's SelfAdjointEigenSolver, right-handed), so that MuJoCo diagonalises nothing;
/// - the chain's gravity; visual capsules only (contype = conaffinity = 0, density 0);
/// - a site "tool" at Chain::tool in the last body;
/// - one torque `motor` per joint, "motor1".."motorN" in chain order, gear 1, ctrlrange =
///   +-limits.effort (unlimited for an infinite effort); with options.actuator_time_constant > 0 a
///   first-order filter actuator (`general`, dyntype "filter", dynprm T_a) instead. No servo.
/// `options` sets <option timestep integrator> (checked as validate_mujoco_options checks them, by
/// the caller). Numbers with 17 significant digits, names XML-escaped (a control character becomes
/// '_'); an empty joint or link name is written "joint<k>" or "link<k>" (1-based).
/// Throws InputError, as Chain::validate, ChainLimits::validate and ChainFriction::validate do,
/// naming the chain's file and the joint or link, when `robot` breaks one of their rules.
std::string chain_to_mjcf(const UrdfRobot& robot, const MujocoOptions& options = {});

}  // namespace smctune
