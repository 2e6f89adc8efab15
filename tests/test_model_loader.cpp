// The parameter-file loader: the shipped sets load, and every rejection names file, field and value.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/experiment.hpp"
#include "smctune/json_io.hpp"
#include "smctune/model.hpp"
#include "smctune/simulate.hpp"

using namespace smctune;
using nlohmann::json;

namespace {

json paper_doc() { return read_json_file(data_dir() + "/robots/paper.json"); }

/// Writes `doc` to a temporary file, loads it, and returns the error message ("" if it loaded).
std::string load_error(const json& doc, const std::string& text = "") {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("smctune_loader_" + std::to_string(::getpid()) +
                                                 ".json"))
          .string();
  {
    std::ofstream out(path);
    out << (text.empty() ? doc.dump(1) : text);
  }
  std::string msg;
  try {
    resolve_robot_params(path);
  } catch (const InputError& e) {
    msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << "message names the file: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is one line: " << msg;
  }
  std::filesystem::remove(path);
  return msg;
}

void expect_rejected(const json& doc, const std::string& field, const std::string& value) {
  const std::string msg = load_error(doc);
  ASSERT_FALSE(msg.empty()) << "accepted a bad file; expected an error on " << field;
  EXPECT_NE(msg.find(field), std::string::npos) << msg;
  EXPECT_NE(msg.find(value), std::string::npos) << msg;
}

}  // namespace

TEST(Loader, ShippedParameterSetsLoadAndDifferOnlyInLinkThreeCom) {
  const RobotParams paper = resolve_robot_params("paper");
  const RobotParams official = resolve_robot_params("ur-official");
  EXPECT_EQ(paper.name, "paper");
  EXPECT_EQ(official.name, "ur-official");
  EXPECT_FALSE(paper.provenance.empty());
  for (int i = 0; i < kDof; ++i) {
    EXPECT_EQ(paper.links[i].mass, official.links[i].mass);
    if (i != 2) {
      EXPECT_EQ(paper.links[i].com, official.links[i].com);
    }
  }
  EXPECT_DOUBLE_EQ(paper.links[2].com.x(), 0.11993);
  EXPECT_DOUBLE_EQ(official.links[2].com.x(), 0.15);
}

TEST(Loader, EveryShippedParameterSetLoadsUnderItsFileName) {
  // every file in data/robots/, listed (a new set is covered by adding its file)
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(data_dir() + "/robots"))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  EXPECT_GE(names.size(), 6u);
  for (const std::string& n : names) {
    SCOPED_TRACE(n);
    const RobotParams p = resolve_robot_params(n);
    EXPECT_EQ(p.name, n) << "a set's name is its file name, so --params <name> finds it";
    EXPECT_FALSE(p.provenance.empty());
    EXPECT_EQ(to_json(robot_params_from_json(to_json(p), n)), to_json(p));
    EXPECT_NO_THROW(RobotModel{p});
  }
}

