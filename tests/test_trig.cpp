// The fast sine/cosine of the dynamics kernels against the C library.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "smctune/detail/trig.hpp"

TEST(FastSinCos, MatchesTheCLibraryOverJointAngleRanges) {
  std::mt19937_64 rng(3);
  double worst = 0;
  for (double range : {1e-8, 0.5, 3.2, 7.0, 100.0, 1e4, 1e6}) {
    std::uniform_real_distribution<double> u(-range, range);
    for (int i = 0; i < 100000; ++i) {
      const double x = u(rng);
      double s, c;
      smctune::detail::fast_sincos(x, s, c);
      worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
    }
  }
  EXPECT_LT(worst, 4e-16);
}

TEST(FastSinCos, IsExactAtQuadrantBoundariesAndPassesNonFiniteThrough) {
  for (int k = -8; k <= 8; ++k) {
    const double x = k * 1.5707963267948966;
    double s, c;
    smctune::detail::fast_sincos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 1e-16) << k;
    EXPECT_NEAR(c, std::cos(x), 1e-16) << k;
  }
  double s, c;
  smctune::detail::fast_sincos(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  smctune::detail::fast_sincos(INFINITY, s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}
