#include "smctune/experiment.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/files.hpp"
#include "smctune/json_io.hpp"
#include "smctune/mujoco.hpp"

namespace smctune {

using nlohmann::json;

// ---- model variations -------------------------------------------------------------------------

RobotParams ModelSpec::resolve(const std::string& source, const std::string& field) const {
  check_range(source, field + ".mass_scale", mass_scale, 0, kMaxMassScale, true);
  RobotParams p;
  if (set) {
    p = *set;
  } else {
    try {
      p = resolve_robot_params(params);
    } catch (const InputError& e) {
      fail(source, field + ".params", e.what(), "\"" + params + "\"");
    }
  }
  for (LinkParams& L : p.links) {
    L.mass *= mass_scale;
    L.inertia *= mass_scale;
  }
  if (payload) p.payload = *payload;
  if (armature) p.armature = *armature;
  if (friction) p.friction = *friction;
  p.validate(source + " (" + field + ")");
  return p;
}

ModelSpec model_spec_from_json(const json& node, const Where& at, ModelSpec base) {
  const std::string& source = at.file();
  const JsonReader r(node, at);
  r.allow_keys({"params", "mass_scale", "payload", "armature", "friction", "engine", "integrator",
                "timestep"});
  if (r.has("params") && r.node().at("params").is_object()) {
    base.set = robot_params_from_json(r.node().at("params"), source + " (" + r.field("params") + ")");
    base.params = base.set->name;
  } else if (r.has("params") || !base.set) {
    base.params = r.get_string("params", base.params);
    try {
      base.set = resolve_robot_params(base.params);
    } catch (const InputError& e) {
      fail(source, r.field("params"), e.what(), "\"" + base.params + "\"");
    }
  }
  base.mass_scale = r.get_number("mass_scale", base.mass_scale);
  if (r.has("payload")) {
    const JsonReader pl = r.object("payload");
    pl.allow_keys({"mass", "com"});
    base.payload = Payload{pl.get_number("mass"), pl.get_vec<3>("com")};
  }
  if (r.has("armature")) base.armature = r.get_joint_values("armature", Vec6::Zero());
  if (r.has("friction")) base.friction = read_config(r.node().at("friction"), r.where("friction"), JointFriction{});
  if (r.has("engine")) {
    const std::string engine = r.get_string("engine");
    if (engine == "smctune") base.engine = PlantEngine::smctune;
    else if (engine == "mujoco") base.engine = PlantEngine::mujoco;
    else fail(source, r.field("engine"), "unknown plant engine (valid: smctune, mujoco)",
              "\"" + engine + "\"");
  }
  for (const char* key : {"integrator", "timestep"})
    if (r.has(key) && base.engine != PlantEngine::mujoco)
      fail(source, r.field(key),
           "applies to engine \"mujoco\" only (ours takes simulation.integrator and substeps)",
           r.node().at(key).dump());
  if (r.has("integrator"))
    base.mujoco.integrator =
        mujoco_integrator_from_string(r.get_string("integrator"), source, r.field("integrator"));
  if (r.has("timestep")) {
    base.mujoco.timestep = r.get_number("timestep");
    check_range(source, r.field("timestep"), base.mujoco.timestep, 0, 1, true);
  }
  return base;
}

json to_json(const ModelSpec& m) {
  json j = {{"params", m.set ? to_json(*m.set) : json(m.params)}, {"mass_scale", m.mass_scale}};
  if (m.payload) j["payload"] = {{"mass", m.payload->mass}, {"com", vec_json(m.payload->com)}};
  if (m.armature) j["armature"] = vec_json(*m.armature);
  if (m.friction) j["friction"] = to_json_fields(*m.friction);
  if (m.engine == PlantEngine::mujoco) {
    j["engine"] = to_string(m.engine);
    j["integrator"] = to_string(m.mujoco.integrator);
    j["timestep"] = m.mujoco.timestep;
  }
  return j;
}

// ---- experiment files -------------------------------------------------------------------------

Experiment experiment_from_json(const json& doc, const std::string& source) {
  JsonReader r(doc, source);
  r.allow_keys({"name", "description", "reference", "plant", "controller_model", "disturbance",
                "initial_error", "simulation", "metrics"});
  Experiment e;
  e.name = r.get_string("name");
  check_file_name(e.name, source, "name");
  e.description = r.get_string("description", "");
  if (r.has("reference"))
    e.reference = read_config(r.node().at("reference"), r.where("reference"), e.reference);
  if (r.has("plant")) e.plant = model_spec_from_json(r.node().at("plant"), r.where("plant"), e.plant);
  if (r.has("controller_model")) {
    const json& cm = r.node().at("controller_model");
    for (const char* key : {"engine", "integrator", "timestep"})
      if (cm.is_object() && cm.contains(key))
        fail(source, std::string("controller_model.") + key,
             "only the plant has an engine (the controller's model is ours)", cm.at(key).dump());
    e.controller_model = model_spec_from_json(cm, r.where("controller_model"), e.controller_model);
  }
  if (r.has("disturbance"))
    e.disturbance = read_config(r.node().at("disturbance"), r.where("disturbance"), e.disturbance);
  e.initial_error = r.get_joint_values("initial_error", e.initial_error);
  for (int i = 0; i < kDof; ++i)
    check_range(source, "initial_error[" + std::to_string(i) + "]", e.initial_error[i], -kPi, kPi);
  if (r.has("simulation")) e.sim = read_config(r.node().at("simulation"), r.where("simulation"), e.sim);
  if (r.has("metrics"))
    e.sim.metrics = read_config(r.node().at("metrics"), r.where("metrics"), e.sim.metrics);
  check_steady_window(e, source, "metrics.steady_after");
  check_plant_engine(e, r.where("plant"));
  return e;
}

void check_plant_engine(const Experiment& e, const Where& plant) {
  if (e.plant.engine == PlantEngine::mujoco)
    validate_mujoco_options(e.plant.mujoco, e.reference.dt, plant);
}

void check_steady_window(const Experiment& e, const std::string& source, const std::string& field) {
  if (!(e.sim.metrics.steady_after < e.reference.duration))
    fail(source, field,
         "must be below the run's duration (" + format_value(e.reference.duration) +
             " s), or the steady-state metrics would cover the whole run",
         e.sim.metrics.steady_after);
}

Experiment load_experiment(const std::string& name_or_path) {
  const std::string path = resolve_data_file("experiments", name_or_path, "experiment");
  return experiment_from_json(read_json_file(path), path);
}

json to_json(const Experiment& e) {
  return {{"name", e.name},
          {"description", e.description},
          {"reference", to_json_fields(e.reference)},
          {"plant", to_json(e.plant)},
          {"controller_model", to_json(e.controller_model)},
          {"disturbance", to_json_fields(e.disturbance)},
          {"initial_error", vec_json(e.initial_error)},
          {"simulation", to_json_fields(e.sim)},
          {"metrics", to_json_fields(e.sim.metrics)}};
}

void DisturbanceSpec::validate(const Where& at) const { (at / "amplitude").check_range(amplitude, 0, kMaxDisturbance); }

void SimOptions::validate(const Where& at) const {
  integrator.validate(at);
  (at / "speed_bound").check_range(speed_bound, 0, kMaxJointSpeed, true);
}

}  // namespace smctune
