#include "smctune/plant.hpp"

#include <arkode/arkode_arkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <stdexcept>

#include "smctune/detail/fixed_nvector.hpp"
#include "smctune/json_io.hpp"

namespace smctune {

void IntegratorOptions::validate(const Where& at) const {
  if (substeps < 1 || substeps > kMaxSubsteps)
    (at / "substeps").fail("must be in [1, " + std::to_string(kMaxSubsteps) + "]", std::to_string(substeps));
  if (!(rtol > 0) || !std::isfinite(rtol)) (at / "rtol").fail("must be > 0", rtol);
  if (!(atol > 0) || !std::isfinite(atol)) (at / "atol").fail("must be > 0", atol);
}

namespace {

// The vector operations ARKStep calls in every step, for its 12-element serial vectors, with the
// length known at compile time. Element by element they do what N_VLinearSum_Serial, N_VScale_Serial,
// N_VConst_Serial, N_VWrmsNorm_Serial and N_VLinearCombination (through those) of SUNDIALS 6.4.1 do
// (the same special cases, the same products and sums in the same order), so results keep their
// bits (tests/test_simulate.cpp); only the loops are unrolled and vectorised, which the library's
// generic-length loops on 12 elements are not. Every element depends on the same element of the
// operands only, so the loops may ignore that an operand can be the output (ivdep).
// Every length of an arm of 1 to kMaxJoints joints: the state (q, dq), 2n, and (q, dq, tau_a) with
// an actuator lag, 3n.

// N = 0: any length (an augmented vector with the state's tangent), the same operations.
template <int N, class F>
inline void each(int length, F&& f) {
  const int n = N > 0 ? N : length;
#pragma GCC ivdep
  for (int i = 0; i < n; ++i) f(i);
}

template <int N>
inline void axpy(int n, double a, const double* x, double* y) {  // y += a x (Vaxpy_Serial)
  if (a == 1) each<N>(n, [&](int i) { y[i] += x[i]; });
  else if (a == -1) each<N>(n, [&](int i) { y[i] -= x[i]; });
  else each<N>(n, [&](int i) { y[i] += a * x[i]; });
}

template <int N>
void fixed_linear_sum(realtype a, N_Vector xv, realtype b, N_Vector yv, N_Vector zv) {
  double *x = NV_DATA_S(xv), *y = NV_DATA_S(yv), *z = NV_DATA_S(zv);
  const int n = static_cast<int>(NV_LENGTH_S(xv));
  if (b == 1 && zv == yv) return axpy<N>(n, a, x, y);
  if (a == 1 && zv == xv) return axpy<N>(n, b, y, x);
  if (a == 1 && b == 1) return each<N>(n, [&](int i) { z[i] = x[i] + y[i]; });
  if (a == 1 && b == -1) return each<N>(n, [&](int i) { z[i] = x[i] - y[i]; });
  if (a == -1 && b == 1) return each<N>(n, [&](int i) { z[i] = y[i] - x[i]; });
  if (a == 1) return each<N>(n, [&](int i) { z[i] = (b * y[i]) + x[i]; });
  if (b == 1) return each<N>(n, [&](int i) { z[i] = (a * x[i]) + y[i]; });
  if (a == -1) return each<N>(n, [&](int i) { z[i] = (b * y[i]) - x[i]; });
  if (b == -1) return each<N>(n, [&](int i) { z[i] = (a * x[i]) - y[i]; });
  if (a == b) return each<N>(n, [&](int i) { z[i] = a * (x[i] + y[i]); });
  if (a == -b) return each<N>(n, [&](int i) { z[i] = a * (x[i] - y[i]); });
  each<N>(n, [&](int i) { z[i] = (a * x[i]) + (b * y[i]); });
}

template <int N>
void fixed_scale(realtype c, N_Vector xv, N_Vector zv) {
  double *x = NV_DATA_S(xv), *z = NV_DATA_S(zv);
  const int n = static_cast<int>(NV_LENGTH_S(xv));
  if (zv == xv) each<N>(n, [&](int i) { x[i] *= c; });
  else if (c == 1) each<N>(n, [&](int i) { z[i] = x[i]; });
  else if (c == -1) each<N>(n, [&](int i) { z[i] = -x[i]; });
  else each<N>(n, [&](int i) { z[i] = c * x[i]; });
}

template <int N>
void fixed_const(realtype c, N_Vector zv) {
  double* z = NV_DATA_S(zv);
  const int n = static_cast<int>(NV_LENGTH_S(zv));
  each<N>(n, [&](int i) { z[i] = c; });
}

template <int N>
realtype fixed_wrms_norm(N_Vector xv, N_Vector wv) {
  const double *x = NV_DATA_S(xv), *w = NV_DATA_S(wv);
  const int n = N > 0 ? N : static_cast<int>(NV_LENGTH_S(xv));
  double sum = 0;  // in order, as N_VWSqrSumLocal_Serial
  for (int i = 0; i < n; ++i) {
    const double p = x[i] * w[i];
    sum += p * p;
  }
  const double mean = sum / n;
  return mean <= 0 ? 0.0 : std::sqrt(mean);
}

// N_VLinearCombination as SUNDIALS computes it for a serial vector without fused operations (the
// default, used before): z = c0 X0 by N_VScale, then one N_VLinearSum(c_k, X_k, 1, z, z) per term.
template <int N>
int fixed_linear_combination(int nvec, realtype* c, N_Vector* X, N_Vector zv) {
  if (nvec < 1) return -1;
  fixed_scale<N>(c[0], X[0], zv);
  double* z = NV_DATA_S(zv);
  const int n = static_cast<int>(NV_LENGTH_S(zv));
  for (int k = 1; k < nvec; ++k) axpy<N>(n, c[k], NV_DATA_S(X[k]), z);
  return 0;
}

template <int N>
void install_ops(N_Vector v) {
  v->ops->nvlinearsum = fixed_linear_sum<N>;
  v->ops->nvscale = fixed_scale<N>;
  v->ops->nvconst = fixed_const<N>;
  v->ops->nvwrmsnorm = fixed_wrms_norm<N>;
  v->ops->nvlinearcombination = fixed_linear_combination<N>;
}

}  // namespace

namespace {
template <int... L>
bool install_length(N_Vector v, std::integer_sequence<int, L...>) {
  const sunindextype n = NV_LENGTH_S(v);
  return ((n == L + 1 && n % 2 == 0 ? (install_ops<L + 1>(v), true) : false) || ...) ||
         ((n == L + 1 && n % 3 == 0 ? (install_ops<L + 1>(v), true) : false) || ...);
}
}  // namespace

void detail::use_fixed_length_ops(N_Vector v) {
  if (!install_length(v, std::make_integer_sequence<int, 3 * kMaxJoints>{}))
    throw std::logic_error("use_fixed_length_ops: wrong length");
}

void detail::use_any_length_ops(N_Vector v) { install_ops<0>(v); }

template <class Arm>
struct BasicPlantIntegrator<Arm>::Impl {
  using Model = typename Arm::Model;
  const Model& model;
  IntegratorOptions options;
  const double lag;  // actuator time constant T_a [s], 0: none (the state is (q, dq))
  const int n;       // joints
  const int length;  // of the state vector: 2n, or 3n with the actuator torque tau_a
  int substeps;      // rk4 steps per advance: options.substeps unless set_substeps changed it
  typename Arm::Workspace ws;
  Vec tau = Vec::Zero(n);      // the torque on the joint (no lag), or the external part (lag)
  Vec command = Vec::Zero(n);  // with a lag: the command the actuator follows
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;
  std::string last_error;
  long rhs_evals = 0;
  long restarts = 0;
  // rk4 only: the integrator holds, at t_held, exactly the state the last advance returned (its
  // yn; `y` holds the same bits), so the next interval may continue from it without a restart.
  bool held = false;
  double t_held = 0;
  bool stop_time_set = false;  // since the last restart (SUNDIALS 6.4.1 cannot clear it)
  // M(q) and C dq + G at `start` (the state an interval starts from), given by the caller for
  // this interval: a right-hand side at exactly that state only solves with them.
  const Mat* start_M = nullptr;
  const Vec* start_nle = nullptr;
  double start[2 * kMaxJoints] = {};
  long terms_reused = 0;

