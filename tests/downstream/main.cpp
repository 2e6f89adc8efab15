// Links against the installed libraries and checks one known value: G(0) of the paper set.
#include <cmath>
#include <cstdio>

#include <smctune/dynamics.hpp>
#include <smctune/space.hpp>

int main() {
  const smctune::RobotModel model(smctune::resolve_robot_params("paper"));
  smctune::Workspace ws;
  const smctune::Vec6 G = smctune::gravity_torque(model, ws, smctune::Vec6::Zero());
  const smctune::ParameterSpace space({{"K1", 1, 100, smctune::Scale::log}});
  std::printf("G(0)[1] = %.4f, space size %d\n", G[1], space.size());
  return std::abs(G[1] + 54.4875) < 1e-3 && space.size() == 1 ? 0 : 1;
}
