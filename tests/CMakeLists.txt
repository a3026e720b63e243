find_package(GTest REQUIRED)
include(GoogleTest)
# One <concept>_test.cpp per header, each its own executable; a file missing from this list stops the
# configuration (cmake/source_lists.cmake).
set(ACCELID_TESTS
  acceleration_test
  adaline_test
  adaline_training_test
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
  estimate_plot_test
  evaluate_campaign_test
  evaluate_cli_test
  evaluate_methods_test
  evaluate_metrics_test
  evaluate_monte_carlo_test
  evaluate_report_test
  evaluate_sweep_test
  kalman_filter_test
  kalman_oracle_test
  lsq_coefficients_test
  no_allocation_test
  parameters_test
  registry_test
  scenario_test
  simulator_test
  sliding_lsq_test
  time_jitter_test
  transition_test
  weights_json_test
  whiteness_test)
list(TRANSFORM ACCELID_TESTS APPEND .cpp OUTPUT_VARIABLE ACCELID_TEST_SOURCES)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR} "*_test.cpp" ${ACCELID_TEST_SOURCES})
foreach(name ${ACCELID_TESTS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE accelid::accelid GTest::gtest_main)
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
