// Every URDF arm the project ships (data/robots/*.urdf, whatever files are there) and the test
// URDFs (tests/urdf/*.urdf), loaded by load_urdf and run through the generic chain kernels, against
// two engines that read the same file themselves (issue #20, "How good it must be"; docs/URDF_REFS.md):
//  * Orocos KDL as kdl_parser builds it: kdl_parser::treeFromFile, then Tree::getChain(base, tool),
//    with the rigid bodies that hang off the chain through fixed joints (a camera, a flange beyond
//    the tool) added to their parent segment by KDL's own Frame * RigidBodyInertia and +, because
//    getChain keeps only the base-to-tool path. Checked: M, C dq, G, RNEA, forward dynamics, the
//    tool pose and the Jacobian, tolerance 1e-12. Where every moving joint of the tree is on the
//    chain, KDL's tree solvers (TreeIdSolver_RNE, TreeFkSolverPos_recursive, TreeJntToJacSolver) on
//    kdl_parser's whole tree are a second KDL reference that needs no such folding.
//  * MuJoCo 2.2.2's URDF import (mj_loadXML on the file with a <mujoco><compiler/></mujoco> element
//    added), four ways: fixed bodies fused by MuJoCo (fusestatic="true") or kept as welded bodies
//    ("false"), each on the file as it is and on a copy with every inertial in its principal axes
//    (computed here in double precision and checked against the file's tensor). Checked: M
//    (mj_fullM), qfrc_bias = C dq + G, qacc = forward dynamics, every link frame and the tool
//    frame, tolerance 1e-7 -- except forward dynamics of the three imports in which MuJoCo
//    diagonalises full tensors itself (the file as it is, or any fused body): its eigenvectors are
//    off by up to 6.5e-7 relative in the tensor (printed), which M's conditioning turns into up to
//    6.6e-7 in qacc, so those are measured and printed, not held to the bar (docs/URDF_REFS.md).
// Each file is checked with the loader's default tool (the tip) and with every leaf link fixed to
// the tip as the tool. States: 200 per case, seeded, q uniform within the joint limits ([-pi, pi]
// for a continuous joint). Error measure: max |ours - ref| / max(1, max |ref|) per quantity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/tree.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treeidsolver_recursive_newton_euler.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <mujoco/mujoco.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include "kdl_chain.hpp"
#include "smctune/catalogue.hpp"
#include "kdl_urdf.hpp"
#include "smctune/chain.hpp"
#include "smctune/files.hpp"
#include "smctune/urdf.hpp"

