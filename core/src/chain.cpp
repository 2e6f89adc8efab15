// The generic chain kernels (chain.hpp, docs/CHAIN.md): recursive Newton-Euler and the composite
// rigid body algorithm in 3-vectors in link-fixed "kernel frames" whose z axis is the joint axis.
//
// Joint k (0-based here) moves kernel frame k relative to kernel frame k-1 by
//   R_k = F_k Rz(q_k), p_k = p0_k            (revolute)
//   R_k = F_k,         p_k = p0_k + q_k F_k e_z  (prismatic)
// with F_k, p0_k constants (ChainModel::Joint); R_k maps frame-k coordinates to frame k-1 and p_k is
// the origin O_k seen from O_{k-1} in frame k-1. Link k is fixed to frame k; its mass properties
// are stored about O_k. The joint's motion in frame k is e_z (rotation or translation).
//
// The joint transforms and the RNEA are templates on the scalar type: double for the kernels, and a
// ceres::Jet (a value and 8 derivatives) for the directional derivatives, so that one recursion
// serves both. The model's constants (F, p0, inertias) stay double; Jets meet them in mixed products.
#include "smctune/chain.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <Eigen/Eigenvalues>
#include <ceres/jet.h>

#include "smctune/detail/trig.hpp"
#include "smctune/json_io.hpp"

