#pragma once
// Fixed-size linear-algebra types for the 6-DOF arm and the error type of every user-facing check.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace smctune {

inline constexpr int kDof = 6;
inline constexpr double kPi = 3.14159265358979323846;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, kDof, 1>;
using Mat6 = Eigen::Matrix<double, kDof, kDof>;
using Jacobian = Eigen::Matrix<double, 6, kDof>;  ///< rows: linear (3) then angular (3), base frame
using Pose = Eigen::Isometry3d;

/// A per-joint field of a config struct's field list (fields.hpp): one number (the same for every
/// joint) or an array of 6.
template <class V>
struct PerJoint {
  V& value;
};
inline PerJoint<Vec6> per_joint(Vec6& v) { return {v}; }
inline PerJoint<const Vec6> per_joint(const Vec6& v) { return {v}; }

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

/// Bad user input (file, field, value). The message is one line and names all three; the CLI prints
/// it as is and exits with code 2. One line by construction: a control character in the message
/// (a newline in a JSON key, in a value a parser quotes back, in a file name) is shown as \xNN.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(one_line(message)) {}
  explicit InputError(const char* message) : InputError(std::string(message)) {}

  static std::string one_line(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (const char ch : s) {
      const auto c = static_cast<unsigned char>(ch);
      if (c >= 0x20 && c != 0x7f) {
        out += ch;
        continue;
      }
      const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xf];
    }
    return out;
  }
};

}  // namespace smctune