  const bool has_friction;

  // The tangent (docs/GRADIENTS.md): P directions of S = d(q, dq, tau_a)/d theta after the state in
  // y, each n x P column-major; the held torque's tangent; the chain kernels that differentiate.
  const int directions;
  const ChainModel* tangent_model = nullptr;
  ChainWorkspace tangent_ws;
  StateTangent tangent;
  const TangentN* held_tangent = nullptr;
  TangentN stage_q, stage_dq, torque_tangent, qdd_tangent;  // scratch of the right-hand side

  Impl(const Model& m, const IntegratorOptions& o, double actuator_lag, const ChainModel* tm = nullptr, int p = 0)
      : model(m), options(o), lag(actuator_lag), n(dof(m)), length((actuator_lag > 0 ? 3 : 2) * dof(m)),
        substeps(o.substeps),
        has_friction(smctune::has_friction(m)), directions(p), tangent_model(tm) {
    tangent.q.setZero(n, p);
    tangent.dq.setZero(n, p);
    tangent.tau_a.setZero(lag > 0 ? n : 0, p);
  }
  /// The state's length in y, the tangent's included.
  int total_length() const { return length * (1 + directions); }
  /// Block b of the tangent in y: 0 q, 1 dq, 2 tau_a (n x P, column-major).
  double* tangent_block(double* x, int b) const { return x + length + b * n * directions; }

