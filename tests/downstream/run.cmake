# ctest driver: install the built tree into a fresh prefix, then configure, build and run the
# downstream project against that prefix only (the source data directory is hidden from it).
file(REMOVE_RECURSE "${WORK}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD}" --prefix "${WORK}/prefix"
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S "${SRC}" -B "${WORK}/build"
                -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configure failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${WORK}/build" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "build failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env SMCTUNE_DATA_DIR=${WORK}/prefix/share/smctune
                "${WORK}/build/downstream" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "downstream program failed")
endif()
