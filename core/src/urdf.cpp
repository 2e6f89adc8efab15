#include "smctune/urdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <utility>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/model.hpp"

namespace smctune {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string in_quotes(const std::string& s) { return "\"" + s + "\""; }

// ---- urdfdom, quietly ----------------------------------------------------------------------

/// Keeps urdfdom's console_bridge messages instead of printing them: the first error is the reason
/// a parse failed. It outlives every parse: console_bridge remembers a "previous" handler pointer.
class CapturedOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error.empty()) first_error = text;
  }
  std::string first_error;
};

/// console_bridge's handler and level are process-wide: parses take turns, and each puts back the
/// handler and level it found (as both the current and the "previous" handler).
std::mutex g_parse_mutex;

urdf::ModelInterfaceSharedPtr parse_quietly(const std::string& xml, std::string& reason) {
  std::lock_guard<std::mutex> lock(g_parse_mutex);
  static CapturedOutput* const capture = new CapturedOutput;  // never freed, see CapturedOutput
  capture->first_error.clear();
  struct Restore {
    console_bridge::OutputHandler* handler = console_bridge::getOutputHandler();
    console_bridge::LogLevel level = console_bridge::getLogLevel();
    ~Restore() {
      console_bridge::setLogLevel(level);
      console_bridge::useOutputHandler(handler);  // current = handler, previous = capture
      console_bridge::useOutputHandler(handler);  // previous = handler too
    }
  } restore;
  console_bridge::useOutputHandler(capture);
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {  // urdfdom catches its own; anything else is a reason too
    reason = e.what();
    return nullptr;
  }
  if (!model) reason = capture->first_error.empty() ? "urdfdom gave no reason" : capture->first_error;
  return model;
}

/// Nesting depth of XML elements in `s`, stopping once it exceeds `limit`: comments, CDATA,
/// declarations and quoted attribute values are skipped as TinyXML skips them. A guard, not a
/// parser: it only has to count at least as deep as TinyXML would recurse.
int element_depth(const std::string& s, int limit) {
  int depth = 0, deepest = 0;
  const std::size_t n = s.size();
  std::size_t i = 0;
  auto skip_past = [&](const char* end, std::size_t from) {
    const std::size_t e = s.find(end, from);
    return e == std::string::npos ? n : e + std::char_traits<char>::length(end);
  };
  while ((i = s.find('<', i)) != std::string::npos && deepest <= limit) {
    if (s.compare(i, 4, "<!--") == 0) {
      i = skip_past("-->", i + 4);
    } else if (s.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past("]]>", i + 9);
    } else if (i + 1 < n && (s[i + 1] == '!' || s[i + 1] == '?')) {
      i = skip_past(">", i + 2);
    } else if (i + 1 < n && s[i + 1] == '/') {
      depth = std::max(0, depth - 1);
      i += 2;
    } else {
      std::size_t j = i + 1;
      char quote = 0;
      for (; j < n; ++j) {
        const char c = s[j];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (j >= n) break;
      if (s[j - 1] != '/') deepest = std::max(deepest, ++depth);
      i = j + 1;
    }
  }
  return deepest;
}

// ---- conversions and checks --------------------------------------------------------------------

Vec3 to_vec3(const urdf::Vector3& v) { return Vec3(v.x, v.y, v.z); }

Pose to_pose(const urdf::Pose& p) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  T.translation() = to_vec3(p.position);
  return T;
}

/// A joint's <origin>: finite, xyz within kMaxLength (Chain::validate checks only the folded result).
Pose joint_origin(const urdf::Joint& joint, const Where& at) {
  const Pose T = to_pose(joint.parent_to_joint_origin_transform);
  const Vec3 p = T.translation();
  for (Eigen::Index i = 0; i < 3; ++i)
    (at / "origin" / "xyz")[static_cast<std::size_t>(i)].check_range(p[i], -kMaxLength, kMaxLength);
  if (!T.linear().allFinite()) {
    double r = 0, pt = 0, y = 0;
    joint.parent_to_joint_origin_transform.rotation.getRPY(r, pt, y);
    (at / "origin" / "rpy").fail("must be finite", format_values(Vec3(r, pt, y)));
  }
  return T;
}

/// A value the file gives: finite (urdfdom reads "inf" and "nan" as numbers).
double finite(double v, const Where& at) {
  if (!std::isfinite(v)) at.fail("must be a finite number", v);
  return v;
}

