// The inner loop allocates nothing: dynamics, the control laws and one integrator interval are run
// many times with the global operator new counted (C++ allocations; SUNDIALS' own C memory is made
// once, when the integrator is built).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "smctune/control.hpp"
#include "smctune/plant.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace smctune;

TEST(InnerLoop, DynamicsControlAndIntegrationDoNotAllocate) {
  const RobotModel model(resolve_robot_params("paper"));
  Workspace ws;
  auto ctrl = make_controller(model, paper_gains(ControllerKind::smc_ierl));
  PlantIntegrator plant(model, IntegratorOptions{});
  ControlInput in;
  in.q << 0, 1.9, 2.6, -1.57, 1.57, 0;
  in.dq << 0.1, -0.2, 0.3, 0.1, -0.1, 0.2;
  in.q_d = in.q + Vec6::Constant(0.01);
  in.dq_d = in.dq;
  in.qdd_d.setConstant(0.5);
  ControlOutput out;
  Vec6 q = in.q, dq = in.dq, sink = Vec6::Zero();
  Mat6 M;
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) {
    sink += inverse_dynamics(model, ws, q, dq, in.qdd_d) + forward_dynamics(model, ws, q, dq, sink * 0);
    mass_matrix(model, ws, q, M);
    sink += gravity_torque(model, ws, q) + coriolis_torque(model, ws, q, dq);
    ctrl->compute(in, 1e-3, out);
    ASSERT_TRUE(plant.advance(k * 1e-3, (k + 1) * 1e-3, out.tau, q, dq)) << plant.error();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(sink.allFinite());
}