  /// The tangent's right-hand side: dSq = Sdq, dSdq = FD's tangent (the joint torque's tangent less
  /// the friction's slope times Sdq), dSa = (command's - Sa) / T_a.
  void tangent_rhs(const double* x, double* dx, const Vec& dq, const Vec& qdd) {
    const int p = directions;
    using Block = Eigen::Map<const Eigen::MatrixXd>;
    const Block Sq(tangent_block(const_cast<double*>(x), 0), n, p), Sdq(tangent_block(const_cast<double*>(x), 1), n, p);
    Eigen::Map<Eigen::MatrixXd>(tangent_block(dx, 0), n, p) = Sdq;
    stage_q = Sq;  // in the kernels' fixed-capacity form
    stage_dq = Sdq;
    if (lag > 0) {
      const Block Sa(tangent_block(const_cast<double*>(x), 2), n, p);
      torque_tangent = Sa;
      Eigen::Map<Eigen::MatrixXd>(tangent_block(dx, 2), n, p) = (*held_tangent - Sa) / lag;
    } else {
      torque_tangent = *held_tangent;
    }
    if (has_friction) torque_tangent -= friction_slope(model, dq).asDiagonal() * stage_dq;
    forward_dynamics_tangent(*tangent_model, tangent_ws, VecN(q_of(x)), VecN(dq), VecN(qdd), stage_q, stage_dq,
                             torque_tangent, qdd_tangent);
    Eigen::Map<Eigen::MatrixXd>(tangent_block(dx, 1), n, p) = qdd_tangent;
  }
  Eigen::Map<const Vec> q_of(const double* x) const { return Eigen::Map<const Vec>(x, n); }
  /// The tangent into y (a restart) and back (after an advance).
  void load_tangent(double* x) {
    if (directions == 0) return;
    Eigen::Map<Eigen::MatrixXd>(tangent_block(x, 0), n, directions) = tangent.q;
    Eigen::Map<Eigen::MatrixXd>(tangent_block(x, 1), n, directions) = tangent.dq;
    if (lag > 0) Eigen::Map<Eigen::MatrixXd>(tangent_block(x, 2), n, directions) = tangent.tau_a;
  }
  bool tangent_held(const double* x) const {
    if (directions == 0) return true;
    const auto same = [&](int b, const TangentN& t) {
      return std::memcmp(tangent_block(const_cast<double*>(x), b), t.data(), n * directions * sizeof(double)) == 0;
    };
    return same(0, tangent.q) && same(1, tangent.dq) && (lag == 0 || same(2, tangent.tau_a));
  }
  void save_tangent(double* x) {
    if (directions == 0) return;
    tangent.q = Eigen::Map<const Eigen::MatrixXd>(tangent_block(x, 0), n, directions);
    tangent.dq = Eigen::Map<const Eigen::MatrixXd>(tangent_block(x, 1), n, directions);
    if (lag > 0) tangent.tau_a = Eigen::Map<const Eigen::MatrixXd>(tangent_block(x, 2), n, directions);
  }
  /// The joints, known at compile time on a UR set.
  int joints() const {
    if constexpr (Arm::kJoints > 0) return Arm::kJoints;
    else return n;
  }

