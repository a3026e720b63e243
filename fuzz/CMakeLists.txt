# libFuzzer targets (clang only): cmake --preset fuzz && cmake --build --preset fuzz
# Each target is run by .ci/run for a bounded time over a copy of its seed corpus (fuzz/corpus/<target>).
file(GLOB ACCELID_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src ${ACCELID_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE accelid::accelid)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
