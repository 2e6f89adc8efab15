#include "smctune/model.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"

namespace smctune {
namespace {

using nlohmann::json;

void check_inertia(const Where& at, const Mat3& I) {
  const double scale = I.cwiseAbs().maxCoeff();
  if (!I.allFinite()) at.fail("must be finite", format_matrix(I));
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(scale, 1e-300)) at.fail("must be symmetric", format_matrix(I));
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Mat3>(I, Eigen::EigenvaluesOnly)
                                .eigenvalues();  // ascending
  if (!(scale <= kMaxInertia)) at.fail("must have entries in [-1e4, 1e4] kg m^2", format_matrix(I));
  if (!(e[0] > 0)) at.fail("must be positive definite (principal moments " + format_values(e) + ")", format_matrix(I));
  // the largest principal moment cannot exceed the sum of the other two (physical rigid body)
  if (e[2] > (e[0] + e[1]) * (1 + 1e-9))
    at.fail("breaks the triangle inequality of principal moments " + format_values(e), format_matrix(I));
}

}  // namespace

void read_value(const json& v, const Where& at, LinkColumn<Links> column) {
  Vec6 values;
  read_value(v, at, values);
  for (int i = 0; i < kDof; ++i) column.links[static_cast<std::size_t>(i)].*column.member = values[i];
}

json write_value(LinkColumn<const Links> column) {
  json a = json::array();
  for (const LinkParams& L : column.links) a.push_back(L.*column.member);
  return a;
}

void RobotParams::validate(const Where& at) const {
  // Ranges (docs/MODEL.md) far beyond any arm, but small enough that no dynamics output overflows.
  if (name.empty()) (at / "name").fail("must not be empty", "\"\"");
  for (std::size_t i = 0; i < static_cast<std::size_t>(kDof); ++i) {
    const LinkParams& L = links[i];
    const Where link = (at / "links")[i], dh = at / "dh";
    (dh / "d")[i].check_range(L.d, -kMaxLength, kMaxLength);
    (dh / "a")[i].check_range(L.a, -kMaxLength, kMaxLength);
    if (!std::isfinite(L.alpha)) (dh / "alpha")[i].fail("must be finite", L.alpha);
    (link / "mass").check_range(L.mass, 0, kMaxMass, true);
    for (std::size_t k = 0; k < 3; ++k) (link / "com")[k].check_range(L.com[static_cast<Eigen::Index>(k)], -kMaxLength, kMaxLength);
    check_inertia(link / "inertia", L.inertia);
  }
  auto check_vec = [&](const Where& field, const Vec6& v, double lo, double hi, bool open) {
    for (std::size_t i = 0; i < static_cast<std::size_t>(kDof); ++i) field[i].check_range(v[static_cast<Eigen::Index>(i)], lo, hi, open);
  };
  const Where limits = at / "limits";
  check_vec(limits / "torque", torque_limit, 0, kMaxTorque, true);
  check_vec(limits / "velocity", velocity_limit, 0, kMaxJointSpeed, true);
  check_vec(limits / "position_min", position_min, -kMaxJointAngle, kMaxJointAngle, false);
  check_vec(limits / "position_max", position_max, -kMaxJointAngle, kMaxJointAngle, false);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kDof); ++i) {
    const auto j = static_cast<Eigen::Index>(i);
    if (!(position_min[j] < position_max[j]))
      (limits / "position_min")[i].fail("must be below limits.position_max (" + std::to_string(position_max[j]) + ")",
                                        position_min[j]);
  }
  check_vec(at / "armature", armature, 0, kMaxInertia, false);
  payload.validate(at / "payload");
  for (std::size_t k = 0; k < 3; ++k) (at / "gravity")[k].check_range(gravity[static_cast<Eigen::Index>(k)], -kMaxGravity, kMaxGravity);
  friction.validate(at / "friction");
}

void Payload::validate(const Where& at) const {
  (at / "mass").check_range(mass, 0, kMaxMass);
  for (std::size_t k = 0; k < 3; ++k) (at / "com")[k].check_range(com[static_cast<Eigen::Index>(k)], -kMaxLength, kMaxLength);
}

void JointFriction::validate(const Where& at) const {
  for (std::size_t i = 0; i < static_cast<std::size_t>(kDof); ++i) {
    (at / "viscous")[i].check_range(viscous[static_cast<Eigen::Index>(i)], 0, kMaxViscous);
    (at / "coulomb")[i].check_range(coulomb[static_cast<Eigen::Index>(i)], 0, kMaxTorque);
  }
  (at / "coulomb_velocity").check_range(coulomb_velocity, 0, kMaxJointSpeed, true);
}

Vec6 JointFriction::torque(const Vec6& dq) const {
  Vec6 f;
  for (int i = 0; i < kDof; ++i)
    f[i] = viscous[i] * dq[i] + coulomb[i] * std::tanh(dq[i] / coulomb_velocity);
  return f;
}

Vec6 JointFriction::slope(const Vec6& dq) const {
  Vec6 f;
  for (int i = 0; i < kDof; ++i) {
    const double t = std::tanh(dq[i] / coulomb_velocity);
    f[i] = viscous[i] + coulomb[i] * (1 - t * t) / coulomb_velocity;
  }
  return f;
}

RobotParams robot_params_from_json(const json& doc, const Where& at) {
  RobotParams p;
  read_fields(doc, at, p);
  p.validate(at);
  return p;
}

json to_json(const RobotParams& p) { return to_json_fields(p); }

RobotParams resolve_robot_params(const std::string& name_or_path, const Catalogue& c) {
  const Catalogue::Document d = c.document(DataKind::robot, name_or_path);
  return robot_params_from_json(d.doc, d.at);
}

RobotModel::RobotModel(RobotParams params) : params_(std::move(params)) {
  params_.validate(params_.name.empty() ? "robot parameters" : params_.name);
  for (int i = 0; i < kDof; ++i) {
    const LinkParams& L = params_.links[i];
    sa_[i] = std::sin(L.alpha);
    ca_[i] = std::cos(L.alpha);
    // exact zeros for the right angles of the DH table, so the recursions skip nothing by round-off
    if (std::abs(sa_[i]) < 1e-15) sa_[i] = 0;
    if (std::abs(ca_[i]) < 1e-15) ca_[i] = 0;
    p_star_[i] = Vec3(L.a, L.d * sa_[i], L.d * ca_[i]);
    LinkInertia& li = link_[i];
    li.mass = L.mass;
    li.first_moment = L.mass * L.com;
    li.inertia_origin = L.inertia + L.mass * (L.com.squaredNorm() * Mat3::Identity() -
                                              L.com * L.com.transpose());
  }
  const std::array<double, kDof> ur_sa = {1, 0, 0, 1, -1, 0}, ur_ca = {0, 1, 1, 0, 0, 1};
  ur_structure_ = sa_ == ur_sa && ca_ == ur_ca;
  for (int i : {0, 3, 4, 5}) ur_structure_ = ur_structure_ && params_.links[i].a == 0;
  for (int i : {1, 2}) ur_structure_ = ur_structure_ && params_.links[i].d == 0;
  // the payload is a point mass rigidly attached to link 6
  const Payload& pl = params_.payload;
  LinkInertia& l6 = link_[kDof - 1];
  l6.mass += pl.mass;
  l6.first_moment += pl.mass * pl.com;
  l6.inertia_origin +=
      pl.mass * (pl.com.squaredNorm() * Mat3::Identity() - pl.com * pl.com.transpose());
}

}  // namespace smctune