  // x = (q, dq), dx = (dq, FD(q, dq, tau)); with a lag x = (q, dq, tau_a), the joint torque is
  // tau_a + tau and d tau_a/dt = (command - tau_a) / T_a. Exceptions never cross into SUNDIALS.
  static int rhs(realtype, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    const double* x = NV_DATA_S(y);
    double* dx = NV_DATA_S(ydot);
    const int n = self->joints();
    const Eigen::Map<const Vec> q(x, n), dq(x + n, n);
    try {
      const bool at_start = self->start_M && std::memcmp(x, self->start, 2 * n * sizeof(double)) == 0;
      if (at_start) ++self->terms_reused;
      // joint friction of the plant, if any, as a torque opposing dq (docs/SIMULATION.md)
      Vec tau_friction(n);
      const Vec* tau = &self->tau;
      if (self->lag > 0) {
        const Eigen::Map<const Vec> tau_a(x + 2 * n, n);
        tau_friction = tau_a + self->tau;
        if (self->has_friction) tau_friction -= friction_torque(self->model, dq);
        tau = &tau_friction;
        Eigen::Map<Vec>(dx + 2 * n, n) = (self->command - tau_a) / self->lag;
      } else if (self->has_friction) {
        tau_friction = self->tau - friction_torque(self->model, dq);
        tau = &tau_friction;
      }
      const Vec qdd = at_start ? forward_dynamics_from_terms(self->model, self->ws, *self->start_M, *self->start_nle, *tau)
                               : forward_dynamics(self->model, self->ws, q, dq, *tau);
      ++self->rhs_evals;
      if (!qdd.allFinite()) return 1;  // recoverable: the solver may retry a smaller step
      Eigen::Map<Vec> dq_out(dx, n), qdd_out(dx + n, n);
      dq_out = dq;
      qdd_out = qdd;
      if (self->directions > 0) self->tangent_rhs(x, dx, Vec(dq), qdd);
      return 0;
    } catch (...) {
      return -1;
    }
  }

  static void on_error(int, const char* module, const char* function, char* msg, void* user) {
    try {
      static_cast<Impl*>(user)->last_error = std::string(module ? module : "") + "." +
                                             (function ? function : "") + ": " + (msg ? msg : "");
    } catch (...) {  // nothing may unwind into SUNDIALS
    }
  }

