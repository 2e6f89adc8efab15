#pragma once
// The plant M(q) qdd + C(q,dq) dq + G(q) = tau + tau_d, advanced by SUNDIALS ARKStep between control
// samples with the input held (zero-order hold). The held input jumps at every sample: the adaptive
// (first-same-as-last) method is reset there; fixed-step RK4 evaluates every stage afresh in each
// step and continues without a restart from the state it holds (docs/SIMULATION.md).
#include <memory>
#include <string>

#include "smctune/arm.hpp"
#include "smctune/names.hpp"

namespace smctune {

class Where;

enum class IntegratorMethod {
  rk4,       ///< ARKStep explicit, classical RK4 Butcher table, fixed steps (default)
  adaptive,  ///< ARKStep explicit Dormand-Prince 5(4), error-controlled, rtol/atol
};
inline constexpr EnumName<IntegratorMethod> kIntegratorMethods[] = {{IntegratorMethod::rk4, "rk4"},
                                                                   {IntegratorMethod::adaptive, "adaptive"}};
constexpr const auto& enum_names(IntegratorMethod) { return kIntegratorMethods; }
inline const char* to_string(IntegratorMethod method) { return enum_name(method); }

inline constexpr int kMaxSubsteps = 1000;  ///< rk4 steps per control period

struct IntegratorOptions {
  IntegratorMethod method = IntegratorMethod::rk4;
  int substeps = 1;     ///< rk4: fixed steps per control period, >= 1
  double rtol = 1e-10;  ///< adaptive: relative tolerance, > 0
  double atol = 1e-12;  ///< adaptive: absolute tolerance, > 0
  /// InputError naming `at` (the "simulation" object) and the field.
  void validate(const Where& at) const;
};

/// The plant engines an experiment can run on (docs/SIMULATION.md): our dynamics integrated by
/// SUNDIALS (PlantIntegrator), or MuJoCo 2.2.2 with its own model compiler and integrators
/// (MujocoPlant, smctune/mujoco.hpp).
enum class PlantEngine { smctune, mujoco };
inline constexpr EnumName<PlantEngine> kPlantEngines[] = {{PlantEngine::smctune, "smctune"},
                                                         {PlantEngine::mujoco, "mujoco"}};
constexpr const auto& enum_names(PlantEngine) { return kPlantEngines; }
inline const char* to_string(PlantEngine engine) { return enum_name(engine); }

/// MuJoCo 2.2.2's integrators (mjtIntegrator): semi-implicit Euler, classical RK4, and implicit in
/// velocity (2.2.2 has no "implicitfast").
enum class MujocoIntegrator { euler, rk4, implicit };
inline constexpr EnumName<MujocoIntegrator> kMujocoIntegrators[] = {
    {MujocoIntegrator::euler, "euler"}, {MujocoIntegrator::rk4, "rk4"}, {MujocoIntegrator::implicit, "implicit"}};
constexpr const auto& enum_names(MujocoIntegrator) { return kMujocoIntegrators; }
inline const char* to_string(MujocoIntegrator integrator) { return enum_name(integrator); }

/// How the MuJoCo plant steps inside one control period.
struct MujocoOptions {
  MujocoIntegrator integrator = MujocoIntegrator::rk4;
  /// MuJoCo's time step [s], in (0, 1]; it must divide the control period (to 1e-9 relative):
  /// period / timestep mj_step calls per period, the held torque applied at every one.
  double timestep = 1e-3;
  /// The loop's actuator lag T_a [s] (LoopProfile, not a model file's field): > 0 makes each motor
  /// a first-order filter actuator whose activation MuJoCo integrates with the state; 0: none.
  double actuator_time_constant = 0;
};

/// A plant: advances the state over one control period under a held joint torque. simulate() talks
/// to this interface; BasicPlantIntegrator (ours) and MujocoPlant are its implementations. A
/// template on the arm (arm.hpp): Plant on a UR set, ChainPlant on a URDF arm.
template <class Arm>
class BasicPlant {
 public:
  using Vec = typename Arm::Vec;
  using Mat = typename Arm::Mat;
  virtual ~BasicPlant() = default;
  /// Advances (q, dq) from t0 to t1 under the total joint torque `tau` (control + disturbance),
  /// held constant. Returns false on a failure or a non-finite state; `error()` says why.
  virtual bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq) = 0;
  /// The same, given the plant model's M(q) and C(q,dq) dq + G(q) at the (q, dq) passed in (the
  /// control law computed them on an identical model); an engine may use them or ignore them.
  virtual bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat& M, const Vec& nle) = 0;
  /// With an actuator lag (an engine built with one): the actuator's torque tau_a follows the held
  /// `command`, T_a dtau_a/dt = command - tau_a, integrated with (q, dq), and the joints feel
  /// tau_a + `external` (the disturbance, which no actuator filters). Advances (q, dq, tau_a).
  /// `M`, `nle` (or null) as in advance.
  virtual bool advance_actuated(double t0, double t1, const Vec& command, const Vec& external, Vec& q, Vec& dq,
                                Vec& tau_a, const Mat* M, const Vec* nle) = 0;
  /// rk4 steps of the following advances (ours; an engine with its own step ignores it): a period
  /// cut in two parts (a fractional latency) shares the period's substeps between them.
  virtual void set_substeps(int /*substeps*/) {}
  virtual const std::string& error() const = 0;
  /// Evaluations of the right-hand side (ours) or MuJoCo steps (mj_step calls) so far.
  virtual long rhs_evaluations() const = 0;
};
using Plant = BasicPlant<UrArm>;
using ChainPlant = BasicPlant<ChainArm>;

