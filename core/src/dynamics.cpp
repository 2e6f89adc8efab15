// Recursive Newton-Euler and composite-rigid-body algorithms on the standard-DH chain, written out in
// 3-vectors in link frames (Craig/Corke form) so that the right angles of the UR table cost nothing.
//
// Joint k (0-based) turns about z of frame k-1 through the origin O_{k-1}; link k is fixed to frame k.
// R_k = Rz(q_k) Rx(alpha_k) maps frame-k coordinates to frame k-1; p*_k = O_k - O_{k-1} in frame k;
// the joint axis in frame k is u_k = R_k^T e_z = (0, sin alpha_k, cos alpha_k).
#include "smctune/dynamics.hpp"

#include <cmath>

#include "smctune/kinematics.hpp"

namespace smctune {
namespace {

struct Rot {
  double c, s, ca, sa;
  /// R^T v = Rx(alpha)^T Rz(q)^T v
  Vec3 apply_t(const Vec3& v) const {
    const double x = c * v.x() + s * v.y(), y = -s * v.x() + c * v.y();
    return Vec3(x, ca * y + sa * v.z(), -sa * y + ca * v.z());
  }
  /// R v = Rz(q) Rx(alpha) v
  Vec3 apply(const Vec3& v) const {
    const double y = ca * v.y() - sa * v.z(), z = sa * v.y() + ca * v.z();
    return Vec3(c * v.x() - s * y, s * v.x() + c * y, z);
  }
  Mat3 matrix() const {
    Mat3 R;
    R << c, -s * ca, s * sa, s, c * ca, -c * sa, 0, sa, ca;
    return R;
  }
};

inline Rot rot(const RobotModel& model, const Workspace& ws, int k) {
  return {ws.c[k], ws.s[k], model.cos_alpha(k), model.sin_alpha(k)};
}

inline void update_trig(Workspace& ws, const Vec6& q) {
  for (int k = 0; k < kDof; ++k) {
    ws.c[k] = std::cos(q[k]);
    ws.s[k] = std::sin(q[k]);
  }
}

inline double axis_dot(const RobotModel& model, int k, const Vec3& v) {
  return model.sin_alpha(k) * v.y() + model.cos_alpha(k) * v.z();
}

/// tau = M qdd + C dq + g_scale * G, with trigonometry already in ws. Velocity terms are skipped
/// when `with_velocity` is false (dq treated as zero).
template <bool with_velocity>
Vec6 rnea(const RobotModel& model, Workspace& ws, const Vec6& dq, const Vec6& qdd, bool gravity) {
  Vec3 w = Vec3::Zero(), wd = Vec3::Zero();
  Vec3 vd = gravity ? Vec3(-model.gravity()) : Vec3::Zero();
  for (int k = 0; k < kDof; ++k) {
    const Rot R = rot(model, ws, k);
    const LinkInertia& L = model.link(k);
    const Vec3& ps = model.p_star(k);
    Vec3 wz = w, wdz = wd;
    if (with_velocity) {
      wz.z() += dq[k];
      wdz += dq[k] * Vec3(w.y(), -w.x(), 0);  // w x (e_z dq_k)
    }
    wdz.z() += qdd[k];
    vd = R.apply_t(vd);
    wd = R.apply_t(wdz);
    if (with_velocity) {
      w = R.apply_t(wz);
      vd += wd.cross(ps) + w.cross(w.cross(ps));
      ws.f[k] = L.mass * vd + wd.cross(L.first_moment) + w.cross(w.cross(L.first_moment));
      ws.n[k] = L.inertia_origin * wd + w.cross(L.inertia_origin * w) + L.first_moment.cross(vd);
    } else {
      vd += wd.cross(ps);
      ws.f[k] = L.mass * vd + wd.cross(L.first_moment);
      ws.n[k] = L.inertia_origin * wd + L.first_moment.cross(vd);
    }
  }
  Vec6 tau;
  Vec3 f = Vec3::Zero(), n = Vec3::Zero();
  for (int k = kDof - 1; k >= 0; --k) {
    if (k < kDof - 1) {
      const Rot R = rot(model, ws, k + 1);
      f = R.apply(f);
      n = R.apply(n);
    }
    f += ws.f[k];
    n += ws.n[k] + model.p_star(k).cross(f);
    tau[k] = axis_dot(model, k, n) + model.armature()[k] * qdd[k];
  }
  return tau;
}

inline Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

void crba(const RobotModel& model, Workspace& ws, Mat6& M) {
  // composite inertia of links k..5 about O_k in frame k
  for (int k = kDof - 1; k >= 0; --k) {
    const LinkInertia& L = model.link(k);
    ws.cm[k] = L.mass;
    ws.ch[k] = L.first_moment;
    ws.cI[k] = L.inertia_origin;
    if (k == kDof - 1) continue;
    const Rot R = rot(model, ws, k + 1);
    const Mat3 Rm = R.matrix();
    const double m = ws.cm[k + 1];
    const Vec3 h = R.apply(ws.ch[k + 1]);
    const Vec3 p = R.apply(model.p_star(k + 1));  // O_{k+1} - O_k in frame k
    const Mat3 P = skew(p), H = skew(h);
    ws.cm[k] += m;
    ws.ch[k] += h + m * p;
    ws.cI[k] += Rm * ws.cI[k + 1] * Rm.transpose() - P * H - H * P - m * P * P;
  }
  for (int k = 0; k < kDof; ++k) {
    const Vec3 u(0, model.sin_alpha(k), model.cos_alpha(k));
    const Vec3& ps = model.p_star(k);
    const Vec3 v = u.cross(ps);  // velocity of O_k for a unit rate of joint k
    Vec3 f = ws.cm[k] * v + u.cross(ws.ch[k]);
    Vec3 n = ws.cI[k] * u + ws.ch[k].cross(v) + ps.cross(f);  // about O_{k-1}
    M(k, k) = u.dot(n) + model.armature()[k];
    for (int j = k - 1; j >= 0; --j) {
      const Rot R = rot(model, ws, j + 1);
      f = R.apply(f);
      n = R.apply(n) + model.p_star(j).cross(f);
      M(j, k) = M(k, j) = axis_dot(model, j, n);
    }
  }
}

}  // namespace

Vec6 inverse_dynamics(const RobotModel& model, Workspace& ws, const Vec6& q, const Vec6& dq,
                      const Vec6& qdd) {
  update_trig(ws, q);
  return rnea<true>(model, ws, dq, qdd, true);
}

Vec6 gravity_torque(const RobotModel& model, Workspace& ws, const Vec6& q) {
  update_trig(ws, q);
  return rnea<false>(model, ws, Vec6::Zero(), Vec6::Zero(), true);
}

Vec6 coriolis_torque(const RobotModel& model, Workspace& ws, const Vec6& q, const Vec6& dq) {
  update_trig(ws, q);
  return rnea<true>(model, ws, dq, Vec6::Zero(), false);
}

Vec6 nonlinear_effects(const RobotModel& model, Workspace& ws, const Vec6& q, const Vec6& dq) {
  update_trig(ws, q);
  return rnea<true>(model, ws, dq, Vec6::Zero(), true);
}

void mass_matrix(const RobotModel& model, Workspace& ws, const Vec6& q, Mat6& M) {
  update_trig(ws, q);
  crba(model, ws, M);
}

Mat6 mass_matrix(const RobotModel& model, Workspace& ws, const Vec6& q) {
  Mat6 M;
  mass_matrix(model, ws, q, M);
  return M;
}

Vec6 forward_dynamics(const RobotModel& model, Workspace& ws, const Vec6& q, const Vec6& dq,
                      const Vec6& tau) {
  update_trig(ws, q);
  crba(model, ws, ws.M);
  ws.bias = rnea<true>(model, ws, dq, Vec6::Zero(), true);
  ws.llt.compute(ws.M);
  return ws.llt.solve(tau - ws.bias);
}

double kinetic_energy(const RobotModel& model, Workspace& ws, const Vec6& q, const Vec6& dq) {
  mass_matrix(model, ws, q, ws.M);
  return 0.5 * dq.dot(ws.M * dq);
}

double potential_energy(const RobotModel& model, const Vec6& q) {
  LinkFrames f;
  forward_kinematics(model, q, f);
  double U = 0;
  for (int k = 0; k < kDof; ++k) {
    const LinkInertia& L = model.link(k);
    const Vec3 moment = f.frames[k].linear() * L.first_moment + L.mass * f.frames[k].translation();
    U -= model.gravity().dot(moment);
  }
  return U;
}

}  // namespace smctune
