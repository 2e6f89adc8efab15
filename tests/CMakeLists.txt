find_package(GTest REQUIRED)
include(GoogleTest)

# Orocos KDL: an independent implementation of the same dynamics, used only by tests and benchmarks.
find_package(orocos_kdl REQUIRED)

function(smctune_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE smctune::core smctune::optim GTest::gtest_main)
  smctune_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endfunction()

smctune_test(test_dynamics test_dynamics.cpp)
smctune_test(test_kinematics test_kinematics.cpp)
smctune_test(test_model_loader test_model_loader.cpp)

# Cross-check against Orocos KDL (tests/kdl_chain.hpp builds the KDL chain; also used by bench/).
smctune_test(test_kdl test_kdl.cpp)
target_include_directories(test_kdl PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_kdl PRIVATE ${orocos_kdl_LIBRARIES})
