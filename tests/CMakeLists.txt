find_package(GTest REQUIRED)
include(GoogleTest)

function(slung_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main slung_warnings)
  target_compile_definitions(${name} PRIVATE
    SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SLUNG_CLI="$<$<TARGET_EXISTS:slung_cli>:$<TARGET_FILE:slung_cli>>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

slung_test(core_test SOURCES unit/core_test.cpp LIBS slung::slung)
slung_test(model_test SOURCES unit/model_test.cpp LIBS slung::slung)
slung_test(plant_test SOURCES unit/plant_test.cpp LIBS slung::slung)
slung_test(reference_test SOURCES unit/reference_test.cpp LIBS slung::slung)
slung_test(controller_test SOURCES unit/controller_test.cpp LIBS slung::slung)
slung_test(attitude_test SOURCES unit/attitude_test.cpp LIBS slung::slung)
slung_test(no_alloc_test SOURCES unit/no_alloc_test.cpp LIBS slung::slung)
slung_test(closed_loop_test SOURCES integration/closed_loop_test.cpp LIBS slung::slung)
slung_test(shaping_test SOURCES unit/shaping_test.cpp LIBS slung::slung)
slung_test(environment_test SOURCES unit/environment_test.cpp LIBS slung::slung)
slung_test(damping_test SOURCES integration/damping_test.cpp LIBS slung::slung)
slung_test(scenario_test SOURCES integration/scenario_test.cpp LIBS slung::io)
slung_test(mavlink_test SOURCES unit/mavlink_test.cpp LIBS slung::io)
if(TARGET slung_cli)
  slung_test(cli_test SOURCES integration/cli_test.cpp LIBS nlohmann_json::nlohmann_json)
  add_dependencies(cli_test slung_cli)
endif()

# independent validation against MuJoCo (Debian libmujoco-dev)
# (the package's CMake config names a qhull include path it does not ship: find it directly)
find_path(SLUNG_MUJOCO_INCLUDE mujoco/mujoco.h)
find_library(SLUNG_MUJOCO_LIB mujoco)
if(SLUNG_MUJOCO_INCLUDE AND SLUNG_MUJOCO_LIB)
  slung_test(mujoco_test SOURCES validation/mujoco_test.cpp LIBS slung::slung ${SLUNG_MUJOCO_LIB})
  target_include_directories(mujoco_test SYSTEM PRIVATE ${SLUNG_MUJOCO_INCLUDE})
else()
  message(WARNING "MuJoCo not found: the MuJoCo cross-check is not built (apt-get install libmujoco-dev)")
endif()

# the sympy reference data is reproducible from its generator
find_program(SLUNG_DEBIAN_PYTHON /usr/bin/python3)
if(SLUNG_DEBIAN_PYTHON)
  add_test(NAME kane_reference_is_reproducible
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${SLUNG_DEBIAN_PYTHON} -DSRC=${PROJECT_SOURCE_DIR}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/kane_regen -P ${CMAKE_CURRENT_SOURCE_DIR}/validation/regen_kane.cmake)
endif()

# another CMake project can find_package(slung) after cmake --install
add_test(NAME install_and_find_package
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBUILD=${PROJECT_BINARY_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install_check -P ${CMAKE_CURRENT_SOURCE_DIR}/integration/install_check.cmake)
set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 300)

# figures, report (headless chromium), PSD helper, .mat export: tests/validation/test_plots.py
if(SLUNG_DEBIAN_PYTHON AND TARGET slung_cli)
  foreach(case PlotTest.test_run_figures PlotTest.test_compare_figures_and_report_in_a_browser
          PlotTest.test_bad_directories PsdTest.test_welch_of_a_sine
          PsdTest.test_pendulum_frequency_from_a_swing_log MatTest.test_mat_round_trip)
    add_test(NAME plots.${case}
      COMMAND ${SLUNG_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/test_plots.py ${case})
    set_tests_properties(plots.${case} PROPERTIES
      ENVIRONMENT "SLUNG_CLI=$<TARGET_FILE:slung_cli>;MPLBACKEND=Agg" TIMEOUT 300)
  endforeach()
endif()

# slung sweep: identical results over threads / MPI ranks / shards, distributions, resume
# after a kill, failures as rows, bad specs (tests/validation/test_sweep.py)
if(SLUNG_DEBIAN_PYTHON AND TARGET slung_cli)
  foreach(case Identical.test_threads_and_shards Identical.test_mpi_ranks
          Distributions.test_sample_moments_and_ranges Robustness.test_resume_after_a_kill
          Robustness.test_failures_are_rows Robustness.test_only_reproduces_a_run_and_run_repeats_it
          Robustness.test_bad_specs_are_rejected Grid.test_grid_crosses_values)
    add_test(NAME sweep.${case}
      COMMAND ${SLUNG_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/test_sweep.py ${case})
    set_tests_properties(sweep.${case} PROPERTIES ENVIRONMENT "SLUNG_CLI=$<TARGET_FILE:slung_cli>" TIMEOUT 300)
  endforeach()
endif()

# an independent MAVLink peer: node-mavlink (npm, installed on first use) against slung's
# codec over UDP on 127.0.0.1 (tests/validation/test_mavlink_peer.py)
add_executable(mavlink_peer validation/mavlink_peer.cpp)
target_link_libraries(mavlink_peer PRIVATE slung::io slung_warnings)
# GCC 12 reports a false -Wrestrict in std::string concatenation (GCC bug 105329)
target_compile_options(mavlink_peer PRIVATE -Wno-restrict)
find_program(SLUNG_NODE node)
find_program(SLUNG_NPM npm)
if(SLUNG_DEBIAN_PYTHON AND SLUNG_NODE AND SLUNG_NPM)
  foreach(case Peer.test_node_decodes_what_slung_sends Peer.test_slung_decodes_what_node_sends)
    add_test(NAME mavlink_peer.${case}
      COMMAND ${SLUNG_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/test_mavlink_peer.py ${case})
    set_tests_properties(mavlink_peer.${case} PROPERTIES
      ENVIRONMENT "MAVLINK_PEER=$<TARGET_FILE:mavlink_peer>;NODE_DIR=${CMAKE_CURRENT_BINARY_DIR}/node"
      RESOURCE_LOCK node_install TIMEOUT 600)
  endforeach()
else()
  message(WARNING "node/npm not found: the node-mavlink peer test is not run")
endif()

# the flight bridge end to end: slung fly against slung sitl over UDP loopback, 10x real
# time (tests/validation/test_flight.py); serial, so that no other test disturbs the timing
if(SLUNG_DEBIAN_PYTHON AND TARGET slung_cli)
  foreach(case Flight.test_step_matches_the_in_process_run Flight.test_figure8_matches_the_in_process_run
          Flight.test_a_cut_link_stops_commanding_within_the_limit Flight.test_refuses_to_start
          Flight.test_px4_offboard Flight.test_the_loop_does_not_allocate Flight.test_bad_addresses)
    add_test(NAME flight.${case}
      COMMAND ${SLUNG_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/test_flight.py ${case})
    set_tests_properties(flight.${case} PROPERTIES ENVIRONMENT "SLUNG_CLI=$<TARGET_FILE:slung_cli>"
      RUN_SERIAL TRUE TIMEOUT 300)
  endforeach()
endif()