TEST(Loader, UrSetsCarryThePublishedTables) {
  // spot values of Universal Robots' DH tables and of the ROS 2 description's joint limits
  // (docs/MODEL.md, one section per set)
  struct Expect {
    const char* name;
    double d1, a2, a3, d4, d5, d6;
    std::array<double, 6> mass;
    Vec3 com2, com3;
    std::array<double, 6> torque;
    double v1;  // velocity limit of joints 1 and 2 [deg/s]
    double v4;  // velocity limit of joint 4 [deg/s]
  };
  const Expect sets[] = {
      {"ur3", 0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819, {2, 3.42, 1.26, 0.8, 0.8, 0.35},
       Vec3(0.13, 0, 0.1157), Vec3(0.05, 0, 0.0238), {56, 56, 28, 12, 12, 12}, 180, 360},
      {"ur5e", 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996, {3.761, 8.058, 2.846, 1.37, 1.3, 0.365},
       Vec3(0.2125, 0, 0.11336), Vec3(0.15, 0, 0.0265), {150, 150, 150, 28, 28, 28}, 180, 180},
      {"ur10", 0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922, {7.1, 12.7, 4.27, 2, 2, 0.365},
       Vec3(0.38, 0, 0.158), Vec3(0.24, 0, 0.068), {330, 330, 150, 56, 56, 56}, 120, 180},
      {"ur10e", 0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655,
       {7.369, 13.051, 3.989, 2.1, 1.98, 0.615}, Vec3(0.38, 0, 0.158), Vec3(0.24, 0, 0.068),
       {330, 330, 150, 54, 54, 54}, 120, 180},
  };
  for (const Expect& x : sets) {
    SCOPED_TRACE(x.name);
    const RobotParams p = resolve_robot_params(x.name);
    const double d[6] = {x.d1, 0, 0, x.d4, x.d5, x.d6}, a[6] = {0, x.a2, x.a3, 0, 0, 0};
    const double alpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
    for (int i = 0; i < kDof; ++i) {
      EXPECT_EQ(p.links[i].d, d[i]);
      EXPECT_EQ(p.links[i].a, a[i]);
      EXPECT_EQ(p.links[i].alpha, alpha[i]);
      EXPECT_EQ(p.links[i].mass, x.mass[i]);
      EXPECT_EQ(p.torque_limit[i], x.torque[i]);
      EXPECT_EQ(p.position_min[i], -kPi);
      EXPECT_EQ(p.position_max[i], kPi);
      EXPECT_EQ(p.armature[i], 0);
    }
    EXPECT_EQ(p.links[1].com, x.com2);
    EXPECT_EQ(p.links[2].com, x.com3);
    EXPECT_DOUBLE_EQ(p.velocity_limit[0], x.v1 * kPi / 180);
    EXPECT_DOUBLE_EQ(p.velocity_limit[1], x.v1 * kPi / 180);
    EXPECT_DOUBLE_EQ(p.velocity_limit[2], kPi);
    for (int i = 3; i < kDof; ++i) EXPECT_DOUBLE_EQ(p.velocity_limit[i], x.v4 * kPi / 180);
    EXPECT_EQ(p.payload.mass, 0);
    EXPECT_EQ(p.gravity, Vec3(0, 0, -9.81));
  }
}

TEST(Loader, SavedParametersLoadBackIdentically) {
  const RobotParams p = resolve_robot_params("paper");
  const RobotParams q = robot_params_from_json(to_json(p), "round trip");
  EXPECT_EQ(to_json(p), to_json(q));
}

TEST(Loader, UnknownParameterSetNameListsTheShippedOnes) {
  try {
    resolve_robot_params("ur55");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ur55"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ur-official"), std::string::npos);
  }
}

// A name the file system refuses (longer than NAME_MAX, 255 bytes) is an unknown name like any
// other: an InputError, not std::filesystem's error escaping the reader (found by fuzzing, issue 18).
TEST(Loader, ANameTooLongForTheFileSystemIsAnUnknownName) {
  const std::string name(300, 'a');
  for (const DataKind kind : {DataKind::robot, DataKind::experiment, DataKind::loop, DataKind::gains, DataKind::job,
                              DataKind::robustness}) {
    try {
      shipped_catalogue().document(kind, name);
      ADD_FAILURE() << folder_name(kind) << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(std::string("unknown ") + noun(kind) + " \"" + name + "\" (shipped: ", 0), 0u)
          << e.what();
    }
  }
  EXPECT_THROW(load_experiment(name), InputError);
}

TEST(Loader, RejectsWrongArraySize) {
  json d = paper_doc();
  d["dh"]["d"].erase(5);
  expect_rejected(d, "dh.d", "an array of 5");
  d = paper_doc();
  d["links"][3]["com"].push_back(0.0);
  expect_rejected(d, "links[3].com", "an array of 4");
  d = paper_doc();
  d["links"].erase(0);
  expect_rejected(d, "links", "an array of 5");
}

TEST(Loader, RejectsNonFiniteAndNonNumericValues) {
  const std::string text = paper_doc().dump(1);
  const std::string bad = std::regex_replace(text, std::regex("\"mass\": 8.393"), "\"mass\": 1e999");
  ASSERT_NE(bad, text);
  // JSON has no NaN or infinity; a number beyond double range is rejected by the parser
  const std::string msg = load_error(json(), bad);
  EXPECT_NE(msg.find("1e999"), std::string::npos) << msg;
  // parameters built in code are validated too
  RobotParams p = resolve_robot_params("paper");
  p.links[3].com.y() = std::nan("");
  try {
    p.validate("code");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("links[3].com"), std::string::npos) << e.what();
  }
  json d = paper_doc();
  d["limits"]["torque"][2] = "150";
  expect_rejected(d, "limits.torque[2]", "\"150\"");
}

