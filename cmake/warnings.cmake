# Warnings go on targets, never globally.
function(accelid_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
      -Wno-sign-conversion $<$<BOOL:${ACCELID_WERROR}>:-Werror>)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 at -O3 reports -Wrestrict inside libstdc++'s std::string operator+ (GCC bug 105651),
    # a false positive in code we do not own.
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 12.3
     AND "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}" MATCHES "-march=|-mavx512")
    # With AVX-512 enabled, GCC before 12.3 reports false positives inside its own avx512fintrin.h wherever Eigen's
    # packet code is inlined: -Wuninitialized for the deliberate `__Y = __Y` of _mm512_undefined_pd (GCC bug
    # 105593) and -Warray-bounds for 8-double packet loads in Eigen's (never taken) vector path of dynamic blocks
    # of 3- and 6-vectors. The `native` preset on an AVX-512 CPU would not build with -Werror. Only builds for a
    # chosen -march (or -mavx512*) drop these two warnings; the release, debug and asan builds keep them.
    target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-array-bounds)
  endif()
endfunction()
