if(CMAKE_CROSSCOMPILING AND NOT TARGET GTest::gtest_main)
  # A cross build (docs/embedded.md) compiles GoogleTest for the target from Debian's source package.
  set(ACCELID_GOOGLETEST_SOURCE /usr/src/googletest CACHE PATH "GoogleTest's sources for a cross build")
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
  add_subdirectory(${ACCELID_GOOGLETEST_SOURCE} ${CMAKE_CURRENT_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  if(NOT TARGET GTest::gtest_main)
    add_library(GTest::gtest_main ALIAS gtest_main)
  endif()
else()
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)
# One <concept>_test.cpp per header, each its own executable; a file missing from this list stops the
# configuration (cmake/source_lists.cmake).
set(ACCELID_TESTS
  acceleration_test
  adaline_test
  adaline_training_test
  adaptive_bounded_step_test
  adaptive_change_honesty_test
  adaptive_coloured_noise_test
  adaptive_ekf_test
  adaptive_fit_test
  adaptive_model_test
  adaptive_real_data_test
  adaptive_row_qr_test
  adaptive_scenarios_test
  adaptive_smoother_test
  adaptive_startup_test
  adaptive_tracking_test
  binary_signal_test
  calibration_test
  change_detector_test
  cli_bad_input_test
  cli_binary_test
  cli_calibrate_test
  cli_campaign_test
  cli_coefficients_test
  cli_consistency_test
  cli_estimate_test
  cli_plot_test
  cli_raw_input_test
  cli_safety_test
  cli_simulate_test
  cli_stream_test
  cli_time_jitter_test
  cli_train_test
  compensated_sum_test
  consistency_monitor_test
  csv_layout_test
  csv_test
  finite_memory_test
  cli_lab_records_test
  estimate_plot_test
  estimator_recipe_test
  evaluate_campaign_test
  evaluate_cli_test
  evaluate_methods_test
  evaluate_metrics_test
  evaluate_monte_carlo_test
  evaluate_report_test
  evaluate_response_test
  evaluate_sweep_test
  option_flags_test
  option_table_test
  gravity_cli_test
  gravity_reduction_test
  gravity_reference_test
  gravity_settings_test
  gravity_signal_test
  gravity_survey_test
  kalman_filter_test
  kalman_oracle_test
  lsq_coefficients_test
  no_allocation_test
  noise_honesty_test
  noise_model_test
  parameter_hold_test
  parameters_test
  registry_test
  run_checks_test
  scenario_test
  signal_units_test
  simulator_test
  sliding_lsq_test
  spectral_guess_test
  startup_controller_test
  startup_guess_test
  time_jitter_test
  transition_test
  weights_json_test
  whiteness_test
  window_noise_variance_test
  window_fit_bounded_step_test
  window_fit_test)
list(TRANSFORM ACCELID_TESTS APPEND .cpp OUTPUT_VARIABLE ACCELID_TEST_SOURCES)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR} "*_test.cpp" ${ACCELID_TEST_SOURCES})
# The tests of ACCELID_TESTS that link only accelid::core (no simulator, no CLI): every build links them so,
# and a core-only build (ACCELID_CORE_ONLY, the cross builds of scripts/cross-test) builds only these.
set(ACCELID_CORE_TESTS
  adaline_test
  adaptive_model_test
  adaptive_row_qr_test
  binary_signal_test
  compensated_sum_test
  consistency_monitor_test
  csv_layout_test
  csv_test
  finite_memory_test
  kalman_filter_test
  kalman_oracle_test
  lsq_coefficients_test
  parameters_test
  sliding_lsq_test
  transition_test)
set(ACCELID_CORE_ONLY_TESTS "" CACHE STRING
  "A core-only build builds these tests of ACCELID_CORE_TESTS (;-list; empty: all of them)")
if(CMAKE_SIZEOF_VOID_P EQUAL 4)
  # Its exact reference sums are __int128, which 32-bit targets (armhf) do not have.
  list(REMOVE_ITEM ACCELID_CORE_TESTS compensated_sum_test)
  list(REMOVE_ITEM ACCELID_TESTS compensated_sum_test)
endif()
if(ACCELID_CORE_ONLY AND ACCELID_CORE_ONLY_TESTS)
  foreach(name ${ACCELID_CORE_ONLY_TESTS})
    if(NOT name IN_LIST ACCELID_CORE_TESTS)
      message(FATAL_ERROR "ACCELID_CORE_ONLY_TESTS: ${name} is not in ACCELID_CORE_TESTS")
    endif()
  endforeach()
  set(ACCELID_TESTS ${ACCELID_CORE_ONLY_TESTS})
elseif(ACCELID_CORE_ONLY)
  set(ACCELID_TESTS ${ACCELID_CORE_TESTS})
endif()
foreach(name ${ACCELID_TESTS})
  add_executable(${name} ${name}.cpp)
  if(name IN_LIST ACCELID_CORE_TESTS)
    target_link_libraries(${name} PRIVATE accelid::core GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE accelid::accelid GTest::gtest_main)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    ACCELID_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    ACCELID_CLI_PATH="$<$<TARGET_EXISTS:accelid_cli>:$<TARGET_FILE:accelid_cli>>"
    $<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>  # the library's Debug guard (see the top CMakeLists.txt)
    # The MPI launcher when the command line was built with MPI (empty: the MPI tests skip).
    ACCELID_MPIEXEC="$<$<BOOL:${MPI_CXX_FOUND}>:${MPIEXEC_EXECUTABLE}>")
  if(TARGET accelid_cli)
    add_dependencies(${name} accelid_cli)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

# One deterministic record through every estimator, each row printed to 17 digits: scripts/cross-test runs it
# natively and under qemu and compares the two outputs (relative tolerance). Links only the core.
add_executable(accelid_cross_values cross_values.cpp)
target_link_libraries(accelid_cross_values PRIVATE accelid::core)
accelid_set_warnings(accelid_cross_values)
