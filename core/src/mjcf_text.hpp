#pragma once
// Internal to core/src: the pieces of MJCF text that both writers need (mjcf.cpp for DH sets,
// mjcf_chain.cpp for chains). Each gives, for a DH set's inputs, the same bytes as mjcf.cpp's own
// copies, so switching mjcf.cpp over to this header changes no byte of to_mjcf's output.
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>

#include <Eigen/Eigenvalues>

#include "smctune/plant.hpp"
#include "smctune/types.hpp"

namespace smctune::mjcf_text {

/// 17 significant digits: the double MuJoCo parses back is the same. Never "-0".
inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v == 0 ? 0.0 : v);
  return buf;
}

/// Numbers separated by single spaces, each as num().
inline std::string nums(std::initializer_list<double> values) {
  std::string s;
  for (double v : values) s += (s.empty() ? "" : " ") + num(v);
  return s;
}

/// `text` as an XML attribute value: & < > " ' escaped; control characters (not allowed in XML 1.0
/// attributes) become '_', which keeps the name readable.
inline std::string xml_escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += (static_cast<unsigned char>(c) < 0x20) ? '_' : c;
    }
  }
  return out;
}

/// MJCF's name of an integrator.
inline const char* integrator(MujocoIntegrator i) {
  switch (i) {
    case MujocoIntegrator::euler: return "Euler";
    case MujocoIntegrator::rk4: return "RK4";
    case MujocoIntegrator::implicit: return "implicit";
  }
  return "RK4";
}

/// The <compiler> line and the <option> block: explicit inertials only (no bounds, rebalancing or
/// rescaling by MuJoCo's compiler), `options`' timestep and integrator, `gravity`, and pure
/// rigid-body dynamics (no contacts, equality constraints or joint limits). Indented for <mujoco>.
inline std::string compiler_and_option(const Vec3& gravity, const MujocoOptions& options) {
  return "  <compiler angle=\"radian\" inertiafromgeom=\"false\" boundmass=\"0\" boundinertia=\"0\" "
         "balanceinertia=\"false\" settotalmass=\"-1\"/>\n"
         "  <option timestep=\"" + num(options.timestep) + "\" integrator=\"" + integrator(options.integrator) +
         "\" gravity=\"" + nums({gravity[0], gravity[1], gravity[2]}) + "\">\n" +
         "    <flag contact=\"disable\" equality=\"disable\" limit=\"disable\"/>\n"
         "  </option>\n";
}

/// A body's <inertial> in principal axes, computed here in double precision, so that MuJoCo takes
/// the tensor as given instead of diagonalising it itself (its own Jacobi, to its tolerance, costs up
/// to 6.6e-7 relative in forward dynamics: docs/URDF_REFS.md). `inertia` is about the centre of
/// mass `com` in the inertial frame, whose axes are `rotation` in the body frame; the principal
/// frame is `rotation` times the eigenvectors, made right-handed. One line, no indent.
inline std::string inertial(double mass, const Vec3& com, const Mat3& rotation, const Mat3& inertia) {
  const Eigen::SelfAdjointEigenSolver<Mat3> es(inertia);
  Mat3 V = es.eigenvectors();
  if (V.determinant() < 0) V.col(2) = -V.col(2);
  const Eigen::Quaterniond q(Mat3(rotation * V));
  const Vec3 moments = es.eigenvalues();
  return "<inertial pos=\"" + nums({com[0], com[1], com[2]}) + "\" quat=\"" + nums({q.w(), q.x(), q.y(), q.z()}) +
         "\" mass=\"" + num(mass) + "\" diaginertia=\"" + nums({moments[0], moments[1], moments[2]}) + "\"/>\n";
}

/// One actuator on `joint` (names already escaped), gear 1: a torque motor, or with
/// options.actuator_time_constant > 0 a first-order filter actuator (force = act, d act/dt =
/// (ctrl - act) / T_a). ctrlrange = +-`effort`, unlimited when `effort` is infinite. Never a servo.
inline std::string actuator(const std::string& name, const std::string& joint, double effort,
                            const MujocoOptions& options) {
  std::string x = options.actuator_time_constant > 0
                      ? "<general dyntype=\"filter\" dynprm=\"" + num(options.actuator_time_constant) + "\" gainprm=\"1\""
                      : std::string("<motor");
  x += " name=\"" + name + "\" joint=\"" + joint + "\" gear=\"1\" ";
  x += std::isfinite(effort) ? "ctrllimited=\"true\" ctrlrange=\"" + nums({-effort, effort}) + "\"" : "ctrllimited=\"false\"";
  return x + "/>\n";
}

}  // namespace smctune::mjcf_text