namespace smctune {

using chain_detail::JointRotation;
using chain_detail::JointTransforms;
using chain_detail::M3;
using chain_detail::M3T;
using chain_detail::S3;
using chain_detail::V3;
using chain_detail::V3T;

namespace {

// ---- small fixed-size algebra -------------------------------------------------------------
// The vector operations take the scalar types of their operands apart, so that a Jet vector meets
// a double one (a model constant) in Jet-by-double products; on doubles they are plain arithmetic.

template <class A, class B>
using Sum = decltype(std::declval<A>() + std::declval<B>());
template <class A, class B>
using Product = decltype(std::declval<A>() * std::declval<B>());

template <class A, class B>
inline V3T<Sum<A, B>> operator+(const V3T<A>& a, const V3T<B>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class A, class B>
inline V3T<Sum<A, B>> operator-(const V3T<A>& a, const V3T<B>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class A, class B>
inline V3T<A>& operator+=(V3T<A>& a, const V3T<B>& b) { return a = a + b; }
template <class A, class B>
inline V3T<Product<A, B>> operator*(const A& k, const V3T<B>& a) { return {k * a.x, k * a.y, k * a.z}; }
template <class A, class B>
inline V3T<Product<A, B>> cross(const V3T<A>& a, const V3T<B>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
/// R v
template <class T>
inline V3T<T> mul(const M3T<T>& R, const V3T<T>& v) {
  return {R.m[0][0] * v.x + R.m[0][1] * v.y + R.m[0][2] * v.z,
          R.m[1][0] * v.x + R.m[1][1] * v.y + R.m[1][2] * v.z,
          R.m[2][0] * v.x + R.m[2][1] * v.y + R.m[2][2] * v.z};
}
/// R^T v
template <class T>
inline V3T<T> mul_t(const M3T<T>& R, const V3T<T>& v) {
  return {R.m[0][0] * v.x + R.m[1][0] * v.y + R.m[2][0] * v.z,
          R.m[0][1] * v.x + R.m[1][1] * v.y + R.m[2][1] * v.z,
          R.m[0][2] * v.x + R.m[1][2] * v.y + R.m[2][2] * v.z};
}
/// A B
inline M3 mul(const M3& A, const M3& B) {
  M3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C.m[i][j] = A.m[i][0] * B.m[0][j] + A.m[i][1] * B.m[1][j] + A.m[i][2] * B.m[2][j];
  return C;
}
/// S v for symmetric S
template <class T>
inline V3T<T> mul(const S3& S, const V3T<T>& v) {
  return {S.xx * v.x + S.xy * v.y + S.xz * v.z, S.xy * v.x + S.yy * v.y + S.yz * v.z,
          S.xz * v.x + S.yz * v.y + S.zz * v.z};
}
/// R S R^T
inline S3 conjugate(const M3& R, const S3& S) {
  double T[3][3];  // R S
  for (int i = 0; i < 3; ++i) {
    const double a = R.m[i][0], b = R.m[i][1], c = R.m[i][2];
    T[i][0] = a * S.xx + b * S.xy + c * S.xz;
    T[i][1] = a * S.xy + b * S.yy + c * S.yz;
    T[i][2] = a * S.xz + b * S.yz + c * S.zz;
  }
  auto e = [&](int i, int j) { return T[i][0] * R.m[j][0] + T[i][1] * R.m[j][1] + T[i][2] * R.m[j][2]; };
  return {e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)};
}

V3 v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 vec3(const V3& v) { return Vec3(v.x, v.y, v.z); }
M3 m3(const Mat3& A) {
  M3 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.m[i][j] = A(i, j);
  return R;
}
Mat3 mat3(const M3& R) {
  Mat3 A;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = R.m[i][j];
  return A;
}
S3 s3(const Mat3& A) {  // the symmetric part
  const Mat3 S = 0.5 * (A + A.transpose());
  return {S(0, 0), S(1, 1), S(2, 2), S(0, 1), S(0, 2), S(1, 2)};
}
/// A double constant as scalar type T (a Jet with zero derivatives).
template <class T>
V3T<T> lift(const V3& v) {
  return {T(v.x), T(v.y), T(v.z)};
}
template <class T>
M3T<T> lift(const M3& A) {
  M3T<T> R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.m[i][j] = T(A.m[i][j]);
  return R;
}

// ---- joint values of a scalar type ----------------------------------------------------------

/// Joint values of scalar type T: the API's VecN for double, a fixed array of Jets otherwise.
template <class T>
using JointValues = std::conditional_t<std::is_same_v<T, double>, VecN, std::array<T, kMaxJoints>>;

/// n joint values of type T (uninitialised doubles, zero Jets).
template <class T>
JointValues<T> joint_values(int n) {
  if constexpr (std::is_same_v<T, double>) {
    return VecN(n);
  } else {
    static_cast<void>(n);
    return {};
  }
}

// ---- input checks -------------------------------------------------------------------------

void check_size(const char* function, const char* what, const VecN& v, int n) {
  if (v.size() != n)
    throw std::invalid_argument(std::string(function) + ": " + what + ": expected " + std::to_string(n) +
                                " joint values, got " + std::to_string(v.size()));
}

/// Directions of a tangent: n rows, P columns.
void check_directions(const char* function, const char* what, const TangentN& D, int n, Eigen::Index P) {
  if (D.rows() != n || D.cols() != P)
    throw std::invalid_argument(std::string(function) + ": " + what + ": expected " + std::to_string(n) + " x " +
                                std::to_string(P) + " (joints x directions), got " + std::to_string(D.rows()) +
                                " x " + std::to_string(D.cols()));
}

/// A tangent kernel's state and its directions of q and dq (P = dQ's columns).
void check_tangent(const char* function, const ChainModel& model, const VecN& q, const VecN& dq, const VecN& qdd,
                   const TangentN& dQ, const TangentN& dV) {
  const int n = model.dof();
  check_size(function, "q", q, n);
  check_size(function, "dq", dq, n);
  check_size(function, "qdd", qdd, n);
  check_directions(function, "dQ", dQ, n, dQ.cols());
  check_directions(function, "dV", dV, n, dQ.cols());
}

// ---- joint transforms of q ----------------------------------------------------------------

/// sin and cos of a joint value: fast_sincos for doubles (detail/trig.hpp, shared with the UR
/// kernels); for a Jet its own sin and cos (ceres), which carry the exact derivatives.
inline void sin_cos(double x, double& s, double& c) { detail::fast_sincos(x, s, c); }
template <int K>
inline void sin_cos(const ceres::Jet<double, K>& x, ceres::Jet<double, K>& s, ceres::Jet<double, K>& c) {
  s = sin(x);
  c = cos(x);
}

/// cos q_k, sin q_k of every revolute joint and p_k of every joint at q, into X, and R_k for every
/// joint if `all_rotations` (kinematics), else only for those of JointRotation::general.
template <int N, bool all_rotations = false, class T>
inline void update_transforms(const ChainModel& model, JointTransforms<T>& X, const JointValues<T>& q) {
  const int n = N > 0 ? N : model.dof();
#pragma GCC unroll 12
  for (int k = 0; k < n; ++k) {
    const ChainModel::Joint& J = model.joint(k);
    const M3& F = J.F;
    const auto i = static_cast<std::size_t>(k);
    M3T<T>& R = X.R[i];
    if (J.revolute != 0) {
      T s, c;
      sin_cos(q[k], s, c);
      X.cos_q[i] = c;
      X.sin_q[i] = s;
      if (all_rotations || J.rotation == JointRotation::general) {
        for (int r = 0; r < 3; ++r) {  // F Rz(q): columns c F0 + s F1, -s F0 + c F1, F2
          R.m[r][0] = c * F.m[r][0] + s * F.m[r][1];
          R.m[r][1] = c * F.m[r][1] - s * F.m[r][0];
          R.m[r][2] = T(F.m[r][2]);
        }
      }
      X.p[i] = lift<T>(J.p);
    } else {
      R = lift<T>(F);
      X.p[i] = J.p + q[k] * V3{F.m[0][2], F.m[1][2], F.m[2][2]};
    }
  }
}

// ---- the joint rotation R_k = F_k Rz(q_k), by its shape ------------------------------------
// For F = Rx(0), Rx(pi/2), Rx(pi), Rx(3 pi/2): R v = Rx (Rz v) and R' v = Rz' (Rx' v), where Rx
// only swaps and negates coordinates. A kernel dispatches on the shape once per joint (by_shape) and
// turns every vector of that joint with the shape's code.

/// One joint's rotation at the current q: R (read for general joints only), cos q, sin q.
template <class T>
struct Turn {
  const M3T<T>& R;
  T c, s;
  Turn(const JointTransforms<T>& X, std::size_t k) : R(X.R[k]), c(X.cos_q[k]), s(X.sin_q[k]) {}
};

/// R v: a vector of frame k in frame k-1.
template <JointRotation shape, class Scalar>
inline V3T<Scalar> turn(const Turn<Scalar>& T, const V3T<Scalar>& v) {
  if constexpr (shape == JointRotation::general) {
    return mul(T.R, v);
  } else {
    const V3T<Scalar> u{T.c * v.x - T.s * v.y, T.s * v.x + T.c * v.y, v.z};  // Rz v
    if constexpr (shape == JointRotation::rx90) return {u.x, -u.z, u.y};
    if constexpr (shape == JointRotation::rx180) return {u.x, -u.y, -u.z};
    if constexpr (shape == JointRotation::rx270) return {u.x, u.z, -u.y};
    return u;
  }
}

/// R' v: a vector of frame k-1 in frame k.
template <JointRotation shape, class Scalar>
inline V3T<Scalar> turn_t(const Turn<Scalar>& T, const V3T<Scalar>& v) {
  if constexpr (shape == JointRotation::general) {
    return mul_t(T.R, v);
  } else {
    V3T<Scalar> u = v;  // Rx' v
    if constexpr (shape == JointRotation::rx90) u = {v.x, v.z, -v.y};
    if constexpr (shape == JointRotation::rx180) u = {v.x, -v.y, -v.z};
    if constexpr (shape == JointRotation::rx270) u = {v.x, -v.z, v.y};
    return {T.c * u.x + T.s * u.y, T.c * u.y - T.s * u.x, u.z};
  }
}

/// R S R': a symmetric tensor of frame k in frame k-1 (the CRBA's, doubles only).
template <JointRotation shape>
inline S3 turn(const Turn<double>& R, const S3& S) {
  if constexpr (shape == JointRotation::general) {
    return conjugate(R.R, S);
  } else {
    const double c = R.c, s = R.s;
    // A = Rz S (first two rows), T = A Rz'
    const double a00 = c * S.xx - s * S.xy, a01 = c * S.xy - s * S.yy;
    const double a10 = s * S.xx + c * S.xy, a11 = s * S.xy + c * S.yy;
    const S3 T{c * a00 - s * a01, s * a10 + c * a11, S.zz, s * a00 + c * a01, c * S.xz - s * S.yz, s * S.xz + c * S.yz};
    // Rx T Rx'
    if constexpr (shape == JointRotation::rx90) return {T.xx, T.zz, T.yy, -T.xz, T.xy, -T.yz};
    if constexpr (shape == JointRotation::rx180) return {T.xx, T.yy, T.zz, -T.xy, -T.xz, T.yz};
    if constexpr (shape == JointRotation::rx270) return {T.xx, T.zz, T.yy, T.xz, -T.xy, -T.yz};
    return T;
  }
}

/// Calls body(std::integral_constant<JointRotation, shape>) for the joint's shape.
template <class Body>
inline void by_shape(const ChainModel::Joint& J, Body&& body) {
  using std::integral_constant;
  switch (J.rotation) {
    case JointRotation::rx0: body(integral_constant<JointRotation, JointRotation::rx0>{}); break;
    case JointRotation::rx90: body(integral_constant<JointRotation, JointRotation::rx90>{}); break;
    case JointRotation::rx180: body(integral_constant<JointRotation, JointRotation::rx180>{}); break;
    case JointRotation::rx270: body(integral_constant<JointRotation, JointRotation::rx270>{}); break;
    default: body(integral_constant<JointRotation, JointRotation::general>{}); break;
  }
}

// ---- recursions ---------------------------------------------------------------------------

/// tau = M qdd + C dq + G (G if `gravity`), transforms already in X. Velocity terms are compiled
/// out without `with_velocity` (dq taken as zero), acceleration terms without `with_accel`.
template <int N, bool with_velocity, bool with_accel, class Scalar>
JointValues<Scalar> rnea(const ChainModel& model, const JointTransforms<Scalar>& X,
                         const JointValues<Scalar>& dq, const JointValues<Scalar>& qdd, bool gravity) {
  using V = V3T<Scalar>;
  const int n = N > 0 ? N : model.dof();
  const V zero = lift<Scalar>(V3{0, 0, 0});
  V w = zero, wd = zero;
  V vd = gravity ? lift<Scalar>(-1.0 * v3(model.gravity())) : zero;  // gravity as a base acceleration
  V F[kMaxJoints], Nm[kMaxJoints];  // inertial force and moment about O_k of link k, frame k
#pragma GCC unroll 12
  for (int k = 0; k < n; ++k) {
    const ChainModel::Joint& J = model.joint(k);
    const auto i = static_cast<std::size_t>(k);
    const V& p = X.p[i];
    // acceleration of O_k in frame k-1, then everything in frame k
    V a = vd;
    if (with_velocity || with_accel) a += cross(wd, p);
    if (with_velocity) a += cross(w, cross(w, p));
    const Turn T(X, i);
    by_shape(J, [&](auto shape) {
      // a joint of a shape other than general is revolute: its type's terms are left out
      constexpr bool revolute_only = decltype(shape)::value != JointRotation::general;
      vd = turn_t<decltype(shape)::value>(T, a);
      if (with_velocity || with_accel) {
        const V wk = turn_t<decltype(shape)::value>(T, w);
        wd = turn_t<decltype(shape)::value>(T, wd);
        w = wk;
        if (with_velocity && revolute_only) {
          const Scalar rate = dq[k];
          w.z += rate;
          wd.x += rate * wk.y;  // wk x (e_z rate)
          wd.y -= rate * wk.x;
        } else if (with_velocity) {
          const Scalar rate = dq[k];
          w.z += J.revolute * rate;
          wd.x += J.revolute * rate * wk.y;
          wd.y -= J.revolute * rate * wk.x;
          vd.x += J.prismatic * 2 * rate * wk.y;  // Coriolis 2 w x (e_z rate)
          vd.y -= J.prismatic * 2 * rate * wk.x;
        }
        if (with_accel && revolute_only) {
          wd.z += qdd[k];
        } else if (with_accel) {
          wd.z += J.revolute * qdd[k];
          vd.z += J.prismatic * qdd[k];
        }
      }
    });
    if (with_velocity || with_accel) {
      F[k] = J.mass * vd + cross(wd, J.h);
      Nm[k] = mul(J.I, wd) + cross(J.h, vd);
      if (with_velocity) {
        F[k] += cross(w, cross(w, J.h));
        Nm[k] += cross(w, mul(J.I, w));
      }
    } else {
      F[k] = J.mass * vd;
      Nm[k] = cross(J.h, vd);
    }
  }
  JointValues<Scalar> tau = joint_values<Scalar>(n);
  V f = zero, m = zero;
#pragma GCC unroll 12
  for (int k = n - 1; k >= 0; --k) {
    if (k < n - 1) {  // the force of link k+1 on link k, moved into frame k about O_k
      const auto i = static_cast<std::size_t>(k + 1);
      const Turn T(X, i);
      by_shape(model.joint(k + 1), [&](auto shape) {
        f = turn<decltype(shape)::value>(T, f);
        m = turn<decltype(shape)::value>(T, m) + cross(X.p[i], f);
      });
    }
    f += F[k];
    m += Nm[k];
    const ChainModel::Joint& J = model.joint(k);
    tau[k] = J.prismatic != 0 ? f.z : m.z;
    if (with_accel) tau[k] += J.armature * qdd[k];
  }
  return tau;
}

/// M(q) by the composite rigid body algorithm, transforms already in ws.
template <int N>
void crba(const ChainModel& model, const ChainWorkspace& ws, MatN& M) {
  const int n = N > 0 ? N : model.dof();
  if (n > kMaxJoints) __builtin_unreachable();
  M.resize(n, n);
  // composite body of links k..n-1 about O_k in frame k: mass, first moment, rotational inertia
  double cm[kMaxJoints];
  V3 ch[kMaxJoints];
  S3 cI[kMaxJoints];
#pragma GCC unroll 12
  for (int k = n - 1; k >= 0; --k) {
    const ChainModel::Joint& J = model.joint(k);
    cm[k] = J.mass;
    ch[k] = J.h;
    cI[k] = J.I;
    if (k == n - 1) continue;
    const auto i = static_cast<std::size_t>(k + 1);
    const ChainModel::Joint& Jn = model.joint(k + 1);
    const V3& p = ws.p[i];
    const double m = cm[k + 1];
    const Turn Tn(ws, i);
    V3 h;
    S3 C;
    by_shape(Jn, [&](auto shape) {
      h = turn<decltype(shape)::value>(Tn, ch[k + 1]);
      C = turn<decltype(shape)::value>(Tn, cI[k + 1]);
    });
    // parallel axes from O_{k+1} to O_k = O_{k+1} - p:
    //   I_k = I_{k+1} + (2 p.h + m p.p) 1 - (h p' + p h') - m p p'
    const double diag = 2 * dot(p, h) + m * dot(p, p);
    S3& T = cI[k];
    T.xx += C.xx + diag - 2 * h.x * p.x - m * p.x * p.x;
    T.yy += C.yy + diag - 2 * h.y * p.y - m * p.y * p.y;
    T.zz += C.zz + diag - 2 * h.z * p.z - m * p.z * p.z;
    T.xy += C.xy - (h.x * p.y + p.x * h.y) - m * p.x * p.y;
    T.xz += C.xz - (h.x * p.z + p.x * h.z) - m * p.x * p.z;
    T.yz += C.yz - (h.y * p.z + p.y * h.z) - m * p.y * p.z;
    cm[k] += m;
    ch[k] += h + m * p;
  }
  // column k: the momentum (f, m) of the composite body k.. for a unit rate of joint k (about O_k,
  // frame k), then moved towards the base one joint at a time; M_jk is its joint-j component.
  // revolute (w = e_z): f = e_z x h, m = I e_z; prismatic (v = e_z): f = m e_z, m = h x e_z
  V3 f[kMaxJoints], m[kMaxJoints];
#pragma GCC unroll 12
  for (int k = 0; k < n; ++k) {
    const ChainModel::Joint& Jk = model.joint(k);
    const double r = Jk.revolute, t = Jk.prismatic;
    f[k] = {-r * ch[k].y, r * ch[k].x, t * cm[k]};
    m[k] = {r * cI[k].xz + t * ch[k].y, r * cI[k].yz - t * ch[k].x, r * cI[k].zz};
    M(k, k) = r * m[k].z + t * f[k].z + Jk.armature;
  }
  // row by row from the tip, so that each joint's rotation is dispatched once for all columns
#pragma GCC unroll 12
  for (int j = n - 2; j >= 0; --j) {
    const auto i = static_cast<std::size_t>(j + 1);
    const Turn T(ws, i);
    const V3& p = ws.p[i];
    const ChainModel::Joint& Jj = model.joint(j);
    by_shape(model.joint(j + 1), [&](auto shape) {
#pragma GCC unroll 12
      for (int k = j + 1; k < n; ++k) {
        f[k] = turn<decltype(shape)::value>(T, f[k]);
        m[k] = turn<decltype(shape)::value>(T, m[k]) + cross(p, f[k]);
        M(j, k) = M(k, j) = Jj.prismatic != 0 ? f[k].z : m[k].z;
      }
    });
  }
}

/// M = L D L' (L unit lower triangular, D diagonal; M is positive definite for every valid chain),
/// without square roots: below the diagonal L, above it the unscaled L D (L[j][i] = L_ij D_j), on
/// it 1/D. Reads M's lower triangle only.
template <int N>
void ldlt_factor(const MatN& M, double (&L)[kMaxJoints][kMaxJoints]) {
  const int n = N > 0 ? N : static_cast<int>(M.rows());
  if (n > kMaxJoints) __builtin_unreachable();
#pragma GCC unroll 12
  for (int j = 0; j < n; ++j) {
    double d = M(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[k][j];
    assert(d > 0);
    const double inv = 1.0 / d;
    L[j][j] = inv;
    for (int i = j + 1; i < n; ++i) {
      double y = M(i, j);
      for (int k = 0; k < j; ++k) y -= L[i][k] * L[k][j];
      L[j][i] = y;
      L[i][j] = y * inv;
    }
  }
}

/// b := M^-1 b with M's factor from ldlt_factor.
template <int N>
void ldlt_solve(const double (&L)[kMaxJoints][kMaxJoints], VecN& b) {
  const int n = N > 0 ? N : static_cast<int>(b.size());
  if (n > kMaxJoints) __builtin_unreachable();
#pragma GCC unroll 12
  for (int i = 0; i < n; ++i) {  // L z = b
    double x = b[i];
    for (int k = 0; k < i; ++k) x -= L[i][k] * b[k];
    b[i] = x;
  }
#pragma GCC unroll 12
  for (int i = n - 1; i >= 0; --i) {  // L' x = D^-1 z
    double x = b[i] * L[i][i];
    for (int k = i + 1; k < n; ++k) x -= L[k][i] * b[k];
    b[i] = x;
  }
}

/// 1/2 dq' M dq from the link velocities, transforms already in ws.
template <int N>
double kinetic(const ChainModel& model, const ChainWorkspace& ws, const VecN& dq) {
  const int n = N > 0 ? N : model.dof();
  V3 w{0, 0, 0}, v{0, 0, 0};  // angular velocity, velocity of O_k
  double T = 0;
#pragma GCC unroll 12
  for (int k = 0; k < n; ++k) {
    const ChainModel::Joint& J = model.joint(k);
    const auto i = static_cast<std::size_t>(k);
    const Turn Tk(ws, i);
    const V3 a = v + cross(w, ws.p[i]);
    by_shape(J, [&](auto shape) {
      v = turn_t<decltype(shape)::value>(Tk, a);
      w = turn_t<decltype(shape)::value>(Tk, w);
    });
    w.z += J.revolute * dq[k];
    v.z += J.prismatic * dq[k];
    // 1/2 m v.v + v.(w x h) + 1/2 w.I w, and the rotor's 1/2 armature dq^2
    T += 0.5 * J.mass * dot(v, v) + dot(v, cross(w, J.h)) + 0.5 * dot(w, mul(J.I, w)) +
         0.5 * J.armature * dq[k] * dq[k];
  }
  return T;
}

/// Kernel frame k in the base frame for every k (rotation, origin), transforms already in ws.
void base_frames(const ChainModel& model, const ChainWorkspace& ws, M3* Rb, V3* ob) {
  M3 R = ws.R[0];
  V3 o = ws.p[0];
  Rb[0] = R;
  ob[0] = o;
  for (int k = 1; k < model.dof(); ++k) {
    o = o + mul(R, ws.p[static_cast<std::size_t>(k)]);
    R = mul(R, ws.R[static_cast<std::size_t>(k)]);
    Rb[k] = R;
    ob[k] = o;
  }
}

/// Calls body(std::integral_constant<int, N>) with N = the chain's joints (fixed-size loops) or
/// N = 0 (run-time loops: they read model.dof()), as the model's options choose.
template <class Body>
decltype(auto) dispatch(const ChainModel& model, Body&& body) {
  using std::integral_constant;
  const ChainKernels kernels = model.options().kernels;
  if (kernels == ChainKernels::fixed_size ||
      (kernels == ChainKernels::automatic && model.dof() <= kMaxUnrolledJoints)) {
    switch (model.dof()) {
      case 1: return body(integral_constant<int, 1>{});
      case 2: return body(integral_constant<int, 2>{});
      case 3: return body(integral_constant<int, 3>{});
      case 4: return body(integral_constant<int, 4>{});
      case 5: return body(integral_constant<int, 5>{});
      case 6: return body(integral_constant<int, 6>{});
      case 7: return body(integral_constant<int, 7>{});
      case 8: return body(integral_constant<int, 8>{});
      case 9: return body(integral_constant<int, 9>{});
      case 10: return body(integral_constant<int, 10>{});
      case 11: return body(integral_constant<int, 11>{});
      case 12: return body(integral_constant<int, 12>{});
      default: break;
    }
  }
  return body(integral_constant<int, 0>{});
}

// ---- directional derivatives ----------------------------------------------------------------

/// The tangent kernels' scalar: a value and 8 derivatives, 8 directions a pass.
constexpr int kJetWidth = 8;
using Jet = ceres::Jet<double, kJetWidth>;

/// The directional derivatives of the RNEA (gravity and armature included) into dtau (n x P), the
/// columns of dQ, dV and dA (null: qdd held) taken kJetWidth at a time, the last pass padded with
/// zero directions; tau from the first pass's values if `tau` is not null. Sizes checked by the
/// caller. The loops run over model.dof() whatever the model's ChainKernels: unrolled for the
/// Panda's 7 joints, the Jet recursion measured 13 % slower.
void rnea_tangent(const ChainModel& model, const VecN& q, const VecN& dq, const VecN& qdd, const TangentN& dQ,
                  const TangentN& dV, const TangentN* dA, TangentN& dtau, VecN* tau) {
  const int n = model.dof();
  const int P = static_cast<int>(dQ.cols());
  dtau.resize(n, P);
  if (tau) tau->resize(n);
  JointTransforms<Jet> X;
  JointValues<Jet> qj, dqj, qddj;
  for (int c0 = 0; c0 == 0 || c0 < P; c0 += kJetWidth) {  // one pass without directions too, for tau
    const int width = std::min(kJetWidth, P - c0);
    auto seed = [&](const VecN& x, const TangentN* D, JointValues<Jet>& out) {
      for (int k = 0; k < n; ++k) {
        Jet& e = out[static_cast<std::size_t>(k)];
        e = Jet(x[k]);
        if (D)
          for (int c = 0; c < width; ++c) e.v[c] = (*D)(k, c0 + c);
      }
    };
    seed(q, &dQ, qj);
    seed(dq, &dV, dqj);
    seed(qdd, dA, qddj);
    update_transforms<0>(model, X, qj);
    const JointValues<Jet> t = rnea<0, true, true>(model, X, dqj, qddj, true);
    for (int k = 0; k < n; ++k) {
      const Jet& e = t[static_cast<std::size_t>(k)];
      for (int c = 0; c < width; ++c) dtau(k, c0 + c) = e.v[c];
      if (tau && c0 == 0) (*tau)[k] = e.a;
    }
  }
}

// ---- validation ---------------------------------------------------------------------------

void check_rotation(const Where& at, const Mat3& R) {
  if (!R.allFinite() || (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9 || !(R.determinant() > 0))
    at.fail("must be a rotation (orthonormal within 1e-9, determinant +1)", format_matrix(R));
}

void check_vector(const Where& at, const Vec3& v, double limit) {
  for (std::size_t k = 0; k < 3; ++k) at[k].check_range(v[static_cast<Eigen::Index>(k)], -limit, limit);
}

void check_inertia(const Where& at, const Mat3& I) {
  if (!I.allFinite()) at.fail("must be finite", format_matrix(I));
  const double scale = I.cwiseAbs().maxCoeff();
  if (!(scale <= kMaxInertia)) at.fail("must have entries in [-1e4, 1e4] kg m^2", format_matrix(I));
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(scale, 1e-300))
    at.fail("must be symmetric", format_matrix(I));
  const Vec3 e = Eigen::SelfAdjointEigenSolver<Mat3>(I, Eigen::EigenvaluesOnly).eigenvalues();  // ascending
  if (!(e[0] > 0))
    at.fail("must be positive definite (principal moments " + format_values(e) + ")", format_matrix(I));
  // a rigid body's largest principal moment is at most the sum of the other two
  if (e[2] > (e[0] + e[1]) * (1 + 1e-9))
    at.fail("breaks the triangle inequality of principal moments " + format_values(e) +
                " (largest > sum of the other two)",
            format_matrix(I));
}

/// A rotation whose third column is the unit axis a; the identity when a is exactly e_z.
Mat3 axis_frame(const Vec3& axis) {
  const Vec3 a = axis.normalized();
  if (axis == Vec3::UnitZ()) return Mat3::Identity();
  Eigen::Index i = 0;  // the base vector least aligned with a
  a.cwiseAbs().minCoeff(&i);
  const Vec3 e = Vec3::Unit(i);
  const Vec3 x = (e - e.dot(a) * a).normalized();
  Mat3 Q;
  Q.col(0) = x;
  Q.col(1) = a.cross(x);
  Q.col(2) = a;
  return Q;
}

Pose make_pose(const M3& R, const V3& o) {
  Pose T = Pose::Identity();
  T.linear() = mat3(R);
  T.translation() = vec3(o);
  return T;
}

}  // namespace

const char* to_string(JointType type) {
  switch (type) {
    case JointType::revolute: return "revolute";
    case JointType::prismatic: return "prismatic";
  }
  return "?";
}

Mat3 rpy_rotation(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

void Chain::validate(const Where& at) const {
  if (joints.empty() || dof() > kMaxJoints)
    (at / "joints").fail("a chain has 1 to " + std::to_string(kMaxJoints) + " joints", std::to_string(joints.size()));
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const ChainJoint& J = joints[k];
    const Where joint = at / ("joint " + (J.name.empty() ? std::to_string(k + 1) : J.name));
    const Where link = at / ("link " + (J.link.empty() ? std::to_string(k + 1) : J.link));
    if (J.type != JointType::revolute && J.type != JointType::prismatic)
      (joint / "type").fail("must be revolute or prismatic", std::to_string(static_cast<int>(J.type)));
    check_rotation(joint / "origin" / "rotation", J.origin.linear());
    check_vector(joint / "origin" / "translation", J.origin.translation(), kMaxLength);
    if (!J.axis.allFinite() || !(std::abs(J.axis.norm() - 1) <= 1e-9))
      (joint / "axis").fail("must be a unit vector (|axis| = 1 within 1e-9)", format_values(J.axis));
    (joint / "armature").check_range(J.armature, 0, kMaxInertia);
    const Where inertial = link / "inertial";
    (inertial / "mass").check_range(J.inertial.mass, 0, kMaxMass, true);
    check_vector(inertial / "com", J.inertial.com, kMaxLength);
    check_rotation(inertial / "rotation", J.inertial.rotation);
    check_inertia(inertial / "inertia", J.inertial.inertia);
  }
  check_rotation(at / "tool" / "rotation", tool.linear());
  check_vector(at / "tool" / "translation", tool.translation(), kMaxLength);
  check_vector(at / "gravity", gravity, kMaxGravity);
}

ChainModel::ChainModel(Chain chain, Options options) : chain_(std::move(chain)), options_(options) {
  chain_.validate();
  n_ = chain_.dof();
  Mat3 Q_prev = Mat3::Identity();
  for (int k = 0; k < n_; ++k) {
    const ChainJoint& C = chain_.joints[static_cast<std::size_t>(k)];
    Joint& J = joint_[static_cast<std::size_t>(k)];
    J.Q = axis_frame(C.axis);
    J.F = m3(Q_prev.transpose() * C.origin.linear() * J.Q);
    J.p = v3(Q_prev.transpose() * C.origin.translation());
    J.revolute = C.type == JointType::revolute ? 1.0 : 0.0;
    J.rotation = JointRotation::general;
    if (C.type == JointType::revolute) {
      // an F within 1e-15 of Rx(0), Rx(pi/2), Rx(pi) or Rx(3 pi/2) (the rounding of a URDF's
      // rpy = pi/2 leaves entries of 6e-17) is taken by the dynamics kernels as exactly that
      // rotation, so that they skip its zeros; the kinematics keep F as given (their bits unchanged)
      const Mat3 F = mat3(J.F);
      const std::pair<JointRotation, Mat3> shapes[] = {
          {JointRotation::rx0, (Mat3() << 1, 0, 0, 0, 1, 0, 0, 0, 1).finished()},
          {JointRotation::rx90, (Mat3() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished()},
          {JointRotation::rx180, (Mat3() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished()},
          {JointRotation::rx270, (Mat3() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished()}};
      for (const auto& [shape, Rx] : shapes)
        if ((F - Rx).cwiseAbs().maxCoeff() <= 1e-15) {
          J.rotation = shape;
        }
    }
    J.prismatic = 1.0 - J.revolute;
    J.armature = C.armature;
    const ChainInertial& in = C.inertial;
    // the inertia about the CoM in link axes, then about the link origin, then in kernel axes
    const Mat3 Ic = in.rotation * (0.5 * (in.inertia + in.inertia.transpose())) * in.rotation.transpose();
    const Mat3 Io = Ic + in.mass * (in.com.squaredNorm() * Mat3::Identity() - in.com * in.com.transpose());
    J.mass = in.mass;
    J.h = v3(J.Q.transpose() * (in.mass * in.com));
    J.I = s3(J.Q.transpose() * Io * J.Q);
    Q_prev = J.Q;
  }
  tool_ = Pose::Identity();
  tool_.linear() = Q_prev.transpose() * chain_.tool.linear();
  tool_.translation() = Q_prev.transpose() * chain_.tool.translation();
}

Chain chain_from_dh(const RobotParams& params) {
  params.validate(params.name.empty() ? "robot parameters" : params.name);
  Chain c;
  c.name = params.name;
  c.gravity = params.gravity;
  // D_k = Tz(d) Tx(a) Rx(alpha): DH frame k in the URDF-style frame of joint k (DH frame k-1 turned by q_k)
  auto dh_fixed = [](const LinkParams& L) {
    double sa = std::sin(L.alpha), ca = std::cos(L.alpha);
    if (std::abs(sa) < 1e-15) sa = 0;  // exact right angles, as RobotModel takes them
    if (std::abs(ca) < 1e-15) ca = 0;
    Pose D = Pose::Identity();
    D.linear() << 1, 0, 0, 0, ca, -sa, 0, sa, ca;
    D.translation() << L.a, 0, L.d;
    return D;
  };
  Pose prev = Pose::Identity();  // joint 1 sits at the base frame (DH frame 0)
  for (int k = 0; k < kDof; ++k) {
    const LinkParams& L = params.links[static_cast<std::size_t>(k)];
    ChainJoint J;
    J.name = "joint" + std::to_string(k + 1);
    J.link = "link" + std::to_string(k + 1);
    J.type = JointType::revolute;
    J.origin = prev;
    J.axis = Vec3::UnitZ();
    J.armature = params.armature[k];
    double mass = L.mass;
    Vec3 com = L.com;  // DH frame k
    Mat3 inertia = L.inertia;
    if (k == kDof - 1 && params.payload.mass > 0) {
      // one rigid body of link 6 and the point-mass payload: mass, CoM, inertia about the new CoM
      const Payload& pl = params.payload;
      const double m = L.mass + pl.mass;
      const Vec3 cm = (L.mass * L.com + pl.mass * pl.com) / m;
      auto shift = [](double mi, const Vec3& d) {
        return Mat3(mi * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
      };
      inertia = L.inertia + shift(L.mass, L.com - cm) + shift(pl.mass, pl.com - cm);
      mass = m;
      com = cm;
    }
    const Pose D = dh_fixed(L);
    J.inertial.mass = mass;
    J.inertial.com = D * com;
    J.inertial.rotation = D.linear();
    J.inertial.inertia = 0.5 * (inertia + inertia.transpose());
    c.joints.push_back(J);
    prev = D;
  }
  c.tool = prev;  // the flange, DH frame 6
  return c;
}

// ---- kinematics ---------------------------------------------------------------------------

void forward_kinematics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, ChainFrames& out) {
  check_size("forward_kinematics", "q", q, model.dof());
  update_transforms<0, true>(model, ws, q);
  M3 Rb[kMaxJoints];
  V3 ob[kMaxJoints];
  base_frames(model, ws, Rb, ob);
  const int n = model.dof();
  out.count = n;
  for (int k = 0; k < n; ++k) {
    Pose& T = out.links[static_cast<std::size_t>(k)];
    T = Pose::Identity();
    T.linear() = mat3(Rb[k]) * model.joint(k).Q.transpose();  // kernel frame -> link frame
    T.translation() = vec3(ob[k]);
  }
  out.tool = make_pose(Rb[n - 1], ob[n - 1]) * model.tool_in_kernel_frame();
}

Pose tool_pose(const ChainModel& model, ChainWorkspace& ws, const VecN& q) {
  check_size("tool_pose", "q", q, model.dof());
  update_transforms<0, true>(model, ws, q);
  M3 Rb[kMaxJoints];
  V3 ob[kMaxJoints];
  base_frames(model, ws, Rb, ob);
  const int n = model.dof();
  return make_pose(Rb[n - 1], ob[n - 1]) * model.tool_in_kernel_frame();
}

void geometric_jacobian(const ChainModel& model, ChainWorkspace& ws, const VecN& q, JacobianN& J) {
  check_size("geometric_jacobian", "q", q, model.dof());
  update_transforms<0, true>(model, ws, q);
  M3 Rb[kMaxJoints];
  V3 ob[kMaxJoints];
  base_frames(model, ws, Rb, ob);
  const int n = model.dof();
  const V3 pe = ob[n - 1] + mul(Rb[n - 1], v3(model.tool_in_kernel_frame().translation()));
  J.resize(6, n);
  for (int k = 0; k < n; ++k) {
    const ChainModel::Joint& Jk = model.joint(k);
    const V3 z{Rb[k].m[0][2], Rb[k].m[1][2], Rb[k].m[2][2]};  // the joint axis, base frame
    const V3 lin = Jk.revolute * cross(z, pe - ob[k]) + Jk.prismatic * z;
    const V3 ang = Jk.revolute * z;
    J.col(k) << lin.x, lin.y, lin.z, ang.x, ang.y, ang.z;
  }
}

JacobianN geometric_jacobian(const ChainModel& model, ChainWorkspace& ws, const VecN& q) {
  JacobianN J;
  geometric_jacobian(model, ws, q, J);
  return J;
}

// ---- dynamics -----------------------------------------------------------------------------

VecN inverse_dynamics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                      const VecN& qdd) {
  check_size("inverse_dynamics", "q", q, model.dof());
  check_size("inverse_dynamics", "dq", dq, model.dof());
  check_size("inverse_dynamics", "qdd", qdd, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    return rnea<N, true, true>(model, ws, dq, qdd, true);
  });
}

VecN gravity_torque(const ChainModel& model, ChainWorkspace& ws, const VecN& q) {
  check_size("gravity_torque", "q", q, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    return rnea<N, false, false>(model, ws, q, q, true);
  });
}

VecN coriolis_torque(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq) {
  check_size("coriolis_torque", "q", q, model.dof());
  check_size("coriolis_torque", "dq", dq, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    return rnea<N, true, false>(model, ws, dq, dq, false);
  });
}

VecN nonlinear_effects(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq) {
  check_size("nonlinear_effects", "q", q, model.dof());
  check_size("nonlinear_effects", "dq", dq, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    return rnea<N, true, false>(model, ws, dq, dq, true);
  });
}

void mass_matrix(const ChainModel& model, ChainWorkspace& ws, const VecN& q, MatN& M) {
  check_size("mass_matrix", "q", q, model.dof());
  dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    crba<N>(model, ws, M);
  });
}

