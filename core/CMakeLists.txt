configure_file(version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/smctune/version.hpp" @ONLY)

set(git_commit_cpp "${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp")
add_custom_target(smctune_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${git_commit_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit.cmake
  BYPRODUCTS ${git_commit_cpp})

add_library(smctune_core
  ${git_commit_cpp}
  src/files.cpp
  src/fields.cpp
  src/json_io.cpp
  src/where.cpp
  src/catalogue.cpp
  src/model.cpp
  src/kinematics.cpp
  src/dynamics.cpp
  src/chain.cpp
  src/urdf.cpp
  src/path_ik.cpp
  src/trajectory.cpp
  src/trace.cpp
  src/metrics.cpp
  src/metric_columns.cpp
  src/law.cpp
  src/laws/ctc.cpp
  src/laws/smc_erl.cpp
  src/laws/smc_ierl.cpp
  src/laws/stsmc.cpp
  src/laws/nftsmc.cpp
  src/arm.cpp
  src/plant.cpp
  src/mjcf.cpp
  src/mjcf_chain.cpp
  src/mujoco_plant.cpp
  src/experiment.cpp
  src/loop.cpp
  src/simulate.cpp
  src/provenance.cpp
)
add_library(smctune::core ALIAS smctune_core)
set_target_properties(smctune_core PROPERTIES EXPORT_NAME core OUTPUT_NAME smctune_core)
target_include_directories(smctune_core PRIVATE ${TINYXML_INCLUDE_DIR})
target_include_directories(smctune_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(smctune_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE SUNDIALS::arkode SUNDIALS::nvecserial mujoco::mujoco
          urdfdom::urdfdom_model console_bridge::console_bridge ${TINYXML_LIBRARY})
target_compile_definitions(smctune_core PRIVATE
  SMCTUNE_SOURCE_DATA_DIR="${SMCTUNE_SOURCE_DATA_DIR}"
  SMCTUNE_INSTALL_DATA_DIR="${SMCTUNE_INSTALL_DATA_DIR}")
smctune_warnings(smctune_core)
# chain.cpp's tangent kernels use ceres::Jet, which is header-only: Ceres' include directories, no
# link, so that the library and its users do not depend on Ceres.
target_include_directories(smctune_core PRIVATE $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
# The UR kernels in dynamics.cpp carry the DH table's zeros and right angles as constants; these
# flags let the compiler drop x*0 and x+0 (IEEE keeps them for signed zeros and infinities). For
# finite inputs the results are bit-identical but for the sign of zeros; no reassociation is allowed.
set_source_files_properties(src/dynamics.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-signed-zeros;-ffinite-math-only;-fno-trapping-math")
add_dependencies(smctune_core smctune_git_commit)

install(TARGETS smctune_core EXPORT smctuneTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/smctune/version.hpp"
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/smctune)
