# accelid_soak: the long-run check (docs/testing.md "Long runs"). Not a test and not in ctest: it runs for
# minutes. Build it in Release: cmake --build build/release --target accelid_soak
add_executable(accelid_soak soak.cpp)
target_link_libraries(accelid_soak PRIVATE accelid::accelid)
# In Debug the per-sample loop runs under Eigen's allocation guard too, like the tests.
target_compile_definitions(accelid_soak PRIVATE $<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>)
accelid_set_warnings(accelid_soak)