namespace smctune {
namespace {

constexpr double kKdlTol = 1e-12;     // issue #20: KDL from kdl_parser
constexpr double kMujocoTol = 1e-7;   // issue #20: MuJoCo on the same URDF
constexpr int kStates = 200;          // per case (the issue asks for >= 100)

template <class A, class B>
double rel_err(const Eigen::MatrixBase<A>& ours, const Eigen::MatrixBase<B>& ref) {
  return (ours - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

// ---- the cases ---------------------------------------------------------------------------------

/// Every .urdf file of `dir`, sorted (a file added there is checked without editing the test).
std::vector<std::string> urdf_files(const std::string& dir) {
  std::vector<std::string> paths;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".urdf") paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}

/// One arm to check: a file and the tool link (empty: the loader's default, the tip).
struct Case {
  std::string path;
  std::string tool;
  std::string label() const {
    return std::filesystem::path(path).filename().string() + " tool " + (tool.empty() ? "(tip)" : tool);
  }
};

/// The leaf links reachable from `link` through fixed joints only (urdfdom's tree, not the loader).
void fixed_leaves(const urdf::Link& link, std::vector<std::string>& out, bool top = true) {
  bool leaf = true;
  for (const urdf::LinkSharedPtr& c : link.child_links)
    if (c->parent_joint->type == urdf::Joint::FIXED) {
      leaf = false;
      fixed_leaves(*c, out, false);
    }
  if (leaf && !top && link.child_links.empty()) out.push_back(link.name);
}

/// For every shipped and test URDF: the default tool, and each leaf fixed to the tip as the tool.
std::vector<Case> cases() {
  std::vector<std::string> paths = urdf_files(data_dir() + "/robots");
  const std::vector<std::string> test = urdf_files(SMCTUNE_TEST_URDF_DIR);
  paths.insert(paths.end(), test.begin(), test.end());
  std::vector<Case> out;
  for (const std::string& path : paths) {
    out.push_back({path, ""});
    const UrdfRobot robot = load_urdf(path);
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
    if (!model) ADD_FAILURE() << path << ": urdfdom did not parse it";
    if (!model) continue;
    std::vector<std::string> leaves;
    fixed_leaves(*model->getLink(robot.tip), leaves);
    for (const std::string& leaf : leaves) out.push_back({path, leaf});
  }
  return out;
}

UrdfRobot load(const Case& c) {
  UrdfOptions o;
  o.tool = c.tool;
  return load_urdf(c.path, o);
}

/// Seeded random states within the joint limits.
struct States {
  std::vector<VecN> q, dq, qdd, tau;
  States(const UrdfRobot& robot, int count, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    const int n = robot.chain.dof();
    for (int s = 0; s < count; ++s) {
      VecN a(n), b(n), c(n), d(n);
      for (int i = 0; i < n; ++i) {
        const double lo = robot.limits.position_min[i], hi = robot.limits.position_max[i];
        a[i] = std::isfinite(lo) && std::isfinite(hi) ? uniform(rng, lo, hi) : uniform(rng, -kPi, kPi);
        b[i] = uniform(rng, -2, 2);
        c[i] = uniform(rng, -5, 5);
        d[i] = uniform(rng, -20, 20);
      }
      q.push_back(a);
      dq.push_back(b);
      qdd.push_back(c);
      tau.push_back(d);
    }
  }
};

/// The worst error of one quantity over the states, with the state where it occurred.
struct Worst {
  const char* what;
  double err = 0;
  int state = -1;
  void record(double e, int s) {
    if (!(e <= err)) {  // a NaN is recorded, and fails
      err = e;
      state = s;
    }
  }
};

/// Prints each worst and checks it against `tol`, except the quantity named `unchecked` (printed
/// as measured only).
void report(const std::string& label, const std::string& engine, const std::vector<Worst>& worst, double tol,
            const std::string& unchecked = "") {
  for (const Worst& w : worst) {
    const bool check = w.what != unchecked;
    std::printf("[ refs     ] %-30s %-17s %-16s worst %.3e at state %d of %d (%s %.0e)\n", label.c_str(),
                engine.c_str(), w.what, w.err, w.state, kStates, check ? "tol" : "measured only; bar", tol);
    if (check) {
      EXPECT_LE(w.err, tol) << label << " vs " << engine << ": " << w.what << " at state " << w.state;
    }
  }
}

using kdl::from_kdl;  // kdl_chain.hpp

// ---- KDL from kdl_parser -------------------------------------------------------------------------

/// Compares the kernels with KDL's chain solvers on kdl_parser's chain; returns the worsts.
std::vector<Worst> against_kdl_chain(const UrdfRobot& robot, const KDL::Tree& tree, const States& st) {
  const KDL::Chain kc = kdl_chain(tree, robot.base, robot.tool);
  const int n = robot.chain.dof();
  EXPECT_EQ(kc.getNrOfJoints(), static_cast<unsigned>(n));
  const KDL::Vector g(robot.chain.gravity.x(), robot.chain.gravity.y(), robot.chain.gravity.z());
  KDL::ChainDynParam dyn(kc, g);
  KDL::ChainIdSolver_RNE id(kc, g);
  KDL::ChainFdSolver_RNE fd(kc, g);
  KDL::ChainFkSolverPos_recursive fk(kc);
  KDL::ChainJntToJacSolver jac(kc);
  const KDL::Wrenches none(kc.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray q(n), dq(n), qdd(n), tau(n), out(n);
  KDL::JntSpaceInertiaMatrix H(n);
  KDL::Jacobian J(n);
  KDL::Frame F;

  const ChainModel model(robot.chain);
  ChainWorkspace ws;
  std::vector<Worst> w = {{"mass matrix"}, {"C dq"},      {"G"},       {"inverse dynamics"},
                          {"forward dynamics"}, {"tool pose"}, {"Jacobian"}};
  for (int s = 0; s < static_cast<int>(st.q.size()); ++s) {
    q.data = st.q[s];
    dq.data = st.dq[s];
    qdd.data = st.qdd[s];
    tau.data = st.tau[s];
    EXPECT_GE(dyn.JntToMass(q, H), 0);
    w[0].record(rel_err(mass_matrix(model, ws, st.q[s]), H.data), s);
    EXPECT_GE(dyn.JntToCoriolis(q, dq, out), 0);
    w[1].record(rel_err(coriolis_torque(model, ws, st.q[s], st.dq[s]), out.data), s);
    EXPECT_GE(dyn.JntToGravity(q, out), 0);
    w[2].record(rel_err(gravity_torque(model, ws, st.q[s]), out.data), s);
    EXPECT_GE(id.CartToJnt(q, dq, qdd, none, out), 0);
    w[3].record(rel_err(inverse_dynamics(model, ws, st.q[s], st.dq[s], st.qdd[s]), out.data), s);
    EXPECT_GE(fd.CartToJnt(q, dq, tau, none, out), 0);
    w[4].record(rel_err(forward_dynamics(model, ws, st.q[s], st.dq[s], st.tau[s]), out.data), s);
    EXPECT_GE(fk.JntToCart(q, F), 0);
    w[5].record(rel_err(tool_pose(model, ws, st.q[s]).matrix(), from_kdl(F).matrix()), s);
    EXPECT_GE(jac.JntToJac(q, J), 0);  // reference point: the tool origin, base-frame axes (as ours)
    w[6].record(rel_err(geometric_jacobian(model, ws, st.q[s]), J.data), s);
  }
  return w;
}

/// Compares the kernels with KDL's tree solvers on kdl_parser's whole tree (no chain extraction,
/// no folding): M column by column and C dq from RNEA without gravity, G and RNEA with it, forward
/// dynamics by a Cholesky solve of that M. Only when every moving joint of the tree is on the chain
/// and the base is the root (otherwise the tree holds bodies the chain leaves out); returns no
/// worsts then.
std::vector<Worst> against_kdl_tree(const UrdfRobot& robot, const KDL::Tree& tree, const States& st) {
  const int n = robot.chain.dof();
  if (static_cast<int>(tree.getNrOfJoints()) != n || tree.getRootSegment()->first != robot.base) {
    std::printf("[ refs     ] %s: KDL's tree has joints or links off the chain, no tree reference\n",
                robot.chain.name.c_str());
    return {};
  }
  std::vector<int> index(static_cast<std::size_t>(n));  // chain joint k is tree joint index[k]
  for (int k = 0; k < n; ++k) index[static_cast<std::size_t>(k)] =
      static_cast<int>(GetTreeElementQNr(tree.getSegment(robot.chain.joints[static_cast<std::size_t>(k)].link)->second));
  auto to_tree = [&](const VecN& v) {
    KDL::JntArray a(static_cast<unsigned>(n));
    for (int k = 0; k < n; ++k) a(static_cast<unsigned>(index[static_cast<std::size_t>(k)])) = v[k];
    return a;
  };
  auto from_tree = [&](const KDL::JntArray& a) {
    VecN v(n);
    for (int k = 0; k < n; ++k) v[k] = a(static_cast<unsigned>(index[static_cast<std::size_t>(k)]));
    return v;
  };
  const KDL::Vector g(robot.chain.gravity.x(), robot.chain.gravity.y(), robot.chain.gravity.z());
  KDL::TreeIdSolver_RNE id(tree, g), id0(tree, KDL::Vector::Zero());
  KDL::TreeFkSolverPos_recursive fk(tree);
  KDL::TreeJntToJacSolver jac(tree);
  const KDL::WrenchMap none;
  KDL::JntArray out(static_cast<unsigned>(n));
  KDL::Jacobian J(static_cast<unsigned>(n));
  KDL::Frame F;
  const VecN zero = VecN::Zero(n);

  const ChainModel model(robot.chain);
  ChainWorkspace ws;
  std::vector<Worst> w = {{"mass matrix"}, {"C dq"},      {"G"},       {"inverse dynamics"},
                          {"forward dynamics"}, {"tool pose"}, {"Jacobian"}};
  for (int s = 0; s < static_cast<int>(st.q.size()); ++s) {
    const KDL::JntArray q = to_tree(st.q[s]), dq = to_tree(st.dq[s]), qdd = to_tree(st.qdd[s]);
    MatN M(n, n);
    for (int c = 0; c < n; ++c) {
      EXPECT_GE(id0.CartToJnt(q, to_tree(zero), to_tree(VecN::Unit(n, c)), none, out), 0);
      M.col(c) = from_tree(out);
    }
    w[0].record(rel_err(mass_matrix(model, ws, st.q[s]), M), s);
    EXPECT_GE(id0.CartToJnt(q, dq, to_tree(zero), none, out), 0);
    const VecN c = from_tree(out);
    w[1].record(rel_err(coriolis_torque(model, ws, st.q[s], st.dq[s]), c), s);
    EXPECT_GE(id.CartToJnt(q, to_tree(zero), to_tree(zero), none, out), 0);
    const VecN gq = from_tree(out);
    w[2].record(rel_err(gravity_torque(model, ws, st.q[s]), gq), s);
    EXPECT_GE(id.CartToJnt(q, dq, qdd, none, out), 0);
    w[3].record(rel_err(inverse_dynamics(model, ws, st.q[s], st.dq[s], st.qdd[s]), from_tree(out)), s);
    const VecN a = Eigen::LLT<MatN>(M).solve(st.tau[s] - c - gq);
    w[4].record(rel_err(forward_dynamics(model, ws, st.q[s], st.dq[s], st.tau[s]), a), s);
    EXPECT_GE(fk.JntToCart(q, F, robot.tool), 0);
    w[5].record(rel_err(tool_pose(model, ws, st.q[s]).matrix(), from_kdl(F).matrix()), s);
    EXPECT_GE(jac.JntToJac(q, J, robot.tool), 0);
    JacobianN Jc(6, n);
    for (int k = 0; k < n; ++k) Jc.col(k) = J.data.col(index[static_cast<std::size_t>(k)]);
    w[6].record(rel_err(geometric_jacobian(model, ws, st.q[s]), Jc), s);
  }
  return w;
}

TEST(urdf_refs, EveryUrdfArmAgreesWithKdlBuiltByKdlParserFromTheSameFile) {
  int checked = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.label());
    const UrdfRobot robot = load(c);
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromFile(c.path, tree)) << c.path;
    const States st(robot, kStates, 2026);
    report(c.label(), "KDL chain", against_kdl_chain(robot, tree, st), kKdlTol);
    report(c.label(), "KDL tree", against_kdl_tree(robot, tree, st), kKdlTol);
    ++checked;
  }
  EXPECT_GE(checked, 3);  // the Panda and the two test files, at least
}

// ---- MuJoCo on the same URDF -----------------------------------------------------------------------

/// The compiler settings for MuJoCo's URDF import (docs/URDF_REFS.md): explicit inertials only, no
/// rebalancing, bounds or rescaling, no visual or collision geometry; fixed bodies fused by MuJoCo
/// or kept.
std::string compiler_element(bool fusestatic) {
  return std::string("<mujoco><compiler discardvisual=\"true\" fusestatic=\"") + (fusestatic ? "true" : "false") +
         "\" inertiafromgeom=\"false\" balanceinertia=\"false\" boundmass=\"0\" boundinertia=\"0\" "
         "settotalmass=\"-1\" strippath=\"true\"/></mujoco>";
}

/// The URDF text with `extra` inserted right after the <robot ...> start tag (comments skipped).
std::string with_mujoco_element(const std::string& xml, const std::string& extra) {
  std::size_t at = 0;
  for (;;) {
    const std::size_t tag = xml.find('<', at);
    if (tag == std::string::npos) return "";
    if (xml.compare(tag, 4, "<!--") == 0) {
      at = xml.find("-->", tag);
      if (at == std::string::npos) return "";
      continue;
    }
    if (xml.compare(tag, 6, "<robot") == 0 && (xml[tag + 6] == ' ' || xml[tag + 6] == '>' || xml[tag + 6] == '\n')) {
      const std::size_t end = xml.find('>', tag);
      return xml.substr(0, end + 1) + extra + xml.substr(end + 1);
    }
    at = tag + 1;
  }
}

/// The rpy triple of a rotation (URDF's Rz(yaw) Ry(pitch) Rx(roll)); at pitch = +-pi/2, roll = 0.
Vec3 rpy_of(const Mat3& R) {
  const double c = std::hypot(R(0, 0), R(1, 0));
  if (c < 1e-12) return Vec3(0, std::atan2(-R(2, 0), c), std::atan2(-R(0, 1), R(1, 1)));
  return Vec3(std::atan2(R(2, 1), R(2, 2)), std::atan2(-R(2, 0), c), std::atan2(R(1, 0), R(0, 0)));
}

std::string num17(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// The URDF text with every <inertial> given in its principal axes, computed here in double
/// precision: origin rpy turned onto the eigenvectors, the tensor diagonal. The same bodies; MuJoCo
/// then takes each tensor as given instead of diagonalising it itself. Each rewritten tensor is
/// checked to equal the original (in the link frame) to `worst` (returned). Empty if not XML.
std::string in_principal_axes(const std::string& xml, double& worst) {
  worst = 0;
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS || !doc.FirstChildElement("robot")) return "";
  auto vec3 = [](const tinyxml2::XMLElement* e, const char* name) {
    Vec3 v = Vec3::Zero();
    const char* text = e ? e->Attribute(name) : nullptr;
    if (text) std::sscanf(text, "%lf %lf %lf", &v[0], &v[1], &v[2]);
    return v;
  };
  for (tinyxml2::XMLElement* link = doc.FirstChildElement("robot")->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    tinyxml2::XMLElement* inertial = link->FirstChildElement("inertial");
    tinyxml2::XMLElement* inertia = inertial ? inertial->FirstChildElement("inertia") : nullptr;
    if (!inertia) continue;
    tinyxml2::XMLElement* origin = inertial->FirstChildElement("origin");
    if (!origin) origin = inertial->InsertNewChildElement("origin");
    const Vec3 rpy = vec3(origin, "rpy");
    const Mat3 R0 = rpy_rotation(rpy[0], rpy[1], rpy[2]);
    auto a = [&](const char* n) { return inertia->DoubleAttribute(n, 0.0); };
    const Mat3 I = (Mat3() << a("ixx"), a("ixy"), a("ixz"), a("ixy"), a("iyy"), a("iyz"), a("ixz"), a("iyz"), a("izz")).finished();
    const Eigen::SelfAdjointEigenSolver<Mat3> es(I);
    Mat3 V = es.eigenvectors();
    if (V.determinant() < 0) V.col(2) = -V.col(2);
    const Vec3 e = es.eigenvalues();
    const Vec3 turned = rpy_of(R0 * V);
    const Mat3 R = rpy_rotation(turned[0], turned[1], turned[2]);
    const Mat3 before = R0 * I * R0.transpose(), after = R * e.asDiagonal() * R.transpose();
    worst = std::max(worst, (after - before).cwiseAbs().maxCoeff() / before.cwiseAbs().maxCoeff());
    origin->SetAttribute("rpy", (num17(turned[0]) + " " + num17(turned[1]) + " " + num17(turned[2])).c_str());
    const char* names[] = {"ixx", "iyy", "izz"};
    for (int k = 0; k < 3; ++k) inertia->SetAttribute(names[k], num17(e[k]).c_str());
    for (const char* n : {"ixy", "ixz", "iyz"}) inertia->SetAttribute(n, "0");
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

/// A MuJoCo model compiled from a URDF text in memory (a virtual file), with its data.
class MujocoUrdf {
 public:
  MujocoUrdf(const std::string& urdf, const std::string& name) {
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    const std::string file = name + ".urdf";
    EXPECT_EQ(mj_makeEmptyFileVFS(&vfs, file.c_str(), static_cast<int>(urdf.size())), 0);
    std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, file.c_str())], urdf.data(), urdf.size());
    char error[1000] = "";
    m_ = mj_loadXML(file.c_str(), &vfs, error, sizeof error);
    mj_deleteVFS(&vfs);
    error_ = error;
    if (m_) d_ = mj_makeData(m_);
  }
  ~MujocoUrdf() {
    if (d_) mj_deleteData(d_);
    if (m_) mj_deleteModel(m_);
  }
  MujocoUrdf(const MujocoUrdf&) = delete;
  MujocoUrdf& operator=(const MujocoUrdf&) = delete;
  mjModel* m() const { return m_; }
  mjData* d() const { return d_; }
  const std::string& error() const { return error_; }  ///< the compiler's message (errors and warnings)

