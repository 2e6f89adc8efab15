#pragma once
// Internal to core: forward-mode automatic differentiation with Ceres' Jets (docs/GRADIENTS.md).
// A tangent of P directions (TangentN, types.hpp) is carried kJetWidth directions at a time: a
// scalar x with its row of derivatives becomes one Jet per block of columns, the last block padded
// with zeros. The laws' formulas are templates on the scalar, so the same code computes a value
// (double) and its derivatives (Jet).
#include <algorithm>

#include <ceres/jet.h>

#include "smctune/types.hpp"

namespace smctune::detail {

inline constexpr int kJetWidth = 8;
using Jet = ceres::Jet<double, kJetWidth>;

/// The column blocks of P directions: body(first column, width) for each.
template <class Body>
inline void for_each_block(int directions, Body&& body) {
  for (int c = 0; c < directions; c += kJetWidth) body(c, std::min(kJetWidth, directions - c));
}

/// x with the derivatives t(row, col .. col + width), scaled by `sign` (+1 or -1).
template <class M>
inline Jet jet(double x, const M& t, int row, int col, int width, double sign = 1) {
  Jet j(x);
  for (int k = 0; k < width; ++k) j.v[k] = sign * t(row, col + k);
  return j;
}

/// The derivatives of j into t(row, col .. col + width).
template <class M>
inline void store(const Jet& j, M& t, int row, int col, int width) {
  for (int k = 0; k < width; ++k) t(row, col + k) = j.v[k];
}

inline double value_of(double x) { return x; }
inline double value_of(const Jet& x) { return x.a; }

}  // namespace smctune::detail
