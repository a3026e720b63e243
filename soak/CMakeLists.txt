# accelid_soak: the long-run program of issue 8 (README "Long runs"). Not a test and not in ctest: it runs
# for minutes. Build it in Release: cmake --build build/release --target accelid_soak
add_executable(accelid_soak soak.cpp)
target_link_libraries(accelid_soak PRIVATE accelid::accelid)
accelid_set_warnings(accelid_soak)
