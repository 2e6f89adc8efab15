#pragma once
// An experiment: everything about a closed-loop run but the gains (the reference, the plant and the
// controller's model, the disturbance, the initial error, the integrator and metric options), and
// its JSON form (data/experiments/, docs/SIMULATION.md). simulate.hpp runs one.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "smctune/loop.hpp"
#include "smctune/metrics.hpp"
#include "smctune/plant.hpp"
#include "smctune/trajectory.hpp"
#include "smctune/urdf.hpp"

namespace smctune {

class Where;

/// A model of the arm derived from a shipped or file parameter set (the plant may differ from the
/// controller's model: another set, a payload, armature, scaled masses).
/// A URDF arm as a ModelSpec holds it once resolved: the document itself, so that a recorded
/// experiment needs no data files; parsed (parse_urdf, default options) once, when it is read.
struct UrdfSet {
  std::string name;  ///< the shipped name or the file given
  std::string urdf;  ///< the URDF text
  /// The arm parse_urdf makes of `urdf` (`name` as the file of messages), set by the reader and
  /// shared by copies (read-only); null for a set built in code.
  std::shared_ptr<const UrdfRobot> parsed;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("name", s.name);
    a.required("urdf", s.urdf);
  }
  /// Parses `urdf` into `parsed` (throws InputError naming `name` if it is not a valid arm).
  void parse();
  /// The arm: `parsed`, or the text parsed now if it was never parsed.
  UrdfRobot robot() const;
};

/// A parameter set as a field: a shipped name or file (resolved when read: a DH set, or a URDF arm
/// for a name of data/robots/*.urdf or a path ending in .urdf), or a set written inline (a DH set's
/// object, or {"name", "urdf": text}).
template <class N, class S, class U>
struct RobotSetField {
  N& params;
  S& set;
  U& urdf;
};
/// An override of a per-joint vector: one number (every joint) or one per joint.
template <class O>
struct JointOverride {
  O& value;
};

/// A plant's joint-friction override (an experiment's "plant.friction"; docs/MODEL.md): each
/// coefficient one number (every joint) or one per joint of the arm. Keys not given are 0, and
/// JointFriction's 0.01 rad/s for coulomb_velocity.
struct FrictionSpec {
  VecN viscous = VecN::Zero(1);     ///< [N m s/rad or N s/m], in [0, 1e4]
  VecN coulomb = VecN::Zero(1);     ///< [N m or N], in [0, 1e6]
  double coulomb_velocity = JointFriction{}.coulomb_velocity;  ///< v0 of tanh(dq / v0) on our engine [rad/s]

  static constexpr bool kHasFields = true;  ///< fields.hpp: a "friction" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("viscous", per_joint(s.viscous));
    a("coulomb", per_joint(s.coulomb));
    a("coulomb_velocity", s.coulomb_velocity);
  }
  /// The ranges above: "<at>.viscous[i]: must be in [0, 10000] (got -1)".
  void validate(const Where& at) const;
  /// A DH set's friction as an override (six values each).
  static FrictionSpec of(const JointFriction& f);
  /// A URDF arm's friction (its <dynamics>) as an override.
  static FrictionSpec of(const ChainFriction& f);
};

