# cmake --install the build into a scratch prefix, then configure and build a consumer
# project that uses find_package(slung) and runs a short simulation; and the installed
# `slung plot` draws the figures of a run made by the installed `slung run`.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC}/tests/integration/consumer -B ${WORK}/build -G Ninja
                        -DCMAKE_PREFIX_PATH=${WORK}/prefix RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer with find_package(slung) failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND ${WORK}/build/consumer RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed")
endif()
if(EXISTS ${WORK}/prefix/bin/slung)
  execute_process(COMMAND ${WORK}/prefix/bin/slung run ${SRC}/scenarios/step.yaml --out ${WORK}/run
                          --set simulation.duration=5 RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the installed slung run failed")
  endif()
  execute_process(COMMAND ${WORK}/prefix/bin/slung plot ${WORK}/run RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK}/run/figures/fig08_load_angles.png)
    message(FATAL_ERROR "the installed slung plot failed (${rc}): ${out} ${err}")
  endif()
endif()
