cmake_minimum_required(VERSION 3.21)
project(accelid VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "High-precision linear acceleration from an oscillating sensitive element")

option(ACCELID_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(ACCELID_BUILD_BENCHMARKS "Build the Google Benchmark executable" ${PROJECT_IS_TOP_LEVEL})
option(ACCELID_BUILD_APPS "Build the accelid command-line tool" ON)
option(ACCELID_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
option(ACCELID_BUILD_SOAK "Build accelid_soak, the long-run check (soak/)" ${ACCELID_BUILD_BENCHMARKS})
option(ACCELID_PYTHON "Build the Python bindings (pybind11, numpy; python/)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/warnings.cmake)
include(cmake/source_lists.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)              # header-only: Odeint, Math (elliptic integrals)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(FastFloat REQUIRED)

# ---- the library ------------------------------------------------------------------------------------
# Sources by folder (the layers: docs/architecture.md); cmake/source_lists.cmake
# stops the configuration if a file in src/ is missing from it.
set(ACCELID_SOURCES
  calibrate/calibration.cpp
  estimate/adaline/adaline.cpp
  estimate/adaline/adaline_training.cpp
  estimate/adaptive/adaptive_ekf.cpp
  estimate/adaptive/adaptive_fit.cpp
  estimate/adaptive/adaptive_model.cpp
  estimate/adaptive/adaptive_smoother.cpp
  estimate/adaptive/change_detector.cpp
  estimate/consistency_monitor.cpp
  estimate/kalman/kalman_filter.cpp
  estimate/lsq/lsq_analysis.cpp
  estimate/lsq/lsq_coefficients.cpp
  estimate/lsq/sliding_lsq.cpp
  estimate/registry.cpp
  estimate/whiteness_test.cpp
  evaluate/campaign.cpp
  evaluate/checkpoint.cpp
  evaluate/crlb.cpp
  evaluate/estimate_plot.cpp
  evaluate/figures.cpp
  evaluate/methods.cpp
  evaluate/metrics.cpp
  evaluate/monte_carlo.cpp
  evaluate/report.cpp
  evaluate/simulated_training.cpp
  evaluate/sweep.cpp
  formats/calibration_json.cpp
  formats/record_csv.cpp
  formats/scenario_toml.cpp
  formats/weights_json.cpp
  io/binary_signal.cpp
  io/csv_reader.cpp
  io/csv_writer.cpp
  io/number_parse.cpp
  io/sample_clock.cpp
  io/signal_reader.cpp
  model/acceleration.cpp
  model/parameters.cpp
  model/transition.cpp
  simulate/scenario.cpp
  simulate/simulator.cpp)
accelid_check_listed(${PROJECT_SOURCE_DIR}/src "*.cpp" ${ACCELID_SOURCES})
list(TRANSFORM ACCELID_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
add_library(accelid ${ACCELID_SOURCES})
add_library(accelid::accelid ALIAS accelid)
target_compile_features(accelid PUBLIC cxx_std_20)
set_target_properties(accelid PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
target_include_directories(accelid PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(accelid PUBLIC Eigen3::Eigen
  PRIVATE Boost::headers tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json FastFloat::fast_float)
target_compile_definitions(accelid PUBLIC ACCELID_VERSION="${PROJECT_VERSION}"
  # Debug builds of the library and of its tests get Eigen's allocation guard, so a test can prove that a
  # per-sample path never allocates (Eigen::internal::set_is_malloc_allowed(false)). PRIVATE: a program that
  # links accelid does not inherit it (tests/CMakeLists.txt sets it for the tests).
  PRIVATE $<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>)
accelid_set_warnings(accelid)

# ---- the command line -------------------------------------------------------------------------------
if(ACCELID_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  find_package(Threads REQUIRED)
  set(ACCELID_APP_SOURCES
    accel_options.cpp
    cli_calibrate.cpp
    cli_coefficients.cpp
    cli_demo.cpp
    cli_estimate.cpp
    cli_evaluate.cpp
    cli_plot.cpp
    cli_report.cpp
    cli_simulate.cpp
    cli_train.cpp
    estimate_io.cpp
    estimate_pipeline.cpp
    input_stream.cpp
    main.cpp
    mpi_campaign.cpp
    option_owners.cpp
    output_file.cpp
    run_checks.cpp
    signals.cpp
    temporaries.cpp)
  accelid_check_listed(${PROJECT_SOURCE_DIR}/apps "*.cpp" ${ACCELID_APP_SOURCES})
  list(TRANSFORM ACCELID_APP_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/apps/)
  add_executable(accelid_cli ${ACCELID_APP_SOURCES})
  set_target_properties(accelid_cli PROPERTIES OUTPUT_NAME accelid)
  target_link_libraries(accelid_cli PRIVATE accelid::accelid CLI11::CLI11 Threads::Threads)
  # `mpirun -n N accelid evaluate` (apps/mpi_campaign.hpp); the library itself never needs MPI.
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_link_libraries(accelid_cli PRIVATE MPI::MPI_CXX)
    target_compile_definitions(accelid_cli PRIVATE ACCELID_HAVE_MPI=1)
    message(STATUS "accelid: MPI ${MPI_CXX_VERSION} found: evaluate runs across MPI ranks")
  else()
    target_compile_definitions(accelid_cli PRIVATE ACCELID_HAVE_MPI=0)
    message(STATUS "accelid: MPI not found: evaluate runs in one process")
  endif()
  accelid_set_warnings(accelid_cli)
  install(TARGETS accelid_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # The man page accelid(1), from the built program's --help (cmake/man_page.cmake); installed into
  # share/man/man1. Without help2man (Debian package help2man) the build goes on without it.
  find_program(ACCELID_HELP2MAN help2man)
  if(ACCELID_HELP2MAN)
    add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/man/accelid.1
      COMMAND ${CMAKE_COMMAND} -DACCELID=$<TARGET_FILE:accelid_cli> -DHELP2MAN=${ACCELID_HELP2MAN}
        -DOUTPUT=${PROJECT_BINARY_DIR}/man/accelid.1 -DWORK=${PROJECT_BINARY_DIR}/man
        -P ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
      DEPENDS accelid_cli ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
      COMMENT "Generating the man page accelid.1 (help2man)")
    add_custom_target(accelid_man ALL DEPENDS ${PROJECT_BINARY_DIR}/man/accelid.1)
    install(FILES ${PROJECT_BINARY_DIR}/man/accelid.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  else()
    message(STATUS "help2man not found: no man page (install the Debian package help2man for accelid.1)")
  endif()
endif()

# ---- install and package export --------------------------------------------------------------------
install(TARGETS accelid EXPORT accelidTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/accelid DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT accelidTargets NAMESPACE accelid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/accelid)
configure_package_config_file(cmake/accelidConfig.cmake.in
  ${PROJECT_BINARY_DIR}/accelidConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/accelid)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/accelidConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/accelidConfig.cmake ${PROJECT_BINARY_DIR}/accelidConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/accelid)

if(ACCELID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ACCELID_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(ACCELID_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(ACCELID_BUILD_SOAK)
  add_subdirectory(soak)
endif()
# After the tests: python/ registers its pytest run with ctest.
if(ACCELID_PYTHON AND PROJECT_IS_TOP_LEVEL)
  add_subdirectory(python)
endif()

# The README's C++ example: built by default, run by ctest.
if(PROJECT_IS_TOP_LEVEL)
  add_executable(accelid_quickstart examples/quickstart.cpp)
  target_link_libraries(accelid_quickstart PRIVATE accelid::accelid)
  accelid_set_warnings(accelid_quickstart)
  if(ACCELID_BUILD_TESTS)
    add_test(NAME example.quickstart COMMAND accelid_quickstart)
  endif()
endif()

# The layer rule (docs/architecture.md): no #include goes against the layers' direction.
if(PROJECT_IS_TOP_LEVEL AND ACCELID_BUILD_TESTS)
  add_test(NAME layers.check COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-layers)
endif()
