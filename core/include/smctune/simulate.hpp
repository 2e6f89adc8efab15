#pragma once
// One closed-loop run: plant + controller (zero-order hold at the control period) + reference +
// disturbance -> Trace -> Metrics, for an Experiment (experiment.hpp) and the gains.
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "smctune/arm.hpp"
#include "smctune/control.hpp"
#include "smctune/experiment.hpp"
#include "smctune/metrics.hpp"
#include "smctune/names.hpp"
#include "smctune/plant.hpp"
#include "smctune/trajectory.hpp"

namespace smctune {

class MujocoModel;

/// completed: the whole reference ran; failed: the run ended early (a joint faster than the speed
/// bound, a non-finite controller torque, or an integrator failure), `reason` says which.
enum class RunStatus { completed, failed };
inline constexpr EnumName<RunStatus> kRunStatuses[] = {{RunStatus::completed, "completed"}, {RunStatus::failed, "failed"}};
constexpr const auto& enum_names(RunStatus) { return kRunStatuses; }
inline const char* to_string(RunStatus status) { return enum_name(status); }

struct SimResult {
  RunStatus status = RunStatus::completed;
  std::string reason;  ///< why the run failed, e.g. "joint 6 speed 51.2 rad/s above the 50 rad/s bound at t = 0.036 s"
  double t_end = 0;    ///< last simulated time [s]
  Metrics metrics;
  long rhs_evaluations = 0;
};

/// Models and reference of an experiment, built once and reused for every gains candidate.
struct PreparedExperiment {
  Experiment experiment;
  /// The plant and the controller's model: DH parameter sets (UR kernels), or URDF arms (the
  /// generic kernels): exactly one of the two pairs is set (is_urdf()).
  std::optional<RobotModel> plant, controller_model;
  std::optional<ChainArmModel> chain_plant, chain_controller_model;
  Reference reference;
  /// The experiment's initial error on every joint of the arm.
  VecN initial_error;
  /// The plant and the controller's model have identical parameters: the control law's M(q) and
  /// C dq + G at a sample are then the plant's own, and its first right-hand side reuses them.
  bool plant_is_controller_model = false;
  /// The plant compiled by MuJoCo when its engine is "mujoco" (else null): read-only, shared by
  /// every run and thread; each run makes its own mjData.
  std::shared_ptr<const MujocoModel> mujoco;
  /// `at`: the experiment, for messages. `built`: the reference make_reference already built for
  /// the same controller model and reference spec (scenario sets that vary only the plant share
  /// one), copied instead of rebuilt.
  explicit PreparedExperiment(Experiment e, const Where& at, const Reference* built = nullptr);
  bool is_urdf() const { return chain_plant.has_value(); }
  int joints() const { return static_cast<int>(initial_error.size()); }
  /// The controller model's torque limits, one per joint [N m].
  VecN torque_limit() const;
};

/// Runs one closed loop. `trace` receives the samples (cleared first); the run allocates nothing
/// per period once the trace has capacity. The controller must be the experiment's kind (a
/// Controller for a DH set, a ChainController for a URDF arm: std::invalid_argument otherwise).
SimResult simulate(const PreparedExperiment& experiment, Controller& controller, Trace& trace);
SimResult simulate(const PreparedExperiment& experiment, ChainController& controller, Trace& trace);
/// The law of `gains` on the experiment's controller model; the gains must fit the arm's joints
/// (Gains::check_joints; std::invalid_argument otherwise).
SimResult simulate(const PreparedExperiment& experiment, const Gains& gains, Trace& trace);

/// The derivatives of a run's cost metrics along P parameters (docs/GRADIENTS.md), each of P entries:
/// Metrics::tool_rms, effort_total, chattering.torque_variation_total and the applied torque's (the
/// command's on an ideal loop). The saturation time and a failed run's end have none (zero).
struct MetricsTangent {
  Eigen::VectorXd tool_rms, effort_total, torque_variation_total, applied_torque_variation_total;
};

/// simulate() with forward sensitivities (docs/GRADIENTS.md): the same run, the same bits (result
/// and trace), and the derivatives of its metrics along the gains' tangent `dg` (control.hpp: one
/// joints x P matrix per gain of the law, 1 <= P <= kMaxTangentDirections). Our plant engine with
/// the rk4 method only: an InputError naming the experiment's field otherwise.
SimResult simulate_tangent(const PreparedExperiment& experiment, const Gains& gains, const GainsTangent& dg,
                           Trace& trace, MetricsTangent& out);
/// The experiment supports simulate_tangent: InputError "<at>: plant.engine: ..." or
/// "<at>: simulation.integrator.method: ..." otherwise.
void check_tangent(const Experiment& experiment, const Where& at);

/// The disturbance generator, exposed for tests: the k-th call returns the torque of period k.
class Disturbance {
 public:
  explicit Disturbance(const DisturbanceSpec& spec);
  Vec6 next();              ///< six joints
  VecN next(int joints);    ///< the same draws, for `joints` joints

 private:
  template <class Vec>
  void draw(Vec& d);
  DisturbanceSpec spec_;
  std::mt19937_64 rng_;
  StandardNormal normal_;
};

}  // namespace smctune