/// A link's own <inertial> in its link frame, checked by the rules of Chain::validate (through a
/// one-joint chain, so the rules and their wording are the kernel's), so that a bad tensor names
/// its own link even when the link is later merged into another. A zero mass with a zero tensor (a
/// common placeholder on frame-only links) counts as no inertial.
bool link_inertial(const urdf::Link& link, const Where& at, ChainInertial& out) {
  if (!link.inertial) return false;
  const urdf::Inertial& in = *link.inertial;
  out.mass = in.mass;
  out.com = to_vec3(in.origin.position);
  out.rotation = to_pose(in.origin).linear();
  out.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (out.mass == 0 && out.inertia.isZero(0)) return false;
  Chain probe;
  ChainJoint J;
  J.link = link.name;
  J.inertial = out;
  probe.joints.push_back(J);
  probe.validate(at);
  return true;
}

/// Inertia of a point mass m at offset d from the reference point: m (|d|^2 E - d d').
Mat3 point_inertia(double m, const Vec3& d) { return m * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()); }

// ---- the tree ----------------------------------------------------------------------------------

bool moving(const urdf::Joint& j) { return j.type != urdf::Joint::FIXED; }

urdf::LinkConstSharedPtr find_link(const urdf::ModelInterface& model, const std::string& name, const Where& at) {
  urdf::LinkConstSharedPtr link = model.getLink(name);
  if (!link) at.fail("no link of that name in the URDF", in_quotes(name));
  return link;
}

/// A body: a link and every link fixed to it (through fixed joints only, down the tree), with each
/// one's pose in the first link's frame.
std::vector<std::pair<urdf::LinkConstSharedPtr, Pose>> rigid_body(const urdf::LinkConstSharedPtr& first,
                                                                  const Where& at) {
  std::vector<std::pair<urdf::LinkConstSharedPtr, Pose>> body{{first, Pose::Identity()}};
  std::set<const urdf::Link*> seen{first.get()};
  for (std::size_t i = 0; i < body.size(); ++i) {
    const urdf::Link& link = *body[i].first;
    const Pose T = body[i].second;
    for (const urdf::JointSharedPtr& j : link.child_joints) {
      if (!j || moving(*j)) continue;
      urdf::LinkConstSharedPtr child;
      for (const urdf::LinkSharedPtr& c : link.child_links)
        if (c && c->name == j->child_link_name) child = c;
      if (!child || !seen.insert(child.get()).second) continue;
      body.emplace_back(child, T * joint_origin(*j, at / ("joint " + j->name)));
    }
  }
  return body;
}

/// The default tip: descend from `base` while exactly one child leads to a moving joint; two such
/// children are a branch (an error naming the link). Returns the last link reached.
urdf::LinkConstSharedPtr single_tip(const urdf::ModelInterface& model, const urdf::LinkConstSharedPtr& base,
                                    const Where& at) {
  // every link with a moving joint somewhere below it
  std::set<const urdf::Link*> leads_to_motion;
  for (const auto& entry : model.joints_) {
    const urdf::Joint& j = *entry.second;
    if (!moving(j)) continue;
    urdf::LinkConstSharedPtr l = model.getLink(j.parent_link_name);
    for (std::size_t steps = 0; l && steps <= model.links_.size() && leads_to_motion.insert(l.get()).second; ++steps)
      l = l->getParent();
  }
  urdf::LinkConstSharedPtr link = base;
  for (std::size_t steps = 0; steps <= model.links_.size(); ++steps) {
    std::vector<urdf::LinkConstSharedPtr> next;
    for (const urdf::LinkSharedPtr& c : link->child_links)
      if (c && ((c->parent_joint && moving(*c->parent_joint)) || leads_to_motion.count(c.get()))) next.push_back(c);
    if (next.empty()) return link;
    if (next.size() > 1) {
      std::string names;
      for (const auto& c : next) names += (names.empty() ? "" : ", ") + in_quotes(c->name);
      (at / ("link " + link->name))
          .fail("the tree branches here into paths with moving joints, so it has no single tip: give the tip link",
                "children " + names);
    }
    link = next.front();
  }
  at.fail("the tree below the base link does not end", in_quotes(base->name));  // a cycle: unreachable from urdfdom
}

/// The joints from `base` down to `tip`, base side first.
std::vector<urdf::JointConstSharedPtr> path_joints(const urdf::ModelInterface& model, const urdf::LinkConstSharedPtr& base,
                                                   const urdf::LinkConstSharedPtr& tip, const Where& at) {
  std::vector<urdf::JointConstSharedPtr> path;
  urdf::LinkConstSharedPtr l = tip;
  while (l != base) {
    if (!l || !l->parent_joint || path.size() > model.links_.size())
      at.at("tip").fail("is not below the base link " + in_quotes(base->name), in_quotes(tip->name));
    path.push_back(l->parent_joint);
    l = l->getParent();
  }
  std::reverse(path.begin(), path.end());
  return path;
}

