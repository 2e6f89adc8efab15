// The MJCF writer (docs/MODEL.md "MJCF") and the checks of the MuJoCo plant's options. Plain text:
// nothing here calls MuJoCo.
#include <cmath>
#include <sstream>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/mujoco.hpp"
#include "mjcf_text.hpp"

namespace smctune {

using mjcf_text::num;
using mjcf_text::nums;
using mjcf_text::xml_escaped;

void read_value(const nlohmann::json& v, const Where& at, MujocoIntegrator& out) {
  std::string text;
  read_value(v, at, text);
  out = mujoco_integrator_from_string(text, at);
}

MujocoIntegrator mujoco_integrator_from_string(const std::string& text, const Where& at) {
  for (const EnumName<MujocoIntegrator>& e : kMujocoIntegrators)
    if (text == e.name) return e.value;
  at.fail(text == "implicitfast" ? "is not in MuJoCo 2.2.2 (valid: euler, rk4, implicit)"
                                 : "unknown MuJoCo integrator (valid: euler, rk4, implicit)",
          "\"" + text + "\"");
}

void validate_mujoco_options(const MujocoOptions& o, double period, const Where& at) {
  const Where field = at / "timestep";
  field.check_range(o.timestep, 0, 1, true);
  const double steps = std::round(period / o.timestep);
  if (!(steps >= 1) || std::abs(steps * o.timestep - period) > 1e-9 * period)
    field.fail("must divide the control period (" + format_value(period) + " s) to 1e-9 relative", o.timestep);
  if (steps > kMaxMujocoStepsPerPeriod)
    field.fail("gives more than " + std::to_string(kMaxMujocoStepsPerPeriod) + " MuJoCo steps per control period (" +
                   format_value(period) + " s)",
               o.timestep);
}

namespace {

/// A link's <inertial> in principal axes (mjcf_text::inertial; MuJoCo 2.2.2's own diagonalisation
/// of a `fullinertia`, Jacobi to its own tolerance, costs up to 5e-8 relative in qacc for the UR10's
/// full URSim tensors; a diagonal tensor and its frame are taken as given).
std::string inertial_xml(const LinkParams& L) { return mjcf_text::inertial(L.mass, L.com, Mat3::Identity(), L.inertia); }

/// A motor per joint (ctrlrange = torque limit), or first-order filter actuators with an actuator lag.
std::string actuators_xml(const RobotParams& p, const MujocoOptions& options) {
  std::ostringstream x;
  x << "  <actuator>\n";
  for (int i = 0; i < kDof; ++i)
    x << "    " << mjcf_text::actuator("motor" + std::to_string(i + 1), "joint" + std::to_string(i + 1), p.torque_limit[i], options);
  x << "  </actuator>\n";
  return x.str();
}

}  // namespace

std::string to_mjcf(const RobotParams& p, const MujocoOptions& options) {
  std::ostringstream x;
  x << "<!-- Written by smctune (docs/MODEL.md, \"MJCF\"): standard DH, body i is DH frame i; "
       "inertias about the centre of mass in frame i. -->\n";
  x << "<mujoco model=\"smctune-" << xml_escaped(p.name) << "\">\n";
  // Explicit inertials only; no bounds, rebalancing or scaling by the compiler; pure rigid-body dynamics.
  x << mjcf_text::compiler_and_option(p.gravity, options);
  x << "  <worldbody>\n";
  std::string indent = "    ";
  for (int i = 0; i < kDof; ++i) {
    const LinkParams& L = p.links[i];
    // exact zeros for the right angles, as RobotModel takes them (cos(pi/2) is 6e-17 otherwise)
    double sa = std::sin(L.alpha), ca = std::cos(L.alpha);
    if (std::abs(sa) < 1e-15) sa = 0;
    if (std::abs(ca) < 1e-15) ca = 0;
    // frame i in frame i-1 at q_i = 0: Tz(d) Tx(a) Rx(alpha); the hinge axis z_{i-1} and frame
    // i-1's origin seen from frame i: (0, sin alpha, cos alpha) and -(a, d sin alpha, d cos alpha)
    const Vec3 anchor(-L.a, -L.d * sa, -L.d * ca);
    const std::string n = std::to_string(i + 1);
    x << indent << "<body name=\"link" << n << "\" pos=\"" << nums({L.a, 0, L.d}) << "\" quat=\""
      << nums({std::cos(L.alpha / 2), std::sin(L.alpha / 2), 0, 0}) << "\">\n";
    const std::string in = indent + "  ";
    x << in << "<joint name=\"joint" << n << "\" type=\"hinge\" pos=\""
      << nums({anchor[0], anchor[1], anchor[2]}) << "\" axis=\"" << nums({0, sa, ca})
      << "\" limited=\"false\" range=\"" << nums({p.position_min[i], p.position_max[i]})
      << "\" armature=\"" << num(p.armature[i]) << "\" damping=\"" << num(p.friction.viscous[i])
      << "\" frictionloss=\"" << num(p.friction.coulomb[i]) << "\" stiffness=\"0\"/>\n";
    x << in << inertial_xml(L);
    // visual only: a capsule from the joint's anchor to the frame origin (a sphere if they meet)
    const char* vis = "contype=\"0\" conaffinity=\"0\" group=\"1\" density=\"0\"";
    if (anchor.norm() > 1e-6)
      x << in << "<geom type=\"capsule\" size=\"0.03\" fromto=\""
        << nums({anchor[0], anchor[1], anchor[2], 0, 0, 0}) << "\" " << vis << "/>\n";
    else
      x << in << "<geom type=\"sphere\" size=\"0.035\" " << vis << "/>\n";
    if (i == kDof - 1) {
      x << in << "<site name=\"tool\" pos=\"0 0 0\" size=\"0.01\"/>\n";
      if (p.payload.mass > 0)  // a point mass fixed to link 6; MuJoCo composes it with the link
        x << in << "<body name=\"payload\" pos=\""
          << nums({p.payload.com[0], p.payload.com[1], p.payload.com[2]}) << "\">\n"
          << in << "  <inertial pos=\"0 0 0\" mass=\"" << num(p.payload.mass)
          << "\" diaginertia=\"0 0 0\"/>\n"
          << in << "</body>\n";
    }
    indent = in;
  }
  for (int i = kDof - 1; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    x << indent << "</body>\n";
  }
  x << "  </worldbody>\n";
  x << actuators_xml(p, options) << "</mujoco>\n";
  return x.str();
}

}  // namespace smctune