  ~Impl() {  // also runs when the constructor below throws half-way
    if (mem) ARKStepFree(&mem);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

template <class Arm>
BasicPlantIntegrator<Arm>::BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options,
                                                double actuator_lag)
    : BasicPlantIntegrator(plant, options, actuator_lag, nullptr, 0) {}

template <class Arm>
BasicPlantIntegrator<Arm>::BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options,
                                                double actuator_lag, const ChainModel& tangent_model, int directions)
    : BasicPlantIntegrator(plant, options, actuator_lag, &tangent_model, directions) {
  if (options.method != IntegratorMethod::rk4)
    throw std::invalid_argument("PlantIntegrator: a tangent needs the rk4 method");
  if (directions < 1 || directions > kMaxTangentDirections || tangent_model.dof() != impl_->n)
    throw std::invalid_argument("PlantIntegrator: bad tangent directions or model");
}

template <class Arm>
BasicPlantIntegrator<Arm>::BasicPlantIntegrator(const typename Arm::Model& plant, const IntegratorOptions& options,
                                                double actuator_lag, const ChainModel* tangent_model, int directions)
    : impl_(std::make_unique<Impl>(plant, options, actuator_lag, tangent_model, directions)) {
  options.validate(Where("integrator options", "simulation"));
  if (!(actuator_lag >= 0 && std::isfinite(actuator_lag)))
    throw std::invalid_argument("PlantIntegrator: actuator lag must be finite and >= 0");
  Impl& s = *impl_;
  if (SUNContext_Create(nullptr, &s.ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
  s.y = N_VNew_Serial(s.total_length(), s.ctx);
  if (!s.y) throw std::runtime_error("N_VNew_Serial failed");
  N_VConst(0.0, s.y);
  // ARKStep's vectors are clones of y and inherit its operations; with a tangent, the same ones for
  // a length known at run time (element by element the same: the state keeps its bits)
  if (directions == 0) detail::use_fixed_length_ops(s.y);
  else detail::use_any_length_ops(s.y);
  s.mem = ARKStepCreate(&Impl::rhs, nullptr, 0.0, s.y, s.ctx);
  if (!s.mem) throw std::runtime_error("ARKStepCreate failed");
  ARKStepSetUserData(s.mem, &s);
  ARKStepSetErrHandlerFn(s.mem, &Impl::on_error, &s);  // never print to stderr
  if (options.method == IntegratorMethod::rk4) {
    // Classical RK4 through ARKStep (ERKStep in SUNDIALS 6.4.1 mistakes this table for FSAL).
    realtype c[4] = {0, 0.5, 0.5, 1};
    realtype A[16] = {0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1, 0};
    realtype b[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
    ARKodeButcherTable B = ARKodeButcherTable_Create(4, 4, 0, c, A, b, nullptr);
    const int flag = ARKStepSetTables(s.mem, 4, 0, nullptr, B);
    ARKodeButcherTable_Free(B);
    if (flag != ARK_SUCCESS) throw std::runtime_error("ARKStepSetTables failed");
    // Dense output of degree 0 (Lagrange): the value at the stop time is a copy of the step's
    // solution, and no right-hand side is stored for it (docs/SIMULATION.md).
    if (ARKStepSetInterpolantType(s.mem, ARK_INTERP_LAGRANGE) != ARK_SUCCESS ||
        ARKStepSetInterpolantDegree(s.mem, 0) != ARK_SUCCESS)
      throw std::runtime_error("ARKStepSetInterpolantType failed");
    ARKStepSetFixedStep(s.mem, 1.0);  // set per interval below
  } else {
    ARKStepSetTableNum(s.mem, ARKODE_DIRK_NONE, ARKODE_DORMAND_PRINCE_7_4_5);
    ARKStepSStolerances(s.mem, options.rtol, options.atol);
    ARKStepSetMaxNumSteps(s.mem, 20000);
  }
}

template <class Arm>
BasicPlantIntegrator<Arm>::~BasicPlantIntegrator() = default;

template <class Arm>
void BasicPlantIntegrator<Arm>::set_substeps(int substeps) {
  if (substeps < 1 || substeps > kMaxSubsteps) throw std::logic_error("PlantIntegrator: substeps out of range");
  impl_->substeps = substeps;
}

template <class Arm>
typename BasicPlantIntegrator<Arm>::StateTangent& BasicPlantIntegrator<Arm>::state_tangent() {
  return impl_->tangent;
}
template <class Arm>
void BasicPlantIntegrator<Arm>::hold_tangent(const TangentN& torque) { impl_->held_tangent = &torque; }

template <class Arm>
long BasicPlantIntegrator<Arm>::rhs_evaluations() const { return impl_->rhs_evals; }
template <class Arm>
long BasicPlantIntegrator<Arm>::restarts() const { return impl_->restarts; }
template <class Arm>
long BasicPlantIntegrator<Arm>::terms_reused() const { return impl_->terms_reused; }

template <class Arm>
bool BasicPlantIntegrator<Arm>::advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq) {
  if (impl_->lag > 0) throw std::logic_error("PlantIntegrator: a plant with an actuator lag takes advance_actuated");
  return advance(t0, t1, tau, q, dq, nullptr, nullptr, nullptr);
}

template <class Arm>
bool BasicPlantIntegrator<Arm>::advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat& M,
                                        const Vec& nle) {
  if (impl_->lag > 0) throw std::logic_error("PlantIntegrator: a plant with an actuator lag takes advance_actuated");
  return advance(t0, t1, tau, q, dq, &M, &nle, nullptr);
}

template <class Arm>
bool BasicPlantIntegrator<Arm>::advance_actuated(double t0, double t1, const Vec& command, const Vec& external, Vec& q,
                                                 Vec& dq, Vec& tau_a, const Mat* M, const Vec* nle) {
  if (!(impl_->lag > 0)) throw std::logic_error("PlantIntegrator: advance_actuated needs an actuator lag");
  impl_->command = command;
  return advance(t0, t1, external, q, dq, M, nle, &tau_a);
}

template <class Arm>
bool BasicPlantIntegrator<Arm>::advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat* M,
                                        const Vec* nle, Vec* tau_a) {
  Impl& s = *impl_;
  const int n = s.joints();
  if (tau.size() != n || q.size() != n || dq.size() != n)
    throw std::invalid_argument("PlantIntegrator: expected " + std::to_string(n) + " joint values");
  s.tau = tau;  // read by every right-hand side of this interval
  double* x = NV_DATA_S(s.y);
  Eigen::Map<Vec> q_state(x, n), dq_state(x + n, n);
  // rk4 continues from the state it holds when the caller passes that state back at the time it
  // stopped: every RK4 stage, the first included, is evaluated afresh in each step, so the held
  // torque of the previous interval is never reused (docs/SIMULATION.md). Otherwise (a run starts,
  // the state or the time was changed from outside, the last interval failed) and always for the
  // adaptive method (its step-size history and its first-same-as-last end-of-step derivative belong
  // to the previous torque), restart.
  const bool resume = s.options.method == IntegratorMethod::rk4 && s.held && t0 == s.t_held &&
                      std::memcmp(x, q.data(), n * sizeof(double)) == 0 &&
                      std::memcmp(x + n, dq.data(), n * sizeof(double)) == 0 &&
                      (!tau_a || std::memcmp(x + 2 * n, tau_a->data(), n * sizeof(double)) == 0) && s.tangent_held(x);
  s.held = false;
  int flag = ARK_SUCCESS;
  if (!resume) {
    q_state = q;
    dq_state = dq;
    if (tau_a) Eigen::Map<Vec>(x + 2 * n, n) = *tau_a;
    s.load_tangent(x);
    flag = ARKStepReset(s.mem, t0, s.y);  // also clears the stop time
    s.stop_time_set = false;
    ++s.restarts;
  }
  const bool rk4 = s.options.method == IntegratorMethod::rk4;
  if (flag == ARK_SUCCESS && rk4) flag = ARKStepSetFixedStep(s.mem, (t1 - t0) / s.substeps);
  // One rk4 step that ends exactly on t1 (t0 + (t1 - t0) == t1, true for t_k = k dt): one step in
  // ARK_ONE_STEP mode, whose result is the step's solution itself. Otherwise stop exactly at t1:
  // without a stop time the solver steps past the sample and interpolates back (SUNDIALS 6.4.1
  // keeps a reached stop time, so it is set again at every interval, and a single step after it
  // would be cut to nothing: once set, it is used until the next restart).
  const bool one_step = rk4 && s.substeps == 1 && !s.stop_time_set && t0 + (t1 - t0) == t1;
  if (flag == ARK_SUCCESS && !one_step) {
    flag = ARKStepSetStopTime(s.mem, t1);
    s.stop_time_set = true;
  }
  s.start_M = M;
  s.start_nle = nle;
  if (M) {
    std::memcpy(s.start, q.data(), n * sizeof(double));
    std::memcpy(s.start + n, dq.data(), n * sizeof(double));
  }
  realtype tret = t0;
  if (flag == ARK_SUCCESS)
    flag = ARKStepEvolve(s.mem, t1, s.y, &tret, one_step ? ARK_ONE_STEP : ARK_NORMAL);
  s.start_M = nullptr;
  s.start_nle = nullptr;
  if (flag != ARK_SUCCESS && flag != ARK_TSTOP_RETURN) {
    error_ = "SUNDIALS ARKStep failed (flag " + std::to_string(flag) + ") at t = " +
             std::to_string(tret) + (s.last_error.empty() ? "" : ": " + s.last_error);
    return false;
  }
  if (std::abs(tret - t1) > 1e-12 * std::max(1.0, std::abs(t1))) {
    error_ = "SUNDIALS ARKStep stopped at t = " + std::to_string(tret) + " before " +
             std::to_string(t1);
    return false;
  }
  q = q_state;
  dq = dq_state;
  if (tau_a) *tau_a = Eigen::Map<const Vec>(x + 2 * n, n);
  s.save_tangent(x);
  if (!q.allFinite() || !dq.allFinite() || (tau_a && !tau_a->allFinite())) {
    error_ = "non-finite plant state at t = " + std::to_string(t1);
    return false;
  }
  // The last step ended exactly on t1 (by itself, or snapped onto the stop time within roundoff)
  // and what we got is a copy of its solution (ARK_ONE_STEP, or the degree-0 output at the stop
  // time): the integrator holds (q, dq) at t1. Anything else restarts next time.
  realtype tcur = 0;
  s.held = s.options.method == IntegratorMethod::rk4 &&
           ARKStepGetCurrentTime(s.mem, &tcur) == ARK_SUCCESS && tcur == t1;
  s.t_held = t1;
  return true;
}

template class BasicPlantIntegrator<UrArm>;
template class BasicPlantIntegrator<ChainArm>;

}  // namespace smctune