/// One moving joint of the chain: its ChainJoint (without the inertial) and its limits and friction.
struct MovingJoint {
  ChainJoint joint;
  double lower = -kInf, upper = kInf, velocity = kInf, effort = kInf, damping = 0, friction = 0;
};

MovingJoint moving_joint(const urdf::Joint& j, const UrdfOptions& options, const Where& at) {
  const Where w = at / ("joint " + j.name);
  MovingJoint m;
  m.joint.name = j.name;
  m.joint.link = j.child_link_name;
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS: m.joint.type = JointType::revolute; break;
    case urdf::Joint::PRISMATIC: m.joint.type = JointType::prismatic; break;
    case urdf::Joint::FLOATING:
      (w / "type").fail("cannot be part of a serial chain (revolute, continuous, prismatic or fixed only)", "floating");
    case urdf::Joint::PLANAR:
      (w / "type").fail("cannot be part of a serial chain (revolute, continuous, prismatic or fixed only)", "planar");
    default: (w / "type").fail("is not a type urdfdom knows", std::to_string(static_cast<int>(j.type)));
  }
  if (j.mimic)
    (w / "mimic").fail("mimic joints are not supported: each joint of a chain is actuated on its own",
                       in_quotes(j.mimic->joint_name));
  const Vec3 axis = to_vec3(j.axis);
  if (!axis.allFinite() || !(axis.norm() >= 1e-9))
    (w / "axis").fail("must be a non-zero vector (the loader normalises it)", format_values(axis));
  m.joint.axis = axis / axis.norm();
  const Where limit = w / "limit";
  if (j.type == urdf::Joint::CONTINUOUS) {
    if (options.require_position_limits)
      (w / "type").fail("has no position limits, and the options require them (require_position_limits)", "continuous");
  } else if (!j.limits) {
    limit.fail("is required on a revolute or prismatic joint", "none");  // urdfdom requires it too
  } else {
    m.lower = finite(j.limits->lower, limit / "lower");
    m.upper = finite(j.limits->upper, limit / "upper");
  }
  if (j.limits) {
    m.velocity = finite(j.limits->velocity, limit / "velocity");
    m.effort = finite(j.limits->effort, limit / "effort");
  }
  if (j.dynamics) {
    m.damping = finite(j.dynamics->damping, w / "dynamics" / "damping");
    m.friction = finite(j.dynamics->friction, w / "dynamics" / "friction");
  }
  return m;
}

/// Link k's inertial: the rigid body of `body` (poses in link k's frame) as one ChainInertial. One
/// contributing link keeps its own inertial frame and tensor; several are combined about their
/// common CoM in link k's axes. `ok` is false when no link of the body has mass.
ChainInertial body_inertial(const std::vector<std::pair<urdf::LinkConstSharedPtr, Pose>>& body, const Where& at,
                            bool& ok) {
  std::vector<std::pair<ChainInertial, Pose>> parts;
  for (const auto& [link, T] : body) {
    ChainInertial in;
    if (link_inertial(*link, at, in)) parts.emplace_back(in, T);
  }
  ok = !parts.empty();
  ChainInertial out;
  if (parts.size() == 1) {
    const auto& [in, T] = parts.front();
    out = in;
    out.com = T * in.com;
    out.rotation = T.linear() * in.rotation;
    return out;
  }
  double mass = 0;
  Vec3 first_moment = Vec3::Zero();
  for (const auto& [in, T] : parts) {
    mass += in.mass;
    first_moment += in.mass * (T * in.com);
  }
  const Vec3 com = ok ? Vec3(first_moment / mass) : Vec3::Zero();
  Mat3 I = Mat3::Zero();
  for (const auto& [in, T] : parts) {
    const Mat3 R = T.linear() * in.rotation;
    I += R * in.inertia * R.transpose() + point_inertia(in.mass, T * in.com - com);
  }
  out.mass = mass;
  out.com = com;
  out.inertia = 0.5 * (I + I.transpose());
  return out;
}

void check_size(const VecN& v, int n, const Where& at) {
  if (v.size() != n) at.fail("expected " + std::to_string(n) + " entries, one per joint", std::to_string(v.size()));
}

Where joint_at(const Chain& chain, std::size_t k, const Where& at) {
  const std::string& name = chain.joints[k].name;
  return at / ("joint " + (name.empty() ? std::to_string(k + 1) : name));
}

}  // namespace

