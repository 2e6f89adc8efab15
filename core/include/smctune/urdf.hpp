#pragma once
// Serial arms from URDF (issue #20, item 1; docs/URDF.md): urdfdom parses the file; the loader picks
// the chain from a base link to a tip link, merges every link fixed to a chain link into it (one
// rigid body), folds fixed joints' origins into the next joint or the tool frame, and returns a
// validated Chain (chain.hpp) with the per-joint limits and friction that a Chain does not hold.
//
// Every problem with the file is one InputError line "<file>: <joint or link name>: <problem>
// (got <value>)" (a parse failure: "<file>: invalid URDF: <urdfdom's reason>"); urdfdom's own
// console output (console_bridge) is captured, so nothing else reaches stderr.
#include <string>
#include <vector>

#include "smctune/chain.hpp"

namespace smctune {

/// How the loader chooses the chain inside the URDF's tree, and what it demands of it.
/// Defaults: the root link to the one end of the tree's moving joints, the tip as the tool frame.
struct UrdfOptions {
  /// Link whose frame is the chain's base frame (frame 0); it and every link fixed to it are the
  /// immobile base, whose mass is dropped. Empty (default): the URDF's root link.
  std::string base;
  /// A link of the chain's last body: the chain is the path of joints from `base` to it. Empty
  /// (default): the tree below `base` must have one end, i.e. its revolute, continuous and prismatic
  /// joints lie on one path; a tree branching into two paths with moving joints is an error naming
  /// the link where it branches. The tip is then the link the last moving joint moves.
  std::string tip;
  /// Link whose frame is the tool frame (Chain::tool): it must be fixed to the last moving link
  /// (through fixed joints only, on the chain or hanging from it). Empty (default): the tip.
  std::string tool;
  /// Reject continuous joints (revolute joints with no position limits) with one line naming the
  /// joint. Default false: a continuous joint is a revolute joint with limits -inf, +inf.
  bool require_position_limits = false;
  /// Gravity in the base link's frame [m/s^2] (URDF has no gravity); each component in
  /// [-kMaxGravity, kMaxGravity] (checked by Chain::validate).
  Vec3 gravity = Vec3(0, 0, -9.81);
};

/// Per-joint limits of a Chain, from each joint's URDF <limit> element; vectors of the chain's n.
struct ChainLimits {
  /// Position range [rad or m]: <limit lower upper>, lower < upper, within kMaxJointAngle rad
  /// (revolute) or kMaxLength m (prismatic); -inf, +inf for a continuous joint.
  VecN position_min, position_max;
  /// Speed limit |dq| <= velocity [rad/s or m/s]: <limit velocity>, in (0, kMaxJointSpeed]; +inf
  /// when a continuous joint has no <limit> element (URDF requires one on the other types).
  VecN velocity;
  /// Effort limit |tau| <= effort [N m or N]: <limit effort>, in (0, kMaxTorque]; +inf when a
  /// continuous joint has no <limit> element.
  VecN effort;
  /// Throws InputError "<at>: joint <name>.limit.velocity: must be in (0, 1000] (got 0)" (and so on
  /// for each rule above) naming `chain`'s joint; the vectors must have chain.dof() entries.
  void validate(const Chain& chain, const Where& at) const;
};

/// Per-joint friction from each joint's URDF <dynamics damping friction> (default 0, 0), in the
/// sense of JointFriction (model.hpp): the joint feels -(viscous dq + coulomb sign(dq)).
struct ChainFriction {
  VecN viscous;  ///< <dynamics damping> [N m s/rad or N s/m], in [0, kMaxViscous]
  VecN coulomb;  ///< <dynamics friction> [N m or N], in [0, kMaxTorque]
  /// v0 of coulomb tanh(dq / v0) on our engine [rad/s or m/s], in (0, kMaxJointSpeed] (URDF has
  /// none: JointFriction's default; an experiment's plant.friction may set it).
  double coulomb_velocity = JointFriction{}.coulomb_velocity;
  /// Throws InputError "<at>: joint <name>.dynamics.damping: must be in [0, 1e4] (got -1)".
  void validate(const Chain& chain, const Where& at) const;
};

/// A serial arm read from a URDF: the chain, its limits and friction, and what was chosen.
struct UrdfRobot {
  std::string name;  ///< the URDF's <robot name>
  /// The kinematics and dynamics (validated; Chain::name is the file, so ChainModel's messages name
  /// it too). Joint and link names are the URDF's; link k is the link the k-th moving joint moves,
  /// its inertial the combined rigid body of that link and every link fixed to it.
  Chain chain;
  ChainLimits limits;       ///< per joint, chain.dof() entries
  ChainFriction friction;   ///< per joint, chain.dof() entries
  std::string base, tip, tool;  ///< the links chosen (options, or the defaults they stand for)
  /// The URDF's links whose mass is not in the chain, sorted by name: the base and the links fixed
  /// to it (immobile), links above the base, and links beyond a moving joint off the base-tip path.
  std::vector<std::string> left_out;
};

/// Fixes `payload` (a point mass at payload.com in the tool frame, Chain::tool) to the chain's last
/// link: its inertial becomes the one rigid body of both (combined mass, CoM, and the inertia about
/// the new CoM in the link's inertial axes). A zero mass changes nothing.
void add_payload(Chain& chain, const Payload& payload);

/// Reads the URDF file `path` (read_text_file: a missing file, a folder or a device is an
/// InputError naming it) and loads it with parse_urdf(text, path, options).
UrdfRobot load_urdf(const std::string& path, const UrdfOptions& options = {});

/// Loads the URDF document `xml`; `at.file()` names it in messages (and becomes Chain::name).
/// Fails with one InputError line on: XML nested deeper than kMaxUrdfDepth, text urdfdom rejects
/// (its first error as the reason), an unknown base, tip or tool link, a tip not below the base, a
/// tree branching into two moving paths with no tip given, a floating, planar or mimic joint on the
/// chain, a zero axis, a continuous joint when options.require_position_limits, a moving link whose
/// rigid body has no <inertial>, a tool link not fixed to the last moving link, any limit or
/// friction outside ChainLimits' and ChainFriction's ranges, and any rule of Chain::validate (each
/// link's own inertial is checked before bodies are combined, so a bad tensor names its link).
UrdfRobot parse_urdf(const std::string& xml, const Where& at, const UrdfOptions& options = {});

/// Deepest XML element nesting parse_urdf accepts. URDF needs 4 levels (robot, link, inertial,
/// inertia); urdfdom's TinyXML 2.6.2 parses recursively and overflowed the stack at 50,000 levels.
inline constexpr int kMaxUrdfDepth = 100;

}  // namespace smctune
