# libFuzzer targets (clang only): cmake --preset fuzz && cmake --build --preset fuzz
# Each target is run by .ci/run for a bounded time over a copy of its seed corpus (fuzz/corpus/<target>).
set(ACCELID_FUZZERS
  binary_signal_fuzz
  csv_reader_fuzz
  scenario_toml_fuzz
  timed_step_fuzz
  weights_json_fuzz)
list(TRANSFORM ACCELID_FUZZERS APPEND .cpp OUTPUT_VARIABLE ACCELID_FUZZ_SOURCES)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR} "*_fuzz.cpp" ${ACCELID_FUZZ_SOURCES})
foreach(name ${ACCELID_FUZZERS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE accelid::accelid)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