MatN mass_matrix(const ChainModel& model, ChainWorkspace& ws, const VecN& q) {
  MatN M;
  mass_matrix(model, ws, q, M);
  return M;
}

void mass_matrix_and_nonlinear_effects(const ChainModel& model, ChainWorkspace& ws, const VecN& q,
                                       const VecN& dq, MatN& M, VecN& nle) {
  check_size("mass_matrix_and_nonlinear_effects", "q", q, model.dof());
  check_size("mass_matrix_and_nonlinear_effects", "dq", dq, model.dof());
  dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    crba<N>(model, ws, M);
    nle = rnea<N, true, false>(model, ws, dq, dq, true);
  });
}

VecN forward_dynamics(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                      const VecN& tau) {
  check_size("forward_dynamics", "tau", tau, model.dof());
  check_size("forward_dynamics", "q", q, model.dof());
  check_size("forward_dynamics", "dq", dq, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    crba<N>(model, ws, ws.M);
    ldlt_factor<N>(ws.M, ws.L);  // before the RNEA, so that its instructions overlap the divisions
    ws.bias = tau - rnea<N, true, false>(model, ws, dq, dq, true);
    ldlt_solve<N>(ws.L, ws.bias);
    return ws.bias;
  });
}

VecN forward_dynamics_from_terms(const ChainModel& model, ChainWorkspace& ws, const MatN& M, const VecN& nle, const VecN& tau) {
  check_size("forward_dynamics", "tau", tau, model.dof());
  check_size("forward_dynamics", "nle", nle, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    ws.bias = tau - nle;
    ldlt_factor<N>(M, ws.L);
    ldlt_solve<N>(ws.L, ws.bias);
    return ws.bias;
  });
}