TEST(Loader, RejectsNonPositiveMass) {
  json d = paper_doc();
  d["links"][4]["mass"] = 0.0;
  expect_rejected(d, "links[4].mass", "got 0");
  d["links"][4]["mass"] = -1.2;
  expect_rejected(d, "links[4].mass", "-1.2");
}

TEST(Loader, RejectsInertiaThatIsNotSymmetric) {
  json d = paper_doc();
  d["links"][2]["inertia"][0][1] = 0.001;
  expect_rejected(d, "links[2].inertia", "symmetric");
}

TEST(Loader, RejectsInertiaThatIsNotPositiveDefinite) {
  json d = paper_doc();
  d["links"][0]["inertia"][1][1] = -0.01;
  expect_rejected(d, "links[0].inertia", "positive definite");
}

TEST(Loader, RejectsInertiaThatBreaksTheTriangleInequality) {
  json d = paper_doc();
  d["links"][5]["inertia"] = json::parse("[[1e-5, 0, 0], [0, 1e-5, 0], [0, 0, 1e-3]]");
  expect_rejected(d, "links[5].inertia", "triangle inequality");
}

TEST(Loader, RejectsUnknownKeysAtEveryLevel) {
  json d = paper_doc();
  d["gravty"] = {0, 0, -9.81};
  expect_rejected(d, "gravty", "unknown key");
  d = paper_doc();
  d["links"][1]["masss"] = 1.0;
  expect_rejected(d, "links[1].masss", "unknown key");
  d = paper_doc();
  d["limits"]["effort"] = 1.0;
  expect_rejected(d, "limits.effort", "unknown key");
}

TEST(Loader, RejectsMissingFieldsAndBadLimits) {
  json d = paper_doc();
  d["dh"].erase("alpha");
  expect_rejected(d, "dh.alpha", "required");
  d = paper_doc();
  d["limits"]["velocity"][0] = 0.0;
  expect_rejected(d, "limits.velocity[0]", "must be in (0, 1000]");
  d = paper_doc();
  d["limits"]["position_min"][3] = 4.0;
  expect_rejected(d, "limits.position_min[3]", "below");
  d = paper_doc();
  d["armature"][1] = -0.1;
  expect_rejected(d, "armature[1]", "-0.1");
  d = paper_doc();
  d["payload"]["mass"] = -2.0;
  expect_rejected(d, "payload.mass", "-2");
}

TEST(Loader, RejectsSyntaxErrorsAndMissingFiles) {
  const std::string msg = load_error(json(), "{ \"name\": \"paper\", ");
  EXPECT_NE(msg.find("invalid JSON"), std::string::npos) << msg;
  EXPECT_THROW(resolve_robot_params("/nonexistent/robot.json"), InputError);
}

TEST(Loader, JointFrictionIsOptionalValidatedAndRoundTrips) {
  const RobotParams shipped = resolve_robot_params("paper");
  EXPECT_FALSE(shipped.friction.any());
  EXPECT_FALSE(to_json(shipped).contains("friction")) << "written only when set";
  json d = paper_doc();
  d["friction"] = {{"viscous", {1, 2, 3, 0.5, 0.5, 0.1}}, {"coulomb", 0.3}, {"coulomb_velocity", 0.02}};
  EXPECT_EQ(load_error(d), "");
  const RobotParams p = robot_params_from_json(d, "friction");
  EXPECT_EQ(p.friction.viscous[2], 3);
  EXPECT_EQ(p.friction.coulomb[5], 0.3);
  EXPECT_EQ(to_json(robot_params_from_json(to_json(p), "round trip")), to_json(p));
  Vec6 dq;
  dq << 1, -1, 0, 2, -0.5, 1e-3;
  const Vec6 f = p.friction.torque(dq);
  for (int i = 0; i < kDof; ++i)
    EXPECT_DOUBLE_EQ(f[i], p.friction.viscous[i] * dq[i] + 0.3 * std::tanh(dq[i] / 0.02));
  d["friction"]["viscous"] = -1;
  expect_rejected(d, "friction.viscous[0]", "-1");
  d["friction"]["viscous"] = 0;
  d["friction"]["coulomb"] = {0, 0, 2e6, 0, 0, 0};
  expect_rejected(d, "friction.coulomb[2]", "2000000");
  d["friction"]["coulomb"] = 0;
  d["friction"]["coulomb_velocity"] = 0;
  expect_rejected(d, "friction.coulomb_velocity", "0");
  d["friction"] = {{"stiction", 1}};
  expect_rejected(d, "friction.stiction", "1");
}