 private:
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::string error_;
};

/// The rotation and position of MuJoCo body `b` in the world frame (xmat is row-major).
Pose body_pose(const mjData* d, int b) {
  Pose T = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = d->xmat[9 * b + 3 * r + c];
    T.translation()[r] = d->xpos[3 * b + r];
  }
  return T;
}

/// How the file is handed to MuJoCo.
struct MujocoImport {
  bool fusestatic;      ///< MuJoCo fuses bodies fixed to their parent (else: welded bodies)
  bool principal_axes;  ///< a copy with every inertial in principal axes (in_principal_axes)
  std::string name() const {
    return std::string("MuJoCo ") + (fusestatic ? "fused" : "welded") + (principal_axes ? "/PA" : "");
  }
};

/// Compares the kernels with MuJoCo's import of the file; returns the worsts.
std::vector<Worst> against_mujoco(const Case& cs, const UrdfRobot& robot, const MujocoImport& how, const States& st) {
  std::string xml = read_text_file(cs.path);
  if (how.principal_axes) {
    double rewrite = 0;
    xml = in_principal_axes(xml, rewrite);
    EXPECT_LE(rewrite, 1e-14) << cs.path << ": the tensors in principal axes differ from the file's";  // a few ulps
  }
  xml = with_mujoco_element(xml, compiler_element(how.fusestatic));
  EXPECT_FALSE(xml.empty()) << cs.path << ": no <robot> element";
  const MujocoUrdf mj(xml, robot.name);
  EXPECT_NE(mj.m(), nullptr) << cs.path << ": " << mj.error();
  if (!mj.m()) return {};
  EXPECT_EQ(mj.error(), "") << cs.path << ": MuJoCo's compiler warned";
  mjModel* m = mj.m();
  mjData* d = mj.d();
  const int n = robot.chain.dof();
  EXPECT_EQ(m->nv, n);
  EXPECT_EQ(m->nu, 0);  // no actuators: a URDF's <transmission> is not imported, so no servos
  if (m->nv != n) return {};

  // joint k of the chain is MuJoCo's joint of the same name; MuJoCo read what the loader read
  std::vector<int> qpos(static_cast<std::size_t>(n)), dof(static_cast<std::size_t>(n)), body(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const ChainJoint& J = robot.chain.joints[static_cast<std::size_t>(k)];
    const int j = mj_name2id(m, mjOBJ_JOINT, J.name.c_str());
    EXPECT_GE(j, 0) << J.name;
    if (j < 0) return {};
    qpos[static_cast<std::size_t>(k)] = m->jnt_qposadr[j];
    dof[static_cast<std::size_t>(k)] = m->jnt_dofadr[j];
    body[static_cast<std::size_t>(k)] = mj_name2id(m, mjOBJ_BODY, J.link.c_str());
    EXPECT_EQ(m->jnt_type[j], J.type == JointType::revolute ? mjJNT_HINGE : mjJNT_SLIDE) << J.name;
    EXPECT_GE(body[static_cast<std::size_t>(k)], 0) << J.link;
    EXPECT_EQ(m->dof_damping[dof[static_cast<std::size_t>(k)]], robot.friction.viscous[k]) << J.name;
    EXPECT_EQ(m->dof_frictionloss[dof[static_cast<std::size_t>(k)]], robot.friction.coulomb[k]) << J.name;
    if (std::isfinite(robot.limits.position_min[k])) {
      EXPECT_EQ(m->jnt_range[2 * j], robot.limits.position_min[k]) << J.name;
      EXPECT_EQ(m->jnt_range[2 * j + 1], robot.limits.position_max[k]) << J.name;
    }
  }
  const int tool = mj_name2id(m, mjOBJ_BODY, robot.tool.c_str());  // fused away with fusestatic
  if (!how.fusestatic) {  // each body is one URDF link: MuJoCo's tensor (iquat, inertia) against the file's
    const urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(read_text_file(cs.path));
    double e = 0;
    for (int b = 1; u && b < m->nbody; ++b) {
      const urdf::LinkConstSharedPtr link = u->getLink(mj_id2name(m, mjOBJ_BODY, b));
      if (!link || !link->inertial || link->inertial->mass == 0) continue;
      const urdf::Inertial& i = *link->inertial;
      const urdf::Rotation& r = i.origin.rotation;
      const Mat3 R0 = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
      const Mat3 I = (Mat3() << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz).finished();
      const Mat3 Rm = Eigen::Quaterniond(m->body_iquat[4 * b], m->body_iquat[4 * b + 1], m->body_iquat[4 * b + 2],
                                         m->body_iquat[4 * b + 3]).toRotationMatrix();
      const Vec3 moments(m->body_inertia + 3 * b);
      const Mat3 file = R0 * I * R0.transpose(), imported = Rm * moments.asDiagonal() * Rm.transpose();
      e = std::max(e, (imported - file).cwiseAbs().maxCoeff() / file.cwiseAbs().maxCoeff());
    }
    std::printf("[ refs     ] %-30s %-17s tensors in the link frames vs the file's: worst %.3e relative\n",
                cs.label().c_str(), how.name().c_str(), e);
  }
  // rigid-body dynamics only, as the chain has it: the chain's armature (URDF has none: 0), no
  // damping or friction loss (the loader keeps those in ChainFriction, outside the kernels), no
  // constraints (limits, contacts), the chain's gravity
  for (int k = 0; k < n; ++k) {
    const int v = dof[static_cast<std::size_t>(k)];
    m->dof_armature[v] = robot.chain.joints[static_cast<std::size_t>(k)].armature;
    m->dof_damping[v] = 0;
    m->dof_frictionloss[v] = 0;
  }
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_FRICTIONLOSS;
  for (int i = 0; i < 3; ++i) m->opt.gravity[i] = robot.chain.gravity[i];

  const ChainModel model(robot.chain);
  ChainWorkspace ws;
  ChainFrames frames;
  std::vector<double> full(static_cast<std::size_t>(n * n));
  std::vector<Worst> w = {{"mass matrix"}, {"C dq + G"}, {"forward dynamics"}, {"link frames"}, {"tool pose"}};
  for (int s = 0; s < static_cast<int>(st.q.size()); ++s) {
    mj_resetData(m, d);
    for (int k = 0; k < n; ++k) {
      d->qpos[qpos[static_cast<std::size_t>(k)]] = st.q[s][k];
      d->qvel[dof[static_cast<std::size_t>(k)]] = st.dq[s][k];
      d->qfrc_applied[dof[static_cast<std::size_t>(k)]] = st.tau[s][k];
    }
    mj_forward(m, d);
    EXPECT_EQ(d->nefc, 0);
    mj_fullM(m, full.data(), d->qM);
    MatN M(n, n);
    VecN bias(n), qacc(n), passive(n);
    for (int r = 0; r < n; ++r) {
      const int vr = dof[static_cast<std::size_t>(r)];
      for (int c = 0; c < n; ++c) M(r, c) = full[static_cast<std::size_t>(vr * n + dof[static_cast<std::size_t>(c)])];
      bias[r] = d->qfrc_bias[vr];
      qacc[r] = d->qacc[vr];
      passive[r] = d->qfrc_passive[vr];
    }
    EXPECT_EQ(passive.cwiseAbs().maxCoeff(), 0);
    w[0].record(rel_err(mass_matrix(model, ws, st.q[s]), M), s);
    w[1].record(rel_err(nonlinear_effects(model, ws, st.q[s], st.dq[s]), bias), s);
    w[2].record(rel_err(forward_dynamics(model, ws, st.q[s], st.dq[s], st.tau[s]), qacc), s);
    forward_kinematics(model, ws, st.q[s], frames);
    double e = 0;
    for (int k = 0; k < n; ++k)
      e = std::max(e, rel_err(frames.links[static_cast<std::size_t>(k)].matrix(),
                              body_pose(d, body[static_cast<std::size_t>(k)]).matrix()));
    w[3].record(e, s);
    if (tool >= 0) w[4].record(rel_err(frames.tool.matrix(), body_pose(d, tool).matrix()), s);
  }
  if (tool < 0) w.pop_back();  // the tool link was fused into its moving body
  return w;
}

