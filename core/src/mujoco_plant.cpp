// MuJoCo as a plant engine: the MJCF compiled by MuJoCo's own compiler, and stepped inside each
// control period with the held torque (docs/SIMULATION.md "Plant engines").
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "smctune/json_io.hpp"
#include "smctune/mjcf_chain.hpp"
#include "smctune/mujoco.hpp"

namespace smctune {
namespace {

// The last MuJoCo warning of this thread (fixed storage: a warning inside a step allocates nothing).
thread_local char t_warning[512] = "";

void on_mujoco_warning(const char* msg) {
  std::snprintf(t_warning, sizeof t_warning, "%s", msg ? msg : "");
}

// MuJoCo's default handler prints and calls exit(); this one throws, as MuJoCo's own model compiler
// and its Python bindings do. Our callers catch it at the call into MuJoCo.
[[noreturn]] void on_mujoco_error(const char* msg) {
  throw std::runtime_error(std::string("MuJoCo: ") + (msg ? msg : "error"));
}

const char* warning_name(int i) {
  switch (i) {
    case mjWARN_INERTIA: return "(near) singular inertia matrix";
    case mjWARN_CONTACTFULL: return "too many contacts";
    case mjWARN_CNSTRFULL: return "too many constraints";
    case mjWARN_VGEOMFULL: return "too many visual geoms";
    case mjWARN_BADQPOS: return "bad number in qpos";
    case mjWARN_BADQVEL: return "bad number in qvel";
    case mjWARN_BADQACC: return "bad number in qacc";
    case mjWARN_BADCTRL: return "bad number in ctrl";
    default: return "warning";
  }
}

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = &on_mujoco_warning;
    mju_user_error = &on_mujoco_error;
  });
}

std::string mujoco_version() { return mj_versionString(); }

// ---- the compiled model -----------------------------------------------------------------------

MujocoModel::MujocoModel(const RobotParams& params, const MujocoOptions& options, const Where& at)
    : mjcf_(to_mjcf(params, options)), options_(options) {
  compile(at, "parameter set \"" + params.name + "\"");
}

MujocoModel::MujocoModel(const UrdfRobot& robot, const MujocoOptions& options, const Where& at)
    : mjcf_(chain_to_mjcf(robot, options)), options_(options) {
  compile(at, "URDF arm \"" + robot.name + "\"");
}

MujocoModel::MujocoModel(const std::string& mjcf, const MujocoOptions& options, const std::string& file)
    : mjcf_(mjcf), options_(options) {
  compile(Where(file, "mjcf"), "the MJCF text");
}

void MujocoModel::compile(const Where& at, const std::string& value) {
  install_mujoco_handlers();
  // the text goes to MuJoCo through its virtual file system: nothing is written to disk
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "smctune.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(mjcf_.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot make a file in the virtual file system");
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], mjcf_.data(), mjcf_.size());
  char error[1000] = "";
  try {
    model_ = mj_loadXML(name, vfs.get(), error, sizeof error);
  } catch (const std::exception& e) {
    mj_deleteVFS(vfs.get());
    at.fail(std::string("MuJoCo rejected the model: ") + e.what(), value);
  }
  mj_deleteVFS(vfs.get());
  if (!model_) {
    std::string msg = error[0] ? error : "unknown error";
    for (char& c : msg)
      if (c == '\n' || c == '\r') c = ' ';  // one line
    at.fail("MuJoCo rejected the model: " + msg, value);
  }
  warning_ = error;
  if (model_->nq != model_->nv || model_->nv < 1 || model_->nv > kMaxJoints) {
    const int nv = model_->nv;
    mj_deleteModel(model_);
    model_ = nullptr;
    at.fail("MuJoCo's model must have 1 to " + std::to_string(kMaxJoints) + " hinge or slide joints (it has " +
                std::to_string(nv) + " degrees of freedom)",
            value);
  }
  tool_site_ = mj_name2id(model_, mjOBJ_SITE, "tool");
  if (tool_site_ < 0) {
    mj_deleteModel(model_);
    model_ = nullptr;
    at.fail("MuJoCo's model has no site \"tool\"", value);
  }
}