// Issue 18: a parameter set without the UR structure as an experiment's controller model (whose
// closed-form inverse kinematics builds the reference) is an error naming the experiment file, the
// field and the robot file, when the experiment is read; as the plant it is fine (the dynamics
// have a general DH path).
TEST(Loader, ANonUrDhTableAsAnExperimentsModelNamesTheFileFieldAndParameterSet) {
  json robot = paper_doc();
  robot["name"] = "tilted";
  robot["dh"]["alpha"][3] = 1.2;  // not pi/2
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("smctune_nonur_" + std::to_string(::getpid()) + ".json")).string();
  {
    std::ofstream out(path);
    out << robot.dump(1);
  }
  EXPECT_FALSE(RobotModel(resolve_robot_params(path)).ur_structure());
  json exp = read_json_file(data_dir() + "/experiments/circle-uniform.json");
  exp["controller_model"] = {{"params", path}};
  std::string msg;
  try {
    experiment_from_json(exp, "exp.json");
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_EQ(msg.rfind("exp.json: controller_model.params: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("UR-type DH table"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(got \"" + path + "\")"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;

  json plant_only = read_json_file(data_dir() + "/experiments/circle-uniform.json");
  plant_only["plant"] = {{"params", path}};
  plant_only["reference"]["duration"] = 0.05;
  plant_only["metrics"]["steady_after"] = 0.01;
  const Experiment e = experiment_from_json(plant_only, "plant.json");
  EXPECT_NO_THROW(PreparedExperiment(e, "plant.json"));
  // a joint-space reference needs no inverse kinematics: the same table runs as the controller's model
  json joint_space = read_json_file(data_dir() + "/experiments/joint-sinusoid.json");
  joint_space["controller_model"] = {{"params", path}};
  joint_space["reference"]["duration"] = 0.05;
  joint_space["metrics"]["steady_after"] = 0.01;
  EXPECT_NO_THROW(PreparedExperiment(experiment_from_json(joint_space, "joint.json"), "joint.json"));
  std::filesystem::remove(path);
}

// Found by fuzzing (tests/fuzz/crashes/experiment): an experiment without "plant" or
// "controller_model" wrote the default model by name, and read back with the name resolved, so
// the second writing differed from the first. Every shipped experiment, with and without them,
// is now written, read and written again to the same document.
TEST(Loader, AWrittenExperimentReadsBackAsTheSameDocument) {
  for (const auto& entry : std::filesystem::directory_iterator(data_dir() + "/experiments")) {
    SCOPED_TRACE(entry.path().string());
    json doc = read_json_file(entry.path().string());
    // an experiment on a URDF arm gives the arm's joints: without its models it is the UR5's, and wrong
    const bool urdf_arm = doc.contains("plant") && doc["plant"]["params"].is_string() &&
                          !shipped_catalogue().urdf_file(doc["plant"]["params"]).empty();
    for (int without_models = 0; without_models < (urdf_arm ? 1 : 2); ++without_models) {
      if (without_models) {
        doc.erase("plant");
        doc.erase("controller_model");
      }
      const json first = to_json(experiment_from_json(doc, "e.json"));
      const json second = to_json(experiment_from_json(parse_json(first.dump(), "again.json"), "again.json"));
      EXPECT_EQ(first, second) << "without plant and controller model: " << without_models;
    }
  }
}
