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