struct ModelSpec {
  std::string params = "paper";     ///< name or file, as resolve_robot_params
  /// The parameter set itself, once resolved: files are read where a file is parsed (the CLI's
  /// edge), and a recorded ModelSpec holds the set inline, so results need no data files.
  std::optional<RobotParams> set;
  std::optional<UrdfSet> urdf;      ///< instead of `set`: a URDF arm, once resolved
  double mass_scale = 1.0;          ///< multiplies every link mass and inertia, in (0, 1e3]
  /// Replaces the set's payload (a DH set's, at frame 6); on a URDF arm a point mass at `com` in the
  /// tool frame, fixed to the last link (add_payload, urdf.hpp).
  std::optional<Payload> payload;
  std::optional<VecN> armature;     ///< replaces the set's armature (one value or one per joint)
  std::optional<FrictionSpec> friction;  ///< replaces the set's or the URDF's joint friction
  /// The plant's engine (the experiment's "plant" only; a controller's model has none): ours, or
  /// MuJoCo with `mujoco` (integrator, timestep) (docs/SIMULATION.md "Plant engines").
  PlantEngine engine = PlantEngine::smctune;
  MujocoOptions mujoco;

  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    using Set = RobotSetField<std::remove_reference_t<decltype((s.params))>, std::remove_reference_t<decltype((s.set))>,
                              std::remove_reference_t<decltype((s.urdf))>>;
    a("params", Set{s.params, s.set, s.urdf});
    a("mass_scale", s.mass_scale);
    a("payload", s.payload);
    if (Archive::kReading || s.armature) a("armature", JointOverride<std::remove_reference_t<decltype((s.armature))>>{s.armature});
    a("friction", s.friction);
    const bool mujoco = s.engine == PlantEngine::mujoco;
    if (Archive::kReading || mujoco) a("engine", s.engine);
    const char* why = "applies to engine \"mujoco\" only (ours takes simulation.integrator and substeps)";
    a("integrator", only_if(s.engine == PlantEngine::mujoco, s.mujoco.integrator, why));
    a("timestep", only_if(s.engine == PlantEngine::mujoco, s.mujoco.timestep, why));
  }
  /// mass_scale, the friction and the MuJoCo timestep in range (the set is validated when read).
  void validate(const Where& at) const;
  /// The DH set with the overrides, validated; `at`: this spec. A URDF arm is an InputError.
  RobotParams resolve(const Where& at) const;
  /// The URDF arm with the overrides (mass_scale on every inertial, then the payload, armature,
  /// friction), validated; an InputError for a DH set or an override of another joint count.
  UrdfRobot resolve_urdf(const Where& at) const;
  bool is_urdf() const { return urdf.has_value(); }
};
void read_value(const nlohmann::json& v, const Where& at,
                RobotSetField<std::string, std::optional<RobotParams>, std::optional<UrdfSet>> f);
nlohmann::json write_value(RobotSetField<const std::string, const std::optional<RobotParams>, const std::optional<UrdfSet>> f);
void read_value(const nlohmann::json& v, const Where& at, JointOverride<std::optional<VecN>> f);
nlohmann::json write_value(JointOverride<const std::optional<VecN>> f);
/// {"params": name, file or an inline parameter set (resolved here), "mass_scale", "payload": {"mass", "com"}, "armature": number or [n], "friction":
/// {"viscous", "coulomb", "coulomb_velocity"}, "engine": "smctune" | "mujoco", "integrator": "rk4" |
/// "euler" | "implicit", "timestep": s}, each optional (defaults from `base`; "integrator" and
/// "timestep" only with engine "mujoco"); unknown keys are errors. Written: "params" inline when
/// resolved, the overrides that are set, the engine keys when the engine is "mujoco".
ModelSpec model_spec_from_json(const nlohmann::json& node, const Where& at, ModelSpec base = {});
nlohmann::json to_json(const ModelSpec& spec);
/// A plant engine's name, "smctune" or "mujoco": an InputError at `at` for anything else.
void read_value(const nlohmann::json& v, const Where& at, PlantEngine& out);  ///< "smctune" or "mujoco"
/// A ModelSpec as a field (fields.hpp): model_spec_from_json over `out`, and to_json.
void read_value(const nlohmann::json& v, const Where& at, ModelSpec& out);
nlohmann::json write_value(const ModelSpec& spec);

enum class DisturbanceDistribution { uniform, normal };
inline constexpr EnumName<DisturbanceDistribution> kDisturbanceDistributions[] = {
    {DisturbanceDistribution::uniform, "uniform"}, {DisturbanceDistribution::normal, "normal"}};
constexpr const auto& enum_names(DisturbanceDistribution) { return kDisturbanceDistributions; }

inline constexpr double kMaxMassScale = 1e3;
inline constexpr double kMaxDisturbance = 1e4;  ///< disturbance amplitude [N m]