/// Owns the SUNDIALS context, state vector and integrator memory of one plant; one per thread.
/// Instantiated for both arms (plant.cpp): PlantIntegrator, ChainPlantIntegrator.
template <class Arm>
class BasicPlantIntegrator final : public BasicPlant<Arm> {
 public:
  using Vec = typename Arm::Vec;
  using Mat = typename Arm::Mat;
  /// `actuator_lag`: T_a [s] of a first-order actuator (the state grows by the joints' torques;
  /// advance_actuated then, not advance), or 0 for none.
  BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options, double actuator_lag = 0);
  /// A plant that also integrates its state's tangent along `directions` parameters (docs/GRADIENTS.md):
  /// the forward sensitivities S = d(q, dq, tau_a)/d theta, advanced by the same RK4 steps as the
  /// state, whose vector they extend (the state's bits are those of the plant without them).
  /// `tangent_model`: the chain kernels of the same arm (chain_from_dh for a UR set), which must
  /// outlive the plant. rk4 only (std::invalid_argument otherwise).
  BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options, double actuator_lag,
                       const ChainModel& tangent_model, int directions);
  /// The state's tangent (n x directions each; tau_a with an actuator lag), read and written by
  /// every advance: zero at the start of a run.
  struct StateTangent {
    TangentN q, dq, tau_a;
  };
  StateTangent& state_tangent();
  /// The tangent of the torque the next advance holds (advance's `tau`, or advance_actuated's
  /// `command`); the disturbance has none. Must outlive that advance.
  void hold_tangent(const TangentN& torque);
  ~BasicPlantIntegrator() override;
  BasicPlantIntegrator(const BasicPlantIntegrator&) = delete;
  BasicPlantIntegrator& operator=(const BasicPlantIntegrator&) = delete;

  /// Advances (q, dq) from t0 to t1 under the total joint torque `tau` (control + disturbance),
  /// held constant. Returns false on a solver failure or a non-finite state; `error()` says why.
  /// rk4 restarts the integrator only when a run starts, after a failure, or when t0 or (q, dq)
  /// differ (bitwise) from the time and state the previous call returned; results are the same.
  bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq) override;
  /// The same, given this plant model's M(q) and C(q,dq) dq + G(q) at the (q, dq) passed in (the
  /// control law computed them there on an identical model): right-hand sides at exactly that
  /// state, the first of the interval, only solve with them. The same bits as without them; the
  /// caller guarantees they belong to this model and state.
  bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat& M, const Vec& nle) override;
  bool advance_actuated(double t0, double t1, const Vec& command, const Vec& external, Vec& q, Vec& dq, Vec& tau_a,
                        const Mat* M, const Vec* nle) override;
  void set_substeps(int substeps) override;
  const std::string& error() const override { return error_; }
  long rhs_evaluations() const override;
  long restarts() const;  ///< ARKStepReset calls so far (rk4: 1 per run; adaptive: 1 per interval)
  long terms_reused() const;  ///< right-hand sides that used the M and C dq + G given to advance

  struct Impl;

 private:
  BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options, double actuator_lag,
                       const ChainModel* tangent_model, int directions);
  bool advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat* M, const Vec* nle, Vec* tau_a);
  std::unique_ptr<Impl> impl_;
  std::string error_;
};
extern template class BasicPlantIntegrator<UrArm>;
extern template class BasicPlantIntegrator<ChainArm>;
using PlantIntegrator = BasicPlantIntegrator<UrArm>;
using ChainPlantIntegrator = BasicPlantIntegrator<ChainArm>;

}  // namespace smctune