void inverse_dynamics_tangent(const ChainModel& model, const VecN& q, const VecN& dq, const VecN& qdd,
                              const TangentN& dQ, const TangentN& dV, const TangentN& dA, TangentN& dtau,
                              VecN* tau) {
  check_tangent("inverse_dynamics_tangent", model, q, dq, qdd, dQ, dV);
  if (dA.cols() != 0) check_directions("inverse_dynamics_tangent", "dA", dA, model.dof(), dQ.cols());
  rnea_tangent(model, q, dq, qdd, dQ, dV, dA.cols() != 0 ? &dA : nullptr, dtau, tau);
}

void forward_dynamics_tangent(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq,
                              const VecN& qdd, const TangentN& dQ, const TangentN& dV, const TangentN& dU,
                              TangentN& dqdd) {
  check_tangent("forward_dynamics_tangent", model, q, dq, qdd, dQ, dV);
  check_directions("forward_dynamics_tangent", "dU", dU, model.dof(), dQ.cols());
  // M dqdd + d/de RNEA(q + dQ e, dq + dV e, qdd) = dU: the derivative of M(q) qdd + C dq + G = tau
  rnea_tangent(model, q, dq, qdd, dQ, dV, nullptr, dqdd, nullptr);
  dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    crba<N>(model, ws, ws.M);
    ldlt_factor<N>(ws.M, ws.L);
    for (Eigen::Index c = 0; c < dqdd.cols(); ++c) {
      ws.bias = dU.col(c) - dqdd.col(c);
      ldlt_solve<N>(ws.L, ws.bias);
      dqdd.col(c) = ws.bias;
    }
  });
}

double kinetic_energy(const ChainModel& model, ChainWorkspace& ws, const VecN& q, const VecN& dq) {
  check_size("kinetic_energy", "q", q, model.dof());
  check_size("kinetic_energy", "dq", dq, model.dof());
  return dispatch(model, [&](auto size) {
    constexpr int N = decltype(size)::value;
    update_transforms<N>(model, ws, q);
    return kinetic<N>(model, ws, dq);
  });
}

double potential_energy(const ChainModel& model, ChainWorkspace& ws, const VecN& q) {
  check_size("potential_energy", "q", q, model.dof());
  update_transforms<0, true>(model, ws, q);
  M3 Rb[kMaxJoints];
  V3 ob[kMaxJoints];
  base_frames(model, ws, Rb, ob);
  const V3 g = v3(model.gravity());
  double U = 0;
  for (int k = 0; k < model.dof(); ++k) {
    const ChainModel::Joint& J = model.joint(k);
    U -= dot(g, J.mass * ob[k] + mul(Rb[k], J.h));  // -g . (m x_com) in the base frame
  }
  return U;
}

}  // namespace smctune