MujocoModel::~MujocoModel() {
  if (model_) mj_deleteModel(model_);
}

// ---- the plant --------------------------------------------------------------------------------

template <class Arm>
BasicMujocoPlant<Arm>::BasicMujocoPlant(const MujocoModel& model) : model_(model), n_(model.model()->nv) {
  if (Arm::kJoints > 0 && n_ != Arm::kJoints) throw std::logic_error("MujocoPlant: the model has another joint count");
  data_ = mj_makeData(model_.model());
  if (!data_) throw std::runtime_error("MuJoCo: mj_makeData failed");
}

template <class Arm>
BasicMujocoPlant<Arm>::~BasicMujocoPlant() {
  if (data_) mj_deleteData(data_);
}

template <class Arm>
bool BasicMujocoPlant<Arm>::advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq, const Mat&, const Vec&) {
  return advance(t0, t1, tau, q, dq);
}

template <class Arm>
bool BasicMujocoPlant<Arm>::advance(double t0, double t1, const Vec& tau, Vec& q, Vec& dq) {
  for (int i = 0; i < n_; ++i) data_->qfrc_applied[i] = tau[i];  // held for every step of the period
  return step(t0, t1, q, dq);
}

template <class Arm>
bool BasicMujocoPlant<Arm>::advance_actuated(double t0, double t1, const Vec& command, const Vec& external, Vec& q,
                                             Vec& dq, Vec& tau_a, const Mat*, const Vec*) {
  if (model_.model()->na != n_) throw std::logic_error("MujocoPlant: the model has no actuator lag");
  for (int i = 0; i < n_; ++i) {
    data_->ctrl[i] = command[i];
    data_->act[i] = tau_a[i];
    data_->qfrc_applied[i] = external[i];
  }
  if (!step(t0, t1, q, dq)) return false;
  for (int i = 0; i < n_; ++i) tau_a[i] = data_->act[i];
  if (!tau_a.allFinite()) {
    error_ = "non-finite actuator torque at t = " + format_value(t1);
    return false;
  }
  return true;
}

template <class Arm>
bool BasicMujocoPlant<Arm>::step(double t0, double t1, Vec& q, Vec& dq) {
  const mjModel* m = model_.model();
  mjData* d = data_;
  const double h = m->opt.timestep, period = t1 - t0;
  const double n = std::round(period / h);
  if (!(n >= 1) || std::abs(n * h - period) > 1e-9 * period) {
    error_ = "MuJoCo: the period " + format_value(period) + " s is not a multiple of the timestep " +
             format_value(h) + " s";
    return false;
  }
  for (int i = 0; i < n_; ++i) {
    d->qpos[i] = q[i];
    d->qvel[i] = dq[i];
  }
  d->time = t0;
  int before[mjNWARNING];
  for (int w = 0; w < mjNWARNING; ++w) before[w] = d->warning[w].number;
  t_warning[0] = '\0';
  try {
    for (long k = 0; k < static_cast<long>(n); ++k) {
      mj_step(m, d);
      ++steps_;
      for (int w = 0; w < mjNWARNING; ++w)
        if (d->warning[w].number != before[w]) {
          // MuJoCo resets the state on a bad qpos, qvel or qacc and goes on: that would hide a
          // diverged run, so the period fails here
          error_ = std::string("MuJoCo warning at t = ") + format_value(d->time) + " s: " +
                   warning_name(w) + (t_warning[0] ? std::string(" (") + t_warning + ")" : "");
          return false;
        }
    }
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
  for (int i = 0; i < n_; ++i) {
    q[i] = d->qpos[i];
    dq[i] = d->qvel[i];
  }
  if (!q.allFinite() || !dq.allFinite()) {
    error_ = "non-finite plant state at t = " + format_value(t1);
    return false;
  }
  return true;
}

template class BasicMujocoPlant<UrArm>;
template class BasicMujocoPlant<ChainArm>;

}  // namespace smctune
