#pragma once
// MuJoCo 2.2.2 as a second, independent physics engine (docs/MODEL.md "MJCF", docs/SIMULATION.md
// "Plant engines"): a parameter set becomes an MJCF file, MuJoCo's own compiler turns it into an
// mjModel (immutable, shared read-only by threads), and MujocoPlant steps it inside each control
// period with the held torque. MuJoCo's headers stay out of this one (the library links MuJoCo
// privately); tests that call MuJoCo themselves include <mujoco/mujoco.h> and use model().
#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "smctune/model.hpp"
#include "smctune/plant.hpp"
#include "smctune/urdf.hpp"

struct mjModel_;
struct mjData_;

namespace smctune {

class Where;

/// Largest number of MuJoCo steps per control period (control period / timestep) accepted.
inline constexpr long kMaxMujocoStepsPerPeriod = 100000;

/// MJCF text of a parameter set (docs/MODEL.md "MJCF"): one body per link in its DH frame (body i
/// is frame i; its hinge turns about z_{i-1} through frame i-1's origin), each link's mass, centre
/// of mass and full inertia tensor about the centre of mass in frame i, armature, viscous and
/// Coulomb friction as joint damping and frictionloss, joint ranges recorded but not enforced
/// (limited="false"), the payload as a massive point ("payload" body without a joint, fixed to
/// link 6), gravity from the set, visual geoms that never collide (contype = conaffinity = 0), a
/// site "tool" at the flange origin (frame 6), and a motor per joint (ctrlrange = torque limit)
/// for MuJoCo's own tools; the plant applies its torque as qfrc_applied and leaves them at 0. With
/// `options.actuator_time_constant` > 0 (a loop's actuator lag) the motors are first-order filter
/// actuators instead (`general`, dyntype "filter", dynprm T_a), which the plant drives through ctrl.
/// `options` sets <option timestep, integrator>. Numbers are written with 17 significant digits.
std::string to_mjcf(const RobotParams& params, const MujocoOptions& options = {});

/// Checks `options` against the control period `period`: timestep in (0, 1] s, dividing the period
/// to 1e-9 relative, at most kMaxMujocoStepsPerPeriod steps. InputError "<source>: <prefix>.timestep:
/// ..." otherwise.
void validate_mujoco_options(const MujocoOptions& options, double period, const Where& at);
/// "euler" | "rk4" | "implicit"; anything else is an InputError naming `field` and the valid ones.
MujocoIntegrator mujoco_integrator_from_string(const std::string& text, const Where& at);
/// The same as a field (fields.hpp), over the generic enum reader (which cannot say "implicitfast").
void read_value(const nlohmann::json& v, const Where& at, MujocoIntegrator& out);

/// A compiled MuJoCo model of a parameter set: to_mjcf(params, options) through MuJoCo's own XML
/// compiler (mj_loadXML, from memory). Built once, never changed, shared read-only by threads (each
/// run makes its own mjData). MuJoCo's errors and warnings never reach stderr or abort the process:
/// a model MuJoCo rejects is an InputError "<file>: <path>: MuJoCo rejected the model: <its
/// message> (got parameter set "<name>")", at `at`.
class MujocoModel {
 public:
  MujocoModel(const RobotParams& params, const MujocoOptions& options, const Where& at);
  /// A URDF arm: chain_to_mjcf(robot, options) (mjcf_chain.hpp), torque motors.
  MujocoModel(const UrdfRobot& robot, const MujocoOptions& options, const Where& at);
  /// Compiles MJCF text as given (tests); `file` names it in messages.
  MujocoModel(const std::string& mjcf, const MujocoOptions& options, const std::string& file);
  ~MujocoModel();
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  const mjModel_* model() const { return model_; }
  const std::string& mjcf() const { return mjcf_; }
  const MujocoOptions& options() const { return options_; }
  int tool_site() const { return tool_site_; }  ///< id of the site "tool" (flange origin)
  /// What MuJoCo's compiler warned about (empty if nothing).
  const std::string& compiler_warning() const { return warning_; }

 private:
  void compile(const Where& at, const std::string& value);
  mjModel_* model_ = nullptr;
  std::string mjcf_;
  MujocoOptions options_;
  int tool_site_ = -1;
  std::string warning_;
};

/// Installs (once per process) MuJoCo's error and warning hooks: an error becomes a C++ exception
/// (std::runtime_error "MuJoCo: ...") instead of printing and exiting, a warning is kept for the
/// thread that caused it instead of printed. Every MujocoModel constructor calls it.
void install_mujoco_handlers();
/// MuJoCo's version string (mj_versionString), e.g. "2.2.2".
std::string mujoco_version();

/// The MuJoCo plant: one mjData of its own (one per simulate() call, never shared). Each control
/// period sets qpos, qvel to (q, dq), qfrc_applied to the held torque (control + disturbance), and
/// calls mj_step period / timestep times; the state read back is (qpos, qvel). A step that raises a
/// MuJoCo warning (bad qpos, qvel or qacc: MuJoCo would silently reset the state) or an error, or a
/// non-finite state, fails the period with the reason in error(). No heap allocation per period.
template <class Arm>
class BasicMujocoPlant final : public BasicPlant<Arm> {
 public:
  using Vec = typename Arm::Vec;
  using Mat = typename Arm::Mat;
  /// `model` must have the arm's joints (a UR set: 6; std::logic_error otherwise).
  explicit BasicMujocoPlant(const MujocoModel& model);
  ~BasicMujocoPlant() override;
  BasicMujocoPlant(const BasicMujocoPlant&) = delete;
  BasicMujocoPlant& operator=(const BasicMujocoPlant&) = delete;
  bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq) override;
  /// MuJoCo computes its own dynamics: the model terms are ignored.
  bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat& M, const Vec& nle) override;
  /// The model's filter actuators (MujocoOptions::actuator_time_constant > 0): ctrl = command,
  /// act = tau_a, qfrc_applied = external; act read back.
  bool advance_actuated(double t0, double t1, const Vec& command, const Vec& external, Vec& q, Vec& dq, Vec& tau_a,
                        const Mat* M, const Vec* nle) override;
  const std::string& error() const override { return error_; }
  long rhs_evaluations() const override { return steps_; }  ///< mj_step calls so far

 private:
  const MujocoModel& model_;
  const int n_;  ///< joints
  bool step(double t0, double t1, Vec& q, Vec& dq);  ///< the period's mj_step calls
  mjData_* data_ = nullptr;
  std::string error_;
  long steps_ = 0;
};
extern template class BasicMujocoPlant<UrArm>;
extern template class BasicMujocoPlant<ChainArm>;
using MujocoPlant = BasicMujocoPlant<UrArm>;            ///< on a UR set
using ChainMujocoPlant = BasicMujocoPlant<ChainArm>;    ///< on a URDF arm

}  // namespace smctune