void ChainLimits::validate(const Chain& chain, const Where& at) const {
  const int n = chain.dof();
  check_size(position_min, n, at / "limits" / "position_min");
  check_size(position_max, n, at / "limits" / "position_max");
  check_size(velocity, n, at / "limits" / "velocity");
  check_size(effort, n, at / "limits" / "effort");
  for (int k = 0; k < n; ++k) {
    const Where w = joint_at(chain, static_cast<std::size_t>(k), at) / "limit";
    const double lo = position_min[k], hi = position_max[k];
    if (!(lo == -kInf && hi == kInf && chain.joints[static_cast<std::size_t>(k)].type == JointType::revolute)) {
      const double range = chain.joints[static_cast<std::size_t>(k)].type == JointType::revolute ? kMaxJointAngle : kMaxLength;
      (w / "lower").check_range(lo, -range, range);
      (w / "upper").check_range(hi, -range, range);
      if (!(lo < hi)) w.fail("lower must be below upper", "lower " + format_value(lo) + ", upper " + format_value(hi));
    }
    if (velocity[k] != kInf) (w / "velocity").check_range(velocity[k], 0, kMaxJointSpeed, true);
    if (effort[k] != kInf) (w / "effort").check_range(effort[k], 0, kMaxTorque, true);
  }
}

void ChainFriction::validate(const Chain& chain, const Where& at) const {
  const int n = chain.dof();
  check_size(viscous, n, at / "friction" / "viscous");
  check_size(coulomb, n, at / "friction" / "coulomb");
  for (int k = 0; k < n; ++k) {
    const Where w = joint_at(chain, static_cast<std::size_t>(k), at) / "dynamics";
    (w / "damping").check_range(viscous[k], 0, kMaxViscous);
    (w / "friction").check_range(coulomb[k], 0, kMaxTorque);
  }
  (at / "friction" / "coulomb_velocity").check_range(coulomb_velocity, 0, kMaxJointSpeed, true);
}

void add_payload(Chain& chain, const Payload& payload) {
  if (!(payload.mass > 0) || chain.joints.empty()) return;
  ChainInertial& in = chain.joints.back().inertial;
  const Vec3 p = chain.tool * payload.com;  // link frame
  const double mass = in.mass + payload.mass;
  const Vec3 com = (in.mass * in.com + payload.mass * p) / mass;
  // about the new CoM, in the inertial frame's axes (in.rotation maps them into the link frame)
  const Mat3& R = in.rotation;
  const Mat3 I = in.inertia + point_inertia(in.mass, R.transpose() * (in.com - com)) +
                 point_inertia(payload.mass, R.transpose() * (p - com));
  in.mass = mass;
  in.com = com;
  in.inertia = 0.5 * (I + I.transpose());
}

namespace {

/// The joints' graph before urdfdom sees it: urdfdom 3.0.1 links its tree with shared pointers and
/// leaks it when a link has two parent joints or the joints close a loop (found by fuzzing), so
/// those are rejected first. Read with TinyXML 2.6.2, the parser urdfdom itself uses: text it
/// cannot read, urdfdom rejects before building anything, with the reason the error gives.
void check_joint_graph(const std::string& xml, const Where& at) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) return;
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  std::map<std::string, std::pair<std::string, std::string>> parent;  // child link -> parent link, joint
  for (const TiXmlElement* j = robot ? robot->FirstChildElement("joint") : nullptr; j;
       j = j->NextSiblingElement("joint")) {
    const TiXmlElement* p = j->FirstChildElement("parent");
    const TiXmlElement* c = j->FirstChildElement("child");
    const char* name = j->Attribute("name");
    const char* from = p ? p->Attribute("link") : nullptr;
    const char* to = c ? c->Attribute("link") : nullptr;
    if (!name || !from || !to) continue;  // urdfdom names what is missing
    const auto [it, added] = parent.emplace(to, std::pair{std::string(from), std::string(name)});
    if (!added)
      (at / ("joint " + std::string(name))).fail("gives link " + std::string(to) + " a second parent (joint " + it->second.second + " is the first)", "\"" + std::string(from) + "\"");
  }
  for (const auto& [link, up] : parent) {
    std::string l = link;
    for (std::size_t steps = 0; parent.count(l); ++steps) {
      l = parent.at(l).first;
      if (l == link || steps > parent.size())
        (at / ("joint " + up.second)).fail("closes a loop: the joints lead from link " + link + " back to itself", "\"" + up.first + "\"");
    }
  }
}

}  // namespace

UrdfRobot load_urdf(const std::string& path, const UrdfOptions& options) {
  return parse_urdf(read_text_file(path), Where(path), options);
}