/// tau_d = amplitude * X per joint, X ~ U(0,1) (default) or N(0,1), drawn once per control period
/// from a generator seeded with `seed`; the same sequence for every controller.
struct DisturbanceSpec {
  bool enabled = false;
  double amplitude = 0.5;  ///< [N m], in [0, 1e4]
  DisturbanceDistribution distribution = DisturbanceDistribution::uniform;
  std::uint64_t seed = 1;
  /// The paper subtracts tau_d inside the control laws; by default the controller does not know it.
  bool known_to_controller = false;

  static constexpr bool kHasFields = true;  ///< fields.hpp: an experiment's "disturbance" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("enabled", s.enabled);
    a("amplitude", s.amplitude);
    a("distribution", s.distribution);
    a("seed", s.seed);
    a("known_to_controller", s.known_to_controller);
  }
  void validate(const Where& at) const;
};

struct SimOptions {
  IntegratorOptions integrator;
  /// [rad/s], in (0, 1e3]: a joint speed above this ends the run as failed. It is a safety bound,
  /// not a test of numerical divergence: a run that crosses it has failed as a control task.
  double speed_bound = 50.0;
  MetricOptions metrics;  ///< an experiment's "metrics" object, beside "simulation"

  static constexpr bool kHasFields = true;  ///< fields.hpp: an experiment's "simulation" object
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("integrator", s.integrator.method);
    a("substeps", s.integrator.substeps);
    a("rtol", s.integrator.rtol);
    a("atol", s.integrator.atol);
    a("speed_bound", s.speed_bound);
  }
  void validate(const Where& at) const;  ///< the "simulation" fields (the metrics have their own)
};

/// The paper's initial error, 0.05 rad on every joint with alternating signs (+, -, +, ...), on an
/// arm of `joints` joints (docs/SIMULATION.md).
inline VecN default_initial_error(int joints) {
  VecN e(joints);
  for (int i = 0; i < joints; ++i) e[i] = i % 2 == 0 ? 0.05 : -0.05;
  return e;
}

/// Everything about a run except the gains.
struct Experiment {
  std::string name;
  std::string description;
  ReferenceSpec reference;
  ModelSpec plant;
  ModelSpec controller_model;
  DisturbanceSpec disturbance;
  /// e(0) = q_d(0) - q(0): the plant starts at q_d(0) - initial_error, at rest [rad], each in
  /// [-pi, pi]; one value (every joint) or one per joint. Default: default_initial_error of the
  /// arm's joints (an experiment file on a URDF arm that leaves it out gets the arm's).
  VecN initial_error = default_initial_error(kDof);
  SimOptions sim;
  /// What sits between the controller and the plant (loop.hpp); unset: the ideal loop.
  std::optional<LoopProfile> loop;

  static constexpr bool kHasFields = true;  ///< fields.hpp: an experiment file (docs/SIMULATION.md)
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("name", s.name);
    a("description", s.description);
    a("reference", s.reference);
    a("plant", s.plant);
    a("controller_model", s.controller_model);
    a("disturbance", s.disturbance);
    a("initial_error", per_joint(s.initial_error));
    a("simulation", s.sim);
    a("metrics", s.sim.metrics);
    a("loop", s.loop);
  }
  /// Every constraint of the file, its parts' included; `at` is the document.
  void validate(const Where& at) const;
};

/// Reads an experiment file's document (Experiment::fields, keys optional but "name", defaults
/// from Experiment{}) and validates it.
Experiment experiment_from_json(const nlohmann::json& doc, const Where& at);
/// A file's run must outlast metrics.steady_after, or the steady-state metrics would silently be
/// whole-run values: an InputError naming `field` otherwise (experiment files, job scenarios).
void check_steady_window(const Experiment& e, const Where& at);
/// A MuJoCo plant's timestep must divide the control period (validate_mujoco_options): an
/// InputError naming `prefix`.timestep otherwise (experiment files, job scenarios).
void check_plant_engine(const Experiment& e, const Where& plant);
/// A shipped experiment (data/experiments/NAME.json) or a file, from catalogue `c`.
Experiment load_experiment(const std::string& name_or_path, const Catalogue& c = shipped_catalogue());
nlohmann::json to_json(const Experiment& experiment);

}  // namespace smctune
