find_package(GTest REQUIRED)
include(GoogleTest)
# One <concept>_test.cpp per header; every file becomes one executable so a helper can add a test
# without touching this list.
file(GLOB ACCELID_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${ACCELID_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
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
