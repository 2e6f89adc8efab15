// The MJCF writer of a generic serial arm (docs/CHAIN.md "MJCF of a chain"). Plain text: nothing
// here calls MuJoCo.
#include "smctune/mjcf_chain.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "mjcf_text.hpp"

namespace smctune {
namespace {

using mjcf_text::num;
using mjcf_text::nums;
using mjcf_text::xml_escaped;

std::string pos_quat(const Pose& T) {
  const Vec3 p = T.translation();
  const Eigen::Quaterniond q(Mat3(T.linear()));  // linear(), not rotation(): no polar decomposition
  return "pos=\"" + nums({p[0], p[1], p[2]}) + "\" quat=\"" + nums({q.w(), q.x(), q.y(), q.z()}) + "\"";
}

/// Visual only: a capsule from the body origin to `end` (the next joint or the tool), or a sphere
/// when they (nearly) meet; never collides, no mass.
std::string visual_geom(const Vec3& end) {
  const char* vis = "contype=\"0\" conaffinity=\"0\" group=\"1\" density=\"0\"";
  if (end.norm() > 1e-6)
    return "<geom type=\"capsule\" size=\"0.03\" fromto=\"" + nums({0, 0, 0, end[0], end[1], end[2]}) + "\" " + vis +
           "/>\n";
  return std::string("<geom type=\"sphere\" size=\"0.035\" ") + vis + "/>\n";
}

}  // namespace

std::string chain_to_mjcf(const UrdfRobot& robot, const MujocoOptions& options) {
  const Chain& chain = robot.chain;
  const Where at(chain.name.empty() ? "chain" : chain.name);
  chain.validate(at);
  robot.limits.validate(chain, at);
  robot.friction.validate(chain, at);
  const int n = chain.dof();
  auto joint_name = [&](int k) {
    const std::string& s = chain.joints[static_cast<std::size_t>(k)].name;
    return xml_escaped(s.empty() ? "joint" + std::to_string(k + 1) : s);
  };

  std::ostringstream x;
  x << "<!-- Written by smctune (docs/CHAIN.md, \"MJCF of a chain\"): body k is link frame k at its "
       "joint's origin; inertias in principal axes. -->\n";
  x << "<mujoco model=\"smctune-" << xml_escaped(robot.name.empty() ? chain.name : robot.name) << "\">\n";
  x << mjcf_text::compiler_and_option(chain.gravity, options);
  x << "  <worldbody>\n";
  std::string indent = "    ";
  for (int k = 0; k < n; ++k) {
    const ChainJoint& J = chain.joints[static_cast<std::size_t>(k)];
    const ChainInertial& I = J.inertial;
    x << indent << "<body name=\"" << xml_escaped(J.link.empty() ? "link" + std::to_string(k + 1) : J.link) << "\" "
      << pos_quat(J.origin) << ">\n";
    const std::string in = indent + "  ";
    x << in << "<joint name=\"" << joint_name(k) << "\" type=\""
      << (J.type == JointType::revolute ? "hinge" : "slide") << "\" pos=\"0 0 0\" axis=\""
      << nums({J.axis[0], J.axis[1], J.axis[2]}) << "\" limited=\"false\"";
    const double lo = robot.limits.position_min[k], hi = robot.limits.position_max[k];
    if (std::isfinite(lo) && std::isfinite(hi)) x << " range=\"" << nums({lo, hi}) << "\"";  // not for a continuous joint
    x << " armature=\"" << num(J.armature) << "\" damping=\"" << num(robot.friction.viscous[k])
      << "\" frictionloss=\"" << num(robot.friction.coulomb[k]) << "\" stiffness=\"0\"/>\n";
    x << in << mjcf_text::inertial(I.mass, I.com, I.rotation, I.inertia);
    const bool last = k == n - 1;
    x << in << visual_geom(last ? chain.tool.translation() : chain.joints[static_cast<std::size_t>(k + 1)].origin.translation());
    if (last) x << in << "<site name=\"tool\" " << pos_quat(chain.tool) << " size=\"0.01\"/>\n";
    indent = in;
  }
  for (int k = n - 1; k >= 0; --k) {
    indent.resize(indent.size() - 2);
    x << indent << "</body>\n";
  }
  x << "  </worldbody>\n";
  x << "  <actuator>\n";
  for (int k = 0; k < n; ++k)
    x << "    " << mjcf_text::actuator("motor" + std::to_string(k + 1), joint_name(k), robot.limits.effort[k], options);
  x << "  </actuator>\n";
  x << "</mujoco>\n";
  return x.str();
}

}  // namespace smctune