TEST(urdf_refs, EveryUrdfArmAgreesWithMujocoLoadingTheSameFile) {
  int checked = 0;
  for (const Case& c : cases())
    for (const MujocoImport how : {MujocoImport{true, false}, MujocoImport{false, false}, MujocoImport{true, true},
                                   MujocoImport{false, true}}) {
      SCOPED_TRACE(c.label());
      const UrdfRobot robot = load(c);
      const States st(robot, kStates, 2027);
      // the file as it is: MuJoCo diagonalises full tensors (and those it combines when fusing) itself,
      // to its own tolerance; forward dynamics amplifies that by M's conditioning (docs/URDF_REFS.md)
      const bool exact = how.principal_axes && !how.fusestatic;
      report(c.label(), how.name(), against_mujoco(c, robot, how, st), kMujocoTol, exact ? "" : "forward dynamics");
      ++checked;
    }
  EXPECT_GE(checked, 6);
}

TEST(urdf_refs, TheMujocoElementGoesAfterTheRobotStartTagNotIntoAComment) {
  EXPECT_EQ(with_mujoco_element("<?xml version='1.0'?><!-- <robot x> --><robot name='a'><link/></robot>", "<m/>"),
            "<?xml version='1.0'?><!-- <robot x> --><robot name='a'><m/><link/></robot>");
  EXPECT_EQ(with_mujoco_element("<robots/>", "<m/>"), "");
}

}  // namespace
}  // namespace smctune
