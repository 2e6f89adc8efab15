#pragma once
// Tests of the closed loop: a shipped experiment cut short, its metrics over the whole run.
#include <string>

#include "smctune/experiment.hpp"

inline smctune::Experiment short_run(const std::string& name, double duration = 0.3) {
  smctune::Experiment e = smctune::load_experiment(name);
  e.reference.duration = duration;
  e.sim.metrics.steady_after = 0;
  return e;
}
