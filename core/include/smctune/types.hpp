#pragma once
// Fixed-size linear-algebra types for the 6-DOF arm and the error type of every user-facing check.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>

namespace smctune {

inline constexpr int kDof = 6;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, kDof, 1>;
using Mat6 = Eigen::Matrix<double, kDof, kDof>;
using Jacobian = Eigen::Matrix<double, 6, kDof>;  ///< rows: linear (3) then angular (3), base frame
using Pose = Eigen::Isometry3d;

/// Bad user input (file, field, value). The message is one line and names all three; the CLI prints
/// it as is and exits with code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace smctune
