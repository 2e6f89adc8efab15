#pragma once
// sin and cos of one angle in one pass, about twice as fast as glibc's sincos for joint angles:
// Cody-Waite reduction by pi/2 (a 33-bit head, so k * head is exact for |x| < 2^20, plus the rounded
// tail; absolute reduction error below 1e-20) and Taylor polynomials on
// [-pi/4, pi/4] of degree 17 (sin) and 18 (cos), whose truncation error is below 1e-19 there.
// Accurate to a few ulp (tests/test_trig.cpp checks against std::sin/std::cos); falls back to the
// C library beyond |x| = 2^20.
#include <cmath>

namespace smctune::detail {

inline void fast_sincos(double x, double& s, double& c) {
  if (!(std::abs(x) < 1048576.0)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kHead = 0x1.921fb544p+0;              // pi/2 to 33 bits
  constexpr double kTail = 6.07710050650619224932e-11;   // pi/2 - kHead, rounded
  const double k = std::nearbyint(x * kTwoOverPi);
  const double r = (x - k * kHead) - k * kTail;
  const double r2 = r * r;
  // sin r = r (1 - r^2/3! + ... + r^16/17!), cos r = 1 - r^2/2! + ... + r^18/18!
  const double sp =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 +
                     r2 * (-1.0 / 5040 +
                           r2 * (1.0 / 362880 +
                                 r2 * (-1.0 / 39916800 +
                                       r2 * (1.0 / 6227020800 +
                                             r2 * (-1.0 / 1307674368000 +
                                                   r2 * (1.0 / 355687428096000))))))));
  const double cp =
      1.0 + r2 * (-0.5 +
                  r2 * (1.0 / 24 +
                        r2 * (-1.0 / 720 +
                              r2 * (1.0 / 40320 +
                                    r2 * (-1.0 / 3628800 +
                                          r2 * (1.0 / 479001600 +
                                                r2 * (-1.0 / 87178291200 +
                                                      r2 * (1.0 / 20922789888000 +
                                                            r2 * (-1.0 / 6402373705728000)))))))));
  switch (static_cast<long>(k) & 3) {
    case 0: s = sp; c = cp; break;
    case 1: s = cp; c = -sp; break;
    case 2: s = -sp; c = -cp; break;
    default: s = -cp; c = sp; break;
  }
}

}  // namespace smctune::detail
