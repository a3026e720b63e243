# The library targets (top CMakeLists.txt). ACCELID_SOURCES stays the one hand-kept list of src/; the split
# into the two libraries goes by folder, so a new source joins the right library by where it lives:
#   accelid::core     the layers in ACCELID_CORE_LAYERS (model, estimate, io): what an instrument links.
#                     No process spawning, no mutable globals, no iostream objects (ctest core.symbols), no
#                     exception out of step(); its private dependencies are header-only (Boost, fast_float).
#   accelid::accelid  every other layer (simulate, calibrate, formats, evaluate); links accelid::core PUBLIC,
#                     so `target_link_libraries(app PRIVATE accelid::accelid)` gives a program both.
# A new layer that a core layer includes must join ACCELID_CORE_LAYERS (scripts/check-layers keeps the
# direction); one that only the full library uses needs nothing here.

#   accelid_split_sources(<list var> "<core layers>" <core out var> <rest out var>)
# Splits the absolute paths .../src/<layer>/... of <list var> by their first folder under src/.
function(accelid_split_sources list_var layers core_var rest_var)
  list(JOIN layers "|" alternatives)
  set(core ${${list_var}})
  set(rest ${${list_var}})
  list(FILTER core INCLUDE REGEX "/src/(${alternatives})/")
  list(FILTER rest EXCLUDE REGEX "/src/(${alternatives})/")
  set(${core_var} ${core} PARENT_SCOPE)
  set(${rest_var} ${rest} PARENT_SCOPE)
endfunction()

# What both libraries share: C++20 without extensions, PIC, the include folder, the version, the warnings, and
# Eigen's allocation guard in Debug builds (PRIVATE: tests/CMakeLists.txt sets it for the tests, a program
# that links the library does not inherit it; it lets a test prove a per-sample path never allocates).
function(accelid_library_properties target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_definitions(${target} PUBLIC ACCELID_VERSION="${PROJECT_VERSION}"
    PRIVATE $<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>)
  accelid_set_warnings(${target})
endfunction()