UrdfRobot parse_urdf(const std::string& xml, const Where& at, const UrdfOptions& options) {
  if (element_depth(xml, kMaxUrdfDepth) > kMaxUrdfDepth)
    at.fail("XML elements nested more than " + std::to_string(kMaxUrdfDepth) + " levels deep", "a deeper element");
  check_joint_graph(xml, at);
  std::string reason;
  const urdf::ModelInterfaceSharedPtr parsed = parse_quietly(xml, reason);
  if (!parsed) throw InputError(at.file() + ": invalid URDF: " + reason);
  const urdf::ModelInterface& model = *parsed;

  UrdfRobot robot;
  robot.name = model.getName();
  const urdf::LinkConstSharedPtr base =
      options.base.empty() ? model.getRoot() : find_link(model, options.base, at.at("base"));
  if (!base) throw InputError(at.file() + ": invalid URDF: no root link");
  const urdf::LinkConstSharedPtr tip = options.tip.empty() ? single_tip(model, base, at) : find_link(model, options.tip, at.at("tip"));
  const std::vector<urdf::JointConstSharedPtr> path = path_joints(model, base, tip, at);

  // base side: the base and what is fixed to it; then one body per moving joint
  Chain& chain = robot.chain;
  chain.name = at.file();
  chain.gravity = options.gravity;
  std::vector<MovingJoint> joints;
  auto body = rigid_body(base, at);
  std::set<std::string> in_chain;
  std::map<const urdf::Link*, Pose> poses;
  for (const auto& [l, T] : body) poses[l.get()] = T;
  for (const urdf::JointConstSharedPtr& j : path) {
    const Where w = at / ("joint " + j->name);
    const Pose origin = poses.at(model.getLink(j->parent_link_name).get()) * joint_origin(*j, w);
    if (!moving(*j)) continue;  // its child is in the current body already
    MovingJoint m = moving_joint(*j, options, at);
    m.joint.origin = origin;
    body = rigid_body(model.getLink(j->child_link_name), at);
    bool has_mass = false;
    m.joint.inertial = body_inertial(body, at, has_mass);
    if (!has_mass)
      (at / ("link " + j->child_link_name))
          .fail("is moved by a joint, so it needs mass, but neither it nor a link fixed to it has an <inertial>",
                "no <inertial>");
    poses.clear();
    for (const auto& [l, T] : body) {
      poses[l.get()] = T;
      in_chain.insert(l->name);
    }
    joints.push_back(std::move(m));
  }
  if (joints.empty() && options.tip.empty())
    (at / ("link " + base->name)).fail("is the base, and no revolute, continuous or prismatic joint lies below it", "none");
  if (joints.empty())
    at.at("tip").fail("no revolute, continuous or prismatic joint lies between the base link " + in_quotes(base->name) +
                          " and it",
                      in_quotes(tip->name));
  robot.base = base->name;
  robot.tip = tip->name;
  robot.tool = options.tool.empty() ? tip->name : options.tool;
  const urdf::LinkConstSharedPtr tool = find_link(model, robot.tool, at.at("tool"));
  const auto tool_at = poses.find(tool.get());
  if (tool_at == poses.end())
    at.at("tool").fail("must be fixed to the last moving link " + in_quotes(joints.back().joint.link) +
                           " (through fixed joints only)",
                       in_quotes(robot.tool));
  chain.tool = tool_at->second;
  for (const auto& entry : model.links_)
    if (!in_chain.count(entry.first)) robot.left_out.push_back(entry.first);

  const int n = static_cast<int>(joints.size());
  if (n > kMaxJoints)
    (at / "joints").fail("a chain has 1 to " + std::to_string(kMaxJoints) + " moving joints", std::to_string(n));
  ChainLimits& lim = robot.limits;
  ChainFriction& fr = robot.friction;
  for (VecN* v : {&lim.position_min, &lim.position_max, &lim.velocity, &lim.effort, &fr.viscous, &fr.coulomb})
    v->resize(n);
  for (int k = 0; k < n; ++k) {
    const MovingJoint& m = joints[static_cast<std::size_t>(k)];
    chain.joints.push_back(m.joint);
    lim.position_min[k] = m.lower;
    lim.position_max[k] = m.upper;
    lim.velocity[k] = m.velocity;
    lim.effort[k] = m.effort;
    fr.viscous[k] = m.damping;
    fr.coulomb[k] = m.friction;
  }
  chain.validate(at);
  lim.validate(chain, at);
  fr.validate(chain, at);
  return robot;
}

}  // namespace smctune
