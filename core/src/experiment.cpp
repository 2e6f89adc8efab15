#include "smctune/experiment.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
#include "smctune/fields.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/kinematics.hpp"
#include "smctune/mujoco.hpp"

namespace smctune {

using nlohmann::json;

// ---- model variations -------------------------------------------------------------------------

void UrdfSet::parse() { parsed = std::make_shared<const UrdfRobot>(parse_urdf(urdf, Where(name))); }

UrdfRobot UrdfSet::robot() const { return parsed ? *parsed : parse_urdf(urdf, Where(name)); }

RobotParams ModelSpec::resolve(const Where& at) const {
  (at / "mass_scale").check_range(mass_scale, 0, kMaxMassScale, true);
  if (urdf) (at / "params").fail("is a URDF arm, not a DH parameter set", "\"" + params + "\"");
  RobotParams p;
  if (set) {
    p = *set;
  } else {
    try {
      p = resolve_robot_params(params, catalogue(at));
    } catch (const InputError& e) {
      (at / "params").fail(e.what(), "\"" + params + "\"");
    }
  }
  for (LinkParams& L : p.links) {
    L.mass *= mass_scale;
    L.inertia *= mass_scale;
  }
  if (payload) p.payload = *payload;
  if (armature) p.armature = for_joints(*armature, kDof, at / "armature");
  if (friction)
    p.friction = JointFriction{for_joints(friction->viscous, kDof, at / "friction" / "viscous"),
                               for_joints(friction->coulomb, kDof, at / "friction" / "coulomb"), friction->coulomb_velocity};
  p.validate(at / "params");
  return p;
}

UrdfRobot ModelSpec::resolve_urdf(const Where& at) const {
  (at / "mass_scale").check_range(mass_scale, 0, kMaxMassScale, true);
  if (!urdf) (at / "params").fail("is a DH parameter set, not a URDF arm", "\"" + params + "\"");
  UrdfRobot robot = urdf->robot();
  const int n = robot.chain.dof();
  for (ChainJoint& j : robot.chain.joints) {
    j.inertial.mass *= mass_scale;
    j.inertial.inertia *= mass_scale;
  }
  if (payload) {
    payload->validate(at / "payload");
    add_payload(robot.chain, *payload);
  }
  if (armature) {
    const VecN a = for_joints(*armature, n, at / "armature");
    for (int k = 0; k < n; ++k) robot.chain.joints[static_cast<std::size_t>(k)].armature = a[k];
  }
  if (friction) {
    robot.friction.viscous = for_joints(friction->viscous, n, at / "friction" / "viscous");
    robot.friction.coulomb = for_joints(friction->coulomb, n, at / "friction" / "coulomb");
    robot.friction.coulomb_velocity = friction->coulomb_velocity;
  }
  const Where file(urdf->name);
  robot.chain.validate(file);
  robot.limits.validate(robot.chain, file);
  robot.friction.validate(robot.chain, file);
  return robot;
}

void FrictionSpec::validate(const Where& at) const {
  for (Eigen::Index i = 0; i < viscous.size(); ++i)
    (at / "viscous")[static_cast<std::size_t>(i)].check_range(viscous[i], 0, kMaxViscous);
  for (Eigen::Index i = 0; i < coulomb.size(); ++i)
    (at / "coulomb")[static_cast<std::size_t>(i)].check_range(coulomb[i], 0, kMaxTorque);
  (at / "coulomb_velocity").check_range(coulomb_velocity, 0, kMaxJointSpeed, true);
}

FrictionSpec FrictionSpec::of(const JointFriction& f) { return {f.viscous, f.coulomb, f.coulomb_velocity}; }
FrictionSpec FrictionSpec::of(const ChainFriction& f) { return {f.viscous, f.coulomb, f.coulomb_velocity}; }

void ModelSpec::validate(const Where& at) const {
  (at / "mass_scale").check_range(mass_scale, 0, kMaxMassScale, true);
  if (friction) friction->validate(at / "friction");
  if (engine == PlantEngine::mujoco) (at / "timestep").check_range(mujoco.timestep, 0, 1, true);
}

void read_value(const json& v, const Where& at,
                RobotSetField<std::string, std::optional<RobotParams>, std::optional<UrdfSet>> f) {
  f.set.reset();
  f.urdf.reset();
  if (v.is_object() && v.contains("urdf")) {  // a URDF arm written inline (a recorded experiment)
    UrdfSet u;
    read_fields(v, at, u, Presence::required);
    try {
      u.parse();
    } catch (const InputError& e) {
      at.fail(e.what(), "the URDF of \"" + u.name + "\"");
    }
    f.params = u.name;
    f.urdf = std::move(u);
    return;
  }
  if (v.is_string()) {
    const std::string name = v.get<std::string>();
    if (const std::string file = catalogue(at).urdf_file(name); !file.empty()) {
      f.params = name;
      try {
        f.urdf = UrdfSet{name, read_text_file(file), nullptr};
        f.urdf->parse();
      } catch (const InputError& e) {
        at.fail(e.what(), "\"" + name + "\"");
      }
      return;
    }
  }
  read_named_or_inline(v, at, f.params, f.set, robot_params_from_json, resolve_robot_params);
}

json write_value(RobotSetField<const std::string, const std::optional<RobotParams>, const std::optional<UrdfSet>> f) {
  if (f.urdf) return write_any(*f.urdf);
  return write_named_or_inline(f.params, f.set);
}

void read_value(const json& v, const Where& at, JointOverride<std::optional<VecN>> f) {
  VecN x;
  read_value(v, at, per_joint(x));
  f.value = x;
}

json write_value(JointOverride<const std::optional<VecN>> f) { return write_value(per_joint(*f.value)); }

void read_value(const json& v, const Where& at, PlantEngine& out) {
  std::string name;
  read_value(v, at, name);
  for (const EnumName<PlantEngine>& e : kPlantEngines)
    if (name == e.name) {
      out = e.value;
      return;
    }
  at.fail("unknown plant engine (valid: smctune, mujoco)", "\"" + name + "\"");
}

ModelSpec model_spec_from_json(const json& node, const Where& at, ModelSpec base) {
  read_fields(node, at, base);
  if (!base.set && !base.urdf)
    read_value(json(base.params), at / "params",
               RobotSetField<std::string, std::optional<RobotParams>, std::optional<UrdfSet>>{base.params, base.set, base.urdf});
  base.validate(at);
  return base;
}

json to_json(const ModelSpec& m) { return to_json_fields(m); }

// ---- experiment files -------------------------------------------------------------------------

namespace {
constexpr const char* kOnlyThePlant = "only the plant has an engine (the controller's model is ours)";
}  // namespace

void read_value(const json& v, const Where& at, ModelSpec& out) { out = model_spec_from_json(v, at, out); }
json write_value(const ModelSpec& spec) { return to_json(spec); }

Experiment experiment_from_json(const json& doc, const Where& at) {
  if (doc.is_object() && doc.contains("controller_model") && doc.at("controller_model").is_object())
    for (const char* key : {"engine", "integrator", "timestep"})  // before the plant's own message
      if (const json& cm = doc.at("controller_model"); cm.contains(key))
        (at / "controller_model" / key).fail(kOnlyThePlant, format_json(cm.at(key)));
  Experiment e;
  read_fields(doc, at, e);
  // a model the file leaves out is the default set, resolved as a named one is: the experiment
  // then writes (to_json) the parameters it ran with, and reads back as the same value
  if (!e.plant.set && !e.plant.urdf) e.plant = model_spec_from_json(json::object(), at / "plant", e.plant);
  if (!e.controller_model.set && !e.controller_model.urdf)
    e.controller_model = model_spec_from_json(json::object(), at / "controller_model", e.controller_model);
  // the initial error a file leaves out is the paper's on the arm's joints
  if (e.plant.urdf && !(doc.is_object() && doc.contains("initial_error")))
    e.initial_error = default_initial_error(e.plant.urdf->robot().chain.dof());
  e.validate(at);
  return e;
}

void Experiment::validate(const Where& at) const {
  check_file_name(name, at / "name");
  reference.validate(at / "reference");
  if (controller_model.engine != PlantEngine::smctune)
    (at / "controller_model" / "engine")
        .fail(kOnlyThePlant, std::string("\"") + to_string(controller_model.engine) + "\"");
  if (plant.is_urdf() != controller_model.is_urdf())
    (at / "controller_model" / "params")
        .fail(std::string("must be ") + (plant.is_urdf() ? "a URDF arm, as the plant is" : "a DH parameter set, as the plant is"),
              "\"" + controller_model.params + "\"");
  const int joints = plant.is_urdf() ? plant.resolve_urdf(at / "plant").chain.dof() : kDof;
  if (controller_model.is_urdf() && controller_model.resolve_urdf(at / "controller_model").chain.dof() != joints)
    (at / "controller_model" / "params")
        .fail("has another number of joints than the plant (" + std::to_string(joints) + ")",
              "\"" + controller_model.params + "\"");
  for_joints(initial_error, joints, at / "initial_error");
  if (reference.q_start.size() != joints)
    (at / "reference" / "q_start")
        .fail("must have " + std::to_string(joints) + " values, one per joint of the arm", format_values(reference.q_start));
  if (reference.joint_space) reference.joint_space->check_joints(joints, at / "reference" / "joint_space");
  if (loop) loop->check_joints(joints, at / "loop");
  // a Cartesian reference is solved by the UR closed-form inverse kinematics on the controller's
  // model: say so here, naming the field and the parameter set, not later inside the solver
  if (!reference.joint_space && !controller_model.is_urdf() && !has_ur_structure(RobotModel(controller_model.resolve(at / "controller_model"))))
    (at / "controller_model" / "params")
        .fail("the reference's closed-form inverse kinematics needs a UR-type DH table (alpha = "
              "pi/2, 0, 0, pi/2, -pi/2, 0; a1 = a4 = a5 = a6 = 0; d2 = d3 = 0; a2, a3, d6 nonzero), "
              "which this parameter set does not have",
              "\"" + controller_model.params + "\"");
  disturbance.validate(at / "disturbance");
  for (std::size_t i = 0; i < static_cast<std::size_t>(initial_error.size()); ++i)
    (at / "initial_error")[i].check_range(initial_error[static_cast<Eigen::Index>(i)], -kPi, kPi);
  sim.validate(at / "simulation");
  sim.metrics.validate(at / "metrics");
  check_steady_window(*this, at / "metrics" / "steady_after");
  if (loop) {
    loop->validate(at / "loop");
    check_loop_period(*loop, reference.dt, at / "loop");
  }
  check_plant_engine(*this, at / "plant");
}

void check_plant_engine(const Experiment& e, const Where& plant) {
  if (e.plant.engine != PlantEngine::mujoco) return;
  validate_mujoco_options(e.plant.mujoco, e.reference.dt, plant);
  // a latency's remainder splits the period: both parts must be whole MuJoCo steps
  if (e.loop && e.loop->latency > 0) {
    const double h = e.plant.mujoco.timestep, steps = e.loop->latency / h;
    if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps))
      (plant / "timestep")
          .fail("must divide the loop's latency (" + format_value(e.loop->latency) + " s) on engine \"mujoco\"", h);
  }
}

void check_steady_window(const Experiment& e, const Where& at) {
  if (!(e.sim.metrics.steady_after < e.reference.duration))
    at.fail("must be below the run's duration (" + format_value(e.reference.duration) +
                " s), or the steady-state metrics would cover the whole run",
            e.sim.metrics.steady_after);
}

Experiment load_experiment(const std::string& name_or_path, const Catalogue& c) {
  const Catalogue::Document d = c.document(DataKind::experiment, name_or_path);
  return experiment_from_json(d.doc, d.at);
}

json to_json(const Experiment& e) { return to_json_fields(e); }

void DisturbanceSpec::validate(const Where& at) const { (at / "amplitude").check_range(amplitude, 0, kMaxDisturbance); }

void SimOptions::validate(const Where& at) const {
  integrator.validate(at);
  (at / "speed_bound").check_range(speed_bound, 0, kMaxJointSpeed, true);
}

}  // namespace smctune
