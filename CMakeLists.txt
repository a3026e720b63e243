cmake_minimum_required(VERSION 3.21)
project(accelid VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "High-precision linear acceleration from an oscillating sensitive element")

option(ACCELID_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(ACCELID_BUILD_BENCHMARKS "Build the Google Benchmark executable" ${PROJECT_IS_TOP_LEVEL})
option(ACCELID_BUILD_APPS "Build the accelid command-line tool" ON)
option(ACCELID_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
option(ACCELID_BUILD_SOAK "Build accelid_soak, the long-run check (soak/)" ${ACCELID_BUILD_BENCHMARKS})
option(ACCELID_PYTHON "Build the Python bindings (pybind11, numpy; python/)" OFF)
# An instrument's build, e.g. a cross build for a board (docs/embedded.md): accelid::core, the tests that link
# only the core, and examples/quickstart; no CLI, benchmarks, Python or the full library (whose TOML and JSON
# dependencies a board does not need).
option(ACCELID_CORE_ONLY "Build only accelid::core, its tests and examples/quickstart" OFF)
if(ACCELID_CORE_ONLY)
  set(ACCELID_BUILD_APPS OFF)
  set(ACCELID_BUILD_BENCHMARKS OFF)
  set(ACCELID_BUILD_SOAK OFF)
  set(ACCELID_BUILD_FUZZERS OFF)
  set(ACCELID_PYTHON OFF)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/warnings.cmake)
include(cmake/source_lists.cmake)
include(cmake/targets.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)              # header-only: Odeint, Math (elliptic integrals)
find_package(FastFloat REQUIRED)
# Dragonbox (Debian libdragonbox-dev, header-only here): the CSV writer's shortest round-trip digits. Its header
# is looked up directly (not its CMake package, which lives in the build machine's architecture folder), so that
# the ARM cross builds find it too.
file(GLOB ACCELID_DRAGONBOX_HINTS LIST_DIRECTORIES true /usr/include/dragonbox-*)
find_path(ACCELID_DRAGONBOX_INCLUDE dragonbox/dragonbox.h HINTS ${ACCELID_DRAGONBOX_HINTS} REQUIRED)
if(NOT ACCELID_CORE_ONLY)
  find_package(tomlplusplus REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
  # GeographicLib (Debian libgeographiclib-dev): the WGS84 ellipsoid and its normal gravity (gravity/).
  find_path(ACCELID_GEOGRAPHICLIB_INCLUDE GeographicLib/NormalGravity.hpp REQUIRED)
  find_library(ACCELID_GEOGRAPHICLIB_LIBRARY NAMES GeographicLib REQUIRED)
endif()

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
  estimate/adaptive/covariance_kernels.cpp
  estimate/adaptive/finite_memory.cpp
  estimate/adaptive/startup_controller.cpp
  estimate/consistency_monitor.cpp
  estimate/kernels/quantiles.cpp
  estimate/kernels/spectral_guess.cpp
  estimate/kalman/kalman_filter.cpp
  estimate/lsq/lsq_analysis.cpp
  estimate/lsq/lsq_coefficients.cpp
  estimate/lsq/sliding_lsq.cpp
  estimate/lsq/window_noise_variance.cpp
  estimate/option_table.cpp
  estimate/registry.cpp
  estimate/window_fit/window_fit.cpp
  estimate/whiteness_test.cpp
  estimate/noise_model.cpp
  evaluate/calibration_training.cpp
  evaluate/campaign.cpp
  evaluate/checkpoint.cpp
  evaluate/crlb.cpp
  evaluate/decimation.cpp
  evaluate/demo.cpp
  evaluate/estimate_figure.cpp
  evaluate/estimate_plot.cpp
  evaluate/evaluation_run.cpp
  evaluate/figures.cpp
  evaluate/methods.cpp
  evaluate/metrics.cpp
  evaluate/monte_carlo.cpp
  evaluate/report.cpp
  evaluate/report_directory.cpp
  evaluate/response.cpp
  evaluate/response_estimator.cpp
  evaluate/response_table.cpp
  evaluate/survey.cpp
  evaluate/survey_nav_table.cpp
  evaluate/simulated_training.cpp
  evaluate/sweep.cpp
  evaluate/training_run.cpp
  evaluate/training_windows.cpp
  formats/calibration_json.cpp
  formats/calibration_report.cpp
  formats/estimate_file.cpp
  formats/estimate_table.cpp
  formats/input_stream.cpp
  formats/lsq_tables.cpp
  formats/output_file.cpp
  formats/record_csv.cpp
  formats/sample_source.cpp
  formats/scenario_toml.cpp
  formats/temporaries.cpp
  formats/weights_json.cpp
  gravity/differentiator.cpp
  gravity/eotvos.cpp
  gravity/gravity_settings.cpp
  gravity/normal_gravity.cpp
  gravity/reduction.cpp
  gravity/survey_filter.cpp
  gravity/survey_table.cpp
  gravity/tide.cpp
  io/binary_signal.cpp
  io/csv_reader.cpp
  io/csv_writer.cpp
  io/number_parse.cpp
  io/sample_clock.cpp
  io/signal_reader.cpp
  model/acceleration.cpp
  model/parameters.cpp
  model/transition.cpp
  pipeline/acceleration_spec.cpp
  pipeline/checked_estimator.cpp
  pipeline/estimate_files.cpp
  pipeline/estimate_pipeline.cpp
  pipeline/estimator_recipe.cpp
  pipeline/option_flags.cpp
  pipeline/run_checks.cpp
  pipeline/signal_units.cpp
  pipeline/startup_guess.cpp
  simulate/scenario.cpp
  simulate/simulator.cpp)
accelid_check_listed(${PROJECT_SOURCE_DIR}/src "*.cpp" ${ACCELID_SOURCES})
list(TRANSFORM ACCELID_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
# Two libraries from the one list, split by folder (cmake/targets.cmake): accelid::core is what an instrument
# links (the layers in ACCELID_CORE_LAYERS: no process spawning, no globals, no iostream; ctest core.symbols
# checks); accelid::accelid is everything else and links the core publicly, so a program that links
# accelid::accelid gets both.
set(ACCELID_CORE_LAYERS model estimate io)
accelid_split_sources(ACCELID_SOURCES "${ACCELID_CORE_LAYERS}" ACCELID_CORE_SOURCES ACCELID_FULL_SOURCES)

add_library(accelid_core ${ACCELID_CORE_SOURCES})
add_library(accelid::core ALIAS accelid_core)
set_target_properties(accelid_core PROPERTIES EXPORT_NAME core)
# Header-only private dependencies are BUILD_INTERFACE: a program that links the installed static library
# needs none of them (cmake/accelidConfig.cmake.in finds only what it must link).
target_link_libraries(accelid_core PUBLIC Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:Boost::headers> $<BUILD_INTERFACE:FastFloat::fast_float>)
target_include_directories(accelid_core SYSTEM PRIVATE $<BUILD_INTERFACE:${ACCELID_DRAGONBOX_INCLUDE}>)
accelid_library_properties(accelid_core)

if(NOT ACCELID_CORE_ONLY)
  add_library(accelid ${ACCELID_FULL_SOURCES})
  add_library(accelid::accelid ALIAS accelid)
  target_link_libraries(accelid PUBLIC accelid_core
    PRIVATE tomlplusplus::tomlplusplus $<BUILD_INTERFACE:Boost::headers>
      $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:FastFloat::fast_float>)
  target_include_directories(accelid SYSTEM PRIVATE ${ACCELID_GEOGRAPHICLIB_INCLUDE})
  target_link_libraries(accelid PRIVATE ${ACCELID_GEOGRAPHICLIB_LIBRARY})
  accelid_library_properties(accelid)
endif()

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
    cli_gravity.cpp
    cli_plot.cpp
    cli_report.cpp
    cli_response.cpp
    cli_simulate.cpp
    cli_train.cpp
    estimate_pipeline.cpp
    main.cpp
    mpi_campaign.cpp
    option_owners.cpp
    signals.cpp)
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
      DEPENDS accelid_cli ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake ${PROJECT_SOURCE_DIR}/cmake/man_examples.sh
      COMMENT "Generating the man page accelid.1 (help2man)")
    add_custom_target(accelid_man ALL DEPENDS ${PROJECT_BINARY_DIR}/man/accelid.1)
    install(FILES ${PROJECT_BINARY_DIR}/man/accelid.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  else()
    message(STATUS "help2man not found: no man page (install the Debian package help2man for accelid.1)")
  endif()
endif()

# ---- install and package export --------------------------------------------------------------------
if(ACCELID_CORE_ONLY)
  set(ACCELID_INSTALLED_LIBRARIES accelid_core)
else()
  set(ACCELID_INSTALLED_LIBRARIES accelid_core accelid)
endif()
install(TARGETS ${ACCELID_INSTALLED_LIBRARIES} EXPORT accelidTargets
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

# The README's C++ example: built by default, run by ctest. A core-only build compiles the simulator's sources
# into it (the example simulates its record; simulate/ depends only on model/ and Boost's headers).
if(PROJECT_IS_TOP_LEVEL)
  if(ACCELID_CORE_ONLY)
    set(quickstart_simulate ${ACCELID_FULL_SOURCES})
    list(FILTER quickstart_simulate INCLUDE REGEX "/src/simulate/")
    add_executable(accelid_quickstart examples/quickstart.cpp ${quickstart_simulate})
    target_link_libraries(accelid_quickstart PRIVATE accelid::core Boost::headers)
  else()
    add_executable(accelid_quickstart examples/quickstart.cpp)
    target_link_libraries(accelid_quickstart PRIVATE accelid::accelid)
  endif()
  accelid_set_warnings(accelid_quickstart)
  if(ACCELID_BUILD_TESTS)
    add_test(NAME example.quickstart COMMAND accelid_quickstart)
  endif()
endif()

# The layer rule (docs/architecture.md): no #include goes against the layers' direction.
if(PROJECT_IS_TOP_LEVEL AND ACCELID_BUILD_TESTS)
  add_test(NAME layers.check COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-layers)
  # The core's symbols: nothing that spawns a process, no iostream objects (scripts/check-core-symbols).
  if(CMAKE_NM AND CMAKE_OBJDUMP)
    add_test(NAME core.symbols COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-core-symbols
      --nm ${CMAKE_NM} --objdump ${CMAKE_OBJDUMP} $<TARGET_FILE:accelid_core>)
    if(TARGET accelid)
      # The check sees what it must: the full library (gnuplot's process, the CLI's figure global) fails it.
      add_test(NAME core.symbols.detects COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-core-symbols
        --nm ${CMAKE_NM} --objdump ${CMAKE_OBJDUMP} $<TARGET_FILE:accelid>)
      set_tests_properties(core.symbols.detects PROPERTIES WILL_FAIL TRUE)
    endif()
  endif()
endif()

# Docs that stay true (docs/testing.md): every documented command runs, every generated number is current.
# It runs the built command line and the Python package, so it needs both (the release preset builds them).
if(PROJECT_IS_TOP_LEVEL AND ACCELID_BUILD_TESTS AND TARGET accelid_cli AND ACCELID_PYTHON)
  add_test(NAME docs.check COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-docs --build-dir ${PROJECT_BINARY_DIR})
  set_tests_properties(docs.check PROPERTIES LABELS docs TIMEOUT 1200)
endif()
