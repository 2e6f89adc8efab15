#pragma once
// Fixed-size linear-algebra types for the 6-DOF arm and the error type of every user-facing check.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "smctune/where.hpp"

namespace smctune {

inline constexpr int kDof = 6;
inline constexpr double kPi = 3.14159265358979323846;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, kDof, 1>;
using Mat6 = Eigen::Matrix<double, kDof, kDof>;
using Jacobian = Eigen::Matrix<double, 6, kDof>;  ///< rows: linear (3) then angular (3), base frame
using Pose = Eigen::Isometry3d;

inline constexpr int kMaxJoints = 12;  ///< the most joints an arm (a Chain) may have

/// Joint vectors of any arm: size = the arm's joints, capacity kMaxJoints (no heap).
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;
/// Joint-space matrices (the mass matrix): n x n, capacity kMaxJoints x kMaxJoints.
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxJoints, kMaxJoints>;
/// The most parameters a tangent (forward sensitivity, docs/GRADIENTS.md) follows at once.
inline constexpr int kMaxTangentDirections = 64;
/// A tangent of joint values: n rows (joints) by P columns (the parameters' directions), no heap.
using TangentN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxJoints, kMaxTangentDirections>;

/// A per-joint field of a config struct's field list (fields.hpp): one number (the same for every
/// joint) or an array, of 6 for a Vec6 (a UR parameter set's), of 1 to kMaxJoints for a VecN (an
/// arm-independent setting: one value holds for every joint, see for_joints).
template <class V>
struct PerJoint {
  V& value;
};
inline PerJoint<Vec6> per_joint(Vec6& v) { return {v}; }
inline PerJoint<const Vec6> per_joint(const Vec6& v) { return {v}; }
inline PerJoint<VecN> per_joint(VecN& v) { return {v}; }
inline PerJoint<const VecN> per_joint(const VecN& v) { return {v}; }

/// A per-joint setting on an arm of `joints` joints: its one value on every joint, or its values
/// if there are `joints` of them; an InputError at `at` ("has 6 values, the arm has 7 joints")
/// otherwise (fields.cpp).
VecN for_joints(const VecN& v, int joints, const Where& at);

/// A field (fields.hpp) that applies only when `on` (a condition on fields listed before it, so already read):
/// written only then; given otherwise, an InputError "<why>".
template <class T>
struct OnlyIf {
  bool on;
  T& value;
  const char* why;
};
template <class T>
OnlyIf<T> only_if(bool on, T& value, const char* why) {
  return {on, value, why};
}

/// Portable U[0,1) from the 53 high bits of a 64-bit Mersenne twister (whose output the C++ standard
/// fixes; std::uniform_real_distribution's is implementation-defined). Every seeded draw uses this.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Portable N(0, 1) draws (std::normal_distribution is not portable): Box-Muller on uniform01, two
/// uniforms giving r cos(a), then r sin(a) at the next call.
class StandardNormal {
 public:
  double operator()(std::mt19937_64& rng) {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2 * kPi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double spare_ = 0;
  bool has_spare_ = false;
};


}  // namespace smctune
