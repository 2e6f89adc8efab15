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
smctune_test(test_files test_files.cpp)
smctune_test(test_fields test_fields.cpp)

# Cross-check against Orocos KDL (tests/kdl_chain.hpp builds the KDL chain; also used by bench/).
smctune_test(test_kdl test_kdl.cpp)
target_include_directories(test_kdl PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_kdl PRIVATE ${orocos_kdl_LIBRARIES})

# the installed package works for a separate project (built with the sanitizers when they are on)
set(downstream_flags "")
if(SMCTUNE_SANITIZE)
  string(REPLACE ";" " " downstream_flags "${SMCTUNE_SANITIZE_FLAGS}")
endif()
add_test(NAME install.DownstreamProjectFindsAndLinksThePackage
         COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
                 -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/downstream
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/downstream_work
                 "-DFLAGS=${downstream_flags}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run.cmake)
set_tests_properties(install.DownstreamProjectFindsAndLinksThePackage PROPERTIES TIMEOUT 300)

# command-line behaviour: exit codes and one-line errors
function(smctune_cli_test name rc)
  cmake_parse_arguments(arg "" "OUT;ERR" "CMD" ${ARGN})
  set(defs -DRC=${rc})
  if(DEFINED arg_OUT)
    list(APPEND defs "-DOUT=${arg_OUT}")
  endif()
  if(DEFINED arg_ERR)
    list(APPEND defs "-DERR=${arg_ERR}")
  endif()
  string(REPLACE ";" "|" cmd "$<TARGET_FILE:smctune>;${arg_CMD}")
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" ${defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_expect.cmake)
endfunction()

smctune_cli_test(HelpListsTheSubcommands 0 CMD --help OUT "model")
smctune_cli_test(VersionNamesTheCommit 0 CMD --version OUT "smctune 0\\.1\\.0 \\(commit ")
smctune_cli_test(ModelPrintsGravityAtTheDefaultConfiguration 0 CMD model OUT "\"gravity_torque\"")
smctune_cli_test(ModelAddsCoriolisWithAVelocity 0
  CMD model --params ur-official --q 0,0.1,0.2,0.3,0.4,0.5 --dq 1,1,1,1,1,1 OUT "\"coriolis_torque\"")
smctune_cli_test(ModelRejectsAShortJointVector 2 CMD model --q 1,2 ERR "--q: expected 6")
smctune_cli_test(ModelRejectsANonNumber 2 CMD model --q 1,2,x,4,5,6 ERR "error: .*--q")
smctune_cli_test(ModelRejectsAnUnknownParameterSet 2 CMD model --params ur55 ERR "unknown parameter set \"ur55\"")
smctune_cli_test(ModelReadsAShippedUrdfArm 0 CMD model --params panda --dq 0,0,0,0,0,0,1
  OUT "\"name\": \"panda_joint7\".*\"coriolis_torque\".*\"mass_matrix\"")
smctune_cli_test(ModelTakesOneJointValuePerUrdfJoint 2 CMD model --params panda --q 0,0,0,0,0,0 ERR "--q: expected 7 comma-separated values, got 6")
smctune_cli_test(SimulateRefusesAUrdfPlantWithADhControllerModel 2 CMD simulate -e ${CMAKE_CURRENT_SOURCE_DIR}/urdf/panda-plant.json
  ERR "panda-plant.json: controller_model.params: must be a URDF arm, as the plant is \\(got \"paper\"\\)")
smctune_cli_test(ModelRejectsAMissingParameterFile 2 CMD model --params /no/such.json ERR "/no/such.json: cannot open")
smctune_cli_test(UnknownFlagIsAnError 2 CMD --bogus ERR "--bogus")
# every shipped parameter set is a --params name; G(0) joint 2 as in test_dynamics' hand values
smctune_cli_test(ModelTakesTheUr3ByName 0 CMD model --params ur3 --q 0,0,0,0,0,0
  OUT "\"gravity_torque\": \\[[^0-9-]*0\\.0,[^0-9-]*-17\\.582776")
smctune_cli_test(ModelTakesTheUr5eByName 0 CMD model --params ur5e --q 0,0,0,0,0,0
  OUT "\"gravity_torque\": \\[[^0-9-]*0\\.0,[^0-9-]*-59\\.756420")
smctune_cli_test(ModelTakesTheUr10ByName 0 CMD model --params ur10 --q 0,0,0,0,0,0
  OUT "\"gravity_torque\": \\[[^0-9-]*0\\.0,[^0-9-]*-119\\.172179")
smctune_cli_test(ModelTakesTheUr10eByName 0 CMD model --params ur10e --q 0,0,0,0,0,0
  OUT "\"gravity_torque\": \\[[^0-9-]*0\\.0,[^0-9-]*-121\\.287256")
smctune_cli_test(SimulateRunsTheUr10Circle 0
  CMD simulate -e circle-uniform-ur10 -c smc-ierl -o ${CMAKE_CURRENT_BINARY_DIR}/cli_simulate_ur10
  ERR "circle-uniform-ur10 with smc-ierl: completed")
smctune_cli_test(SimulateRunsAnEseriesExperimentWithItsLoop 0
  CMD simulate -e circle-uniform-ur-e-series -c ctc -o ${CMAKE_CURRENT_BINARY_DIR}/cli_simulate_e_series
  ERR "circle-uniform-ur-e-series with ctc: completed")
smctune_cli_test(SimulateRunsThePandaUnderTheFciLoop 0
  CMD simulate -e panda-circle-disturbed-fci -c smc-ierl -o ${CMAKE_CURRENT_BINARY_DIR}/cli_simulate_panda
  ERR "panda-circle-disturbed-fci with smc-ierl: completed")
smctune_cli_test(SimulateRefusesGainsOfAnotherArmsJointCount 2
  CMD simulate -e panda-circle-uniform -g ${CMAKE_CURRENT_SOURCE_DIR}/urdf/six-joint-gains.json -o ${CMAKE_CURRENT_BINARY_DIR}/cli_simulate_panda6
  ERR "six-joint-gains.json: gains.K1: has 6 values, the arm has 7 joints")
smctune_cli_test(LawsSaysWhichBoundsAreTheUr5sAuthority 0 CMD laws
  OUT "the UR5's authority: on a URDF arm a job derives the bound from the arm's own limits")
smctune_cli_test(AblationRunsEveryLawAndStep 0
  CMD ablation --duration 0.5 --no-figures -o ${CMAKE_CURRENT_BINARY_DIR}/cli_ablation
  OUT "paper +smc-ierl +all +[0-4] ")
smctune_cli_test(AblationRejectsAnUnknownProfile 2 CMD ablation --profile no-such --no-figures
  ERR "unknown loop profile \"no-such\"")
smctune_cli_test(AblationRejectsAProfileWithoutItsExperiments 2 CMD ablation --profile ideal --no-figures
  ERR "--profile ideal: rate_hz: the ablation needs the profile's rate")
smctune_test(test_metrics test_metrics.cpp)

# results written by the binary before the serialisation renovation still verify
# (tests/fixtures/results-1f702ad/README.md)
set(fixtures ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/results-1f702ad)
smctune_cli_test(FixtureResultsOf1f702adStillVerifyTuned 0 CMD verify ${fixtures}/fixture-tune.tuned.json OUT "reproduces")
smctune_cli_test(FixtureResultsOf1f702adStillVerifySeeds 0 CMD verify ${fixtures}/fixture-tune.seeds.json OUT "reproduces")
smctune_cli_test(FixtureResultsOf1f702adStillVerifyPareto 0 CMD verify ${fixtures}/fixture-pareto.pareto.json OUT "reproduces")
smctune_cli_test(ShowPrintsTheReportOfEveryKindOfResult 0 CMD show ${fixtures}/fixture-tune.tuned.json
  ${fixtures}/fixture-tune.seeds.json ${fixtures}/fixture-pareto.pareto.json ${fixtures}/fixture-pareto.pick.json
  ${fixtures}/fixture-set.robustness.json OUT "tuning result fixture-tune.*seed study.*pareto result.*picked.*robustness of 2")
smctune_cli_test(ShowBriefIsOneLinePerResult 0 CMD show --brief ${fixtures}/fixture-tune.tuned.json
  ${fixtures}/fixture-set.robustness.json OUT "^fixture-tune: smc-ierl, cost [^\n]*\nrobustness fixture-set: [^\n]*\n$")
smctune_cli_test(ShowRejectsAFileThatIsNoResult 2 CMD show ${fixtures}/fixture-tune.json ERR "fixture-tune.json: \\(top level\\): is not a result")
smctune_cli_test(FixtureResultsOf1f702adStillVerifyPick 0 CMD verify ${fixtures}/fixture-pareto.pick.json OUT "reproduces")

smctune_test(test_trajectory test_trajectory.cpp)
smctune_test(test_joint_reference test_joint_reference.cpp)
smctune_test(test_trig test_trig.cpp)
smctune_test(test_control test_control.cpp)
smctune_test(test_simulate test_simulate.cpp)
# checks the plant's fixed-length vector operations against SUNDIALS' serial ones
target_link_libraries(test_simulate PRIVATE SUNDIALS::nvecserial)
smctune_test(test_golden test_golden.cpp)
# MuJoCo: the third dynamics check and the second plant engine (the test calls MuJoCo itself)
smctune_test(test_mujoco test_mujoco.cpp)
target_link_libraries(test_mujoco PRIVATE mujoco::mujoco)
smctune_test(test_mjcf_chain test_mjcf_chain.cpp)
target_link_libraries(test_mjcf_chain PRIVATE mujoco::mujoco)
smctune_test(test_search test_search.cpp)
smctune_test(test_tuning test_tuning.cpp)
smctune_test(test_catalogue test_catalogue.cpp)
smctune_test(test_report test_report.cpp)
smctune_test(test_path_ik test_path_ik.cpp)
target_compile_definitions(test_report PRIVATE SMCTUNE_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures/results-1f702ad")
smctune_test(test_sample test_sample.cpp)
smctune_test(test_verify test_verify.cpp)
smctune_test(test_pareto test_pareto.cpp)
smctune_test(test_loop test_loop.cpp)
# fuzz targets: the corpus replay (always) and the libFuzzer binaries (SMCTUNE_FUZZ)
add_subdirectory(fuzz)

add_test(NAME cli.OptimiseVerifyInterruptResume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_optimise.sh $<TARGET_FILE:smctune>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_optimise_work)
set_tests_properties(cli.OptimiseVerifyInterruptResume PROPERTIES TIMEOUT 300)
add_test(NAME cli.ParetoPickVerifyInterruptResume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_pareto.sh $<TARGET_FILE:smctune>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_pareto_work)
set_tests_properties(cli.ParetoPickVerifyInterruptResume PROPERTIES TIMEOUT 300)
add_test(NAME cli.HostileInputIsRejectedAndNeverRunsAnything
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile.sh $<TARGET_FILE:smctune>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_hostile_work ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(cli.HostileInputIsRejectedAndNeverRunsAnything PROPERTIES TIMEOUT 300)
add_test(NAME cli.MujocoModelFileEngineAndBadInput
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mujoco.sh $<TARGET_FILE:smctune>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_mujoco_work ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(cli.MujocoModelFileEngineAndBadInput PROPERTIES TIMEOUT 300)
smctune_test(test_no_alloc test_no_alloc.cpp)
target_link_libraries(test_no_alloc PRIVATE mujoco::mujoco)
add_test(NAME cli.RobustnessSampledSetFigureAndBadBlocks
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_robustness.sh $<TARGET_FILE:smctune>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_robustness_work ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(cli.RobustnessSampledSetFigureAndBadBlocks PROPERTIES TIMEOUT 120)
# MPI: 1, 2 and 3 ranks give the single process's bytes; signals, a killed rank, bad input
if(SMCTUNE_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME cli.MpiOneTwoThreeRanksGiveTheSingleProcessBytes
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mpi.sh $<TARGET_FILE:smctune> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_mpi_identity identity)
  add_test(NAME cli.MpiSignalsCheckpointAKilledRankEndsTheJobBadInputExits2
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mpi.sh $<TARGET_FILE:smctune> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_mpi_signals signals)
  set_tests_properties(cli.MpiOneTwoThreeRanksGiveTheSingleProcessBytes
                       cli.MpiSignalsCheckpointAKilledRankEndsTheJobBadInputExits2 PROPERTIES TIMEOUT 180)
  if(SMCTUNE_SANITIZE)  # Open MPI never frees its own allocations: no leak check here (the rest stays on)
    set_tests_properties(cli.MpiOneTwoThreeRanksGiveTheSingleProcessBytes
                         cli.MpiSignalsCheckpointAKilledRankEndsTheJobBadInputExits2 PROPERTIES
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:halt_on_error=1")
  endif()
endif()
# under the sanitizers the CLI scripts run 3-5 times slower (two exceeded 300 s in .ci/sanitize on a
# busy 2-core machine): their timeouts grow, the normal build keeps the tight ones
if(SMCTUNE_SANITIZE)
  set_tests_properties(cli.OptimiseVerifyInterruptResume cli.ParetoPickVerifyInterruptResume
                       cli.HostileInputIsRejectedAndNeverRunsAnything cli.MujocoModelFileEngineAndBadInput
                       cli.RobustnessSampledSetFigureAndBadBlocks PROPERTIES TIMEOUT 1800)
  if(SMCTUNE_MPI AND MPIEXEC_EXECUTABLE)  # 1, 2 and 3 ranks of the sanitized binary: over 180 s when busy
    set_tests_properties(cli.MpiOneTwoThreeRanksGiveTheSingleProcessBytes
                         cli.MpiSignalsCheckpointAKilledRankEndsTheJobBadInputExits2 PROPERTIES TIMEOUT 1800)
  endif()
endif()
# the generic N-joint chain kernels against the UR kernels, KDL and hand computations
smctune_test(test_chain test_chain.cpp)
# exact derivatives of the closed loop against central differences (docs/GRADIENTS.md)
smctune_test(test_gradients test_gradients.cpp)
target_include_directories(test_chain PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_chain PRIVATE ${orocos_kdl_LIBRARIES})
# the chain's tangent kernels (Jets) against central differences of its double kernels, and by hand
smctune_test(test_chain_tangent test_chain_tangent.cpp)
# robots from URDF against the DH set, the UR kernels, a Chain written in C++ and KDL (tests/urdf/)
smctune_test(test_urdf test_urdf.cpp)
target_include_directories(test_urdf PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_urdf PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model console_bridge::console_bridge)
target_compile_definitions(test_urdf PRIVATE SMCTUNE_TEST_URDF_DIR="${CMAKE_CURRENT_SOURCE_DIR}/urdf")
smctune_test(test_arms test_arms.cpp)
# the kernels on every URDF arm (data/robots/, tests/urdf/) against KDL built by kdl_parser from the
# same file and MuJoCo's import of it (docs/URDF_REFS.md). kdl_parser (libkdl-parser-dev) is found by
# hand: its CMake package pulls in ROS's ament and pluginlib, which run python3 at configure time
# (failing without the system python's ament_package) and define no imported target, while the
# library itself needs nothing at configure time. Test and benchmark only.
find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)
find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
find_library(TINYXML2_LIBRARY tinyxml2 REQUIRED)  # kdl_parser.hpp includes tinyxml2.h; the test edits URDF with it
smctune_test(test_urdf_refs test_urdf_refs.cpp)
target_include_directories(test_urdf_refs PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_urdf_refs PRIVATE ${KDL_PARSER_LIBRARY} ${TINYXML2_LIBRARY} ${orocos_kdl_LIBRARIES}
                      urdfdom::urdfdom_model console_bridge::console_bridge mujoco::mujoco)
target_compile_definitions(test_urdf_refs PRIVATE SMCTUNE_TEST_URDF_DIR="${CMAKE_CURRENT_SOURCE_DIR}/urdf")
# the closed loop on any arm: the UR5 on the generic kernels against the UR kernels, the Panda
# against an independent loop on KDL (kdl_parser, as above)
smctune_test(test_arm_loop test_arm_loop.cpp)
target_include_directories(test_arm_loop PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(test_arm_loop PRIVATE ${KDL_PARSER_LIBRARY} ${TINYXML2_LIBRARY} ${orocos_kdl_LIBRARIES})
