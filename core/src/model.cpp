#include "smctune/model.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/json_io.hpp"
#include "smctune/json_reader.hpp"

namespace smctune {
namespace {

using nlohmann::json;

void check_inertia(const std::string& source, const std::string& field, const Mat3& I) {
  const double scale = I.cwiseAbs().maxCoeff();
  if (!I.allFinite()) fail(source, field, "must be finite", format_matrix(I));
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(scale, 1e-300))
    fail(source, field, "must be symmetric", format_matrix(I));
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Mat3>(I, Eigen::EigenvaluesOnly)
                                .eigenvalues();  // ascending
  if (!(scale <= kMaxInertia)) fail(source, field, "must have entries in [-1e4, 1e4] kg m^2", format_matrix(I));
  if (!(e[0] > 0)) fail(source, field, "must be positive definite (principal moments " +
                                           format_values(e) + ")", format_matrix(I));
  // the largest principal moment cannot exceed the sum of the other two (physical rigid body)
  if (e[2] > (e[0] + e[1]) * (1 + 1e-9))
    fail(source, field, "breaks the triangle inequality of principal moments " + format_values(e),
         format_matrix(I));
}

}  // namespace

void RobotParams::validate(const std::string& source) const {
  // Ranges (docs/MODEL.md) far beyond any arm, but small enough that no dynamics output overflows.
  if (name.empty()) fail(source, "name", "must not be empty", "\"\"");
  for (int i = 0; i < kDof; ++i) {
    const LinkParams& L = links[i];
    const std::string p = "links[" + std::to_string(i) + "]";
    const std::string j = "[" + std::to_string(i) + "]";
    check_range(source, "dh.d" + j, L.d, -kMaxLength, kMaxLength);
    check_range(source, "dh.a" + j, L.a, -kMaxLength, kMaxLength);
    if (!std::isfinite(L.alpha)) fail(source, "dh.alpha" + j, "must be finite", L.alpha);
    check_range(source, p + ".mass", L.mass, 0, kMaxMass, true);
    for (int k = 0; k < 3; ++k)
      check_range(source, p + ".com[" + std::to_string(k) + "]", L.com[k], -kMaxLength, kMaxLength);
    check_inertia(source, p + ".inertia", L.inertia);
  }
  auto check_vec = [&](const std::string& field, const Vec6& v, double lo, double hi, bool open) {
    for (int i = 0; i < kDof; ++i) check_range(source, field + "[" + std::to_string(i) + "]", v[i], lo, hi, open);
  };
  check_vec("limits.torque", torque_limit, 0, kMaxTorque, true);
  check_vec("limits.velocity", velocity_limit, 0, kMaxJointSpeed, true);
  check_vec("limits.position_min", position_min, -kMaxJointAngle, kMaxJointAngle, false);
  check_vec("limits.position_max", position_max, -kMaxJointAngle, kMaxJointAngle, false);
  for (int i = 0; i < kDof; ++i)
    if (!(position_min[i] < position_max[i]))
      fail(source, "limits.position_min[" + std::to_string(i) + "]",
           "must be below limits.position_max (" + std::to_string(position_max[i]) + ")",
           position_min[i]);
  check_vec("armature", armature, 0, kMaxInertia, false);
  payload.validate(Where(source, "payload"));
  for (int k = 0; k < 3; ++k)
    check_range(source, "gravity[" + std::to_string(k) + "]", gravity[k], -kMaxGravity, kMaxGravity);
  friction.validate(Where(source, "friction"));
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

RobotParams robot_params_from_json(const json& doc, const std::string& source) {
  JsonReader r(doc, source);
  RobotParams p;
  r.allow_keys({"name", "provenance", "dh", "links", "limits", "armature", "payload", "gravity",
                "friction"});
  p.name = r.get_string("name");
  p.provenance = r.get_string("provenance");
  {
    JsonReader dh = r.object("dh");
    dh.allow_keys({"d", "a", "alpha"});
    const Vec6 d = dh.get_vec<kDof>("d"), a = dh.get_vec<kDof>("a"),
               alpha = dh.get_vec<kDof>("alpha");
    for (int i = 0; i < kDof; ++i) {
      p.links[i].d = d[i];
      p.links[i].a = a[i];
      p.links[i].alpha = alpha[i];
    }
  }
  {
    const json& links = r.array("links", kDof);
    for (int i = 0; i < kDof; ++i) {
      JsonReader L(links[i], source, "links[" + std::to_string(i) + "]");
      L.allow_keys({"mass", "com", "inertia", "note"});
      p.links[i].mass = L.get_number("mass");
      p.links[i].com = L.get_vec<3>("com");
      p.links[i].inertia = L.get_mat3("inertia");
    }
  }
  {
    JsonReader lim = r.object("limits");
    lim.allow_keys({"torque", "velocity", "position_min", "position_max"});
    p.torque_limit = lim.get_vec<kDof>("torque");
    p.velocity_limit = lim.get_vec<kDof>("velocity");
    p.position_min = lim.get_vec<kDof>("position_min");
    p.position_max = lim.get_vec<kDof>("position_max");
  }
  if (r.has("armature")) p.armature = r.get_vec<kDof>("armature");
  if (r.has("payload")) read_fields(r.node().at("payload"), r.where("payload"), p.payload);
  if (r.has("gravity")) p.gravity = r.get_vec<3>("gravity");
  if (r.has("friction")) p.friction = read_config(r.node().at("friction"), r.where("friction"), JointFriction{});
  p.validate(source);
  return p;
}

RobotParams load_robot_params(const std::string& path) {
  return robot_params_from_json(read_json_file(path), path);
}

json to_json(const RobotParams& p) {
  json dh = {{"d", json::array()}, {"a", json::array()}, {"alpha", json::array()}};
  json links = json::array();
  for (const LinkParams& L : p.links) {
    dh["d"].push_back(L.d);
    dh["a"].push_back(L.a);
    dh["alpha"].push_back(L.alpha);
    links.push_back({{"mass", L.mass}, {"com", vec_json(L.com)}, {"inertia", mat_json(L.inertia)}});
  }
  json j = {{"name", p.name},
          {"provenance", p.provenance},
          {"dh", dh},
          {"links", links},
          {"limits",
           {{"torque", vec_json(p.torque_limit)},
            {"velocity", vec_json(p.velocity_limit)},
            {"position_min", vec_json(p.position_min)},
            {"position_max", vec_json(p.position_max)}}},
          {"armature", vec_json(p.armature)},
          {"payload", to_json_fields(p.payload)},
          {"gravity", vec_json(p.gravity)}};
  // written only when set, so the parameter sets of every earlier output stay as they were
  if (p.friction.any() || p.friction.coulomb_velocity != JointFriction{}.coulomb_velocity)
    j["friction"] = to_json_fields(p.friction);
  return j;
}

std::string data_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("SMCTUNE_DATA_DIR"); env && *env) return env;
  std::error_code ec;
  if (fs::is_directory(SMCTUNE_SOURCE_DATA_DIR, ec)) return SMCTUNE_SOURCE_DATA_DIR;
  return SMCTUNE_INSTALL_DATA_DIR;
}

std::string resolve_data_file(const std::string& subdir, const std::string& name_or_path,
                              const std::string& what) {
  namespace fs = std::filesystem;
  if (name_or_path.find('/') != std::string::npos || fs::path(name_or_path).extension() == ".json")
    return name_or_path;
  const fs::path dir = fs::path(data_dir()) / subdir;
  const fs::path file = dir / (name_or_path + ".json");
  // the error_code forms: a name the file system refuses (longer than NAME_MAX) is just not shipped
  std::error_code ec;
  if (fs::exists(file, ec)) return file.string();
  std::set<std::string> names;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".json") names.insert(it->path().stem().string());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InputError("unknown " + what + " \"" + name_or_path + "\" (shipped: " + list +
                   "; or give a path to a .json file)");
}

RobotParams resolve_robot_params(const std::string& name_or_path) {
  return load_robot_params(resolve_data_file("robots", name_or_path, "parameter set"));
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
