find_package(benchmark REQUIRED)
# The benchmark peer of the Kalman rows (BM_OpenCVKalman); optional: `scripts/install-deps --extras`.
find_package(OpenCV QUIET COMPONENTS core video)
if(OpenCV_FOUND)
  message(STATUS "accelid_bench: OpenCV ${OpenCV_VERSION} found, BM_OpenCVKalman is built")
else()
  message(STATUS "accelid_bench: OpenCV (core, video) not found, BM_OpenCVKalman is not built (libopencv-dev)")
endif()

# Links the peers into `target` when they are available.
function(accelid_bench_peers target)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(OpenCV_FOUND)
    target_compile_definitions(${target} PRIVATE ACCELID_HAVE_OPENCV)
    target_include_directories(${target} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(${target} PRIVATE ${OpenCV_LIBS})
  endif()
endfunction()

set(ACCELID_BENCH_SOURCES
  adaline_bench.cpp
  adaptive_bench.cpp
  campaign_bench.cpp
  evaluate_bench.cpp
  generic_ekf_peer_bench.cpp
  io_bench.cpp
  kalman_bench.cpp
  lsq_bench.cpp
  opencv_peer_bench.cpp
  simulate_bench.cpp
  window_fit_bench.cpp
  worst_step_bench.cpp)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR} "*_bench.cpp" ${ACCELID_BENCH_SOURCES})
list(TRANSFORM ACCELID_BENCH_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
if(NOT OpenCV_FOUND)
  list(FILTER ACCELID_BENCH_SOURCES EXCLUDE REGEX "opencv_peer_bench\\.cpp$")
endif()
if(ACCELID_BENCH_SOURCES)
  add_executable(accelid_bench ${ACCELID_BENCH_SOURCES})
  target_link_libraries(accelid_bench PRIVATE accelid::accelid benchmark::benchmark_main)
  accelid_bench_peers(accelid_bench)
  accelid_set_warnings(accelid_bench)
endif()

# Instructions per sample under callgrind (scripts/callgrind runs it): one workload per run, counted between
# CALLGRIND_START/STOP_INSTRUMENTATION (the macros are no-ops when valgrind's header is missing).
add_executable(accelid_instructions ${CMAKE_CURRENT_SOURCE_DIR}/instructions.cpp)
target_link_libraries(accelid_instructions PRIVATE accelid::accelid benchmark::benchmark)
accelid_bench_peers(accelid_instructions)
accelid_set_warnings(accelid_instructions)
