cmake_minimum_required(VERSION 3.18)
project(viscorough VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VISCOROUGH_WITH_PYTHON "Build the pybind11 module viscorough._core" OFF)
option(VISCOROUGH_WITH_TESTS "Build the C++ unit tests (ctest)" ${PROJECT_IS_TOP_LEVEL})
option(VISCOROUGH_WITH_BENCH "Build the standalone C++ benchmark" ${PROJECT_IS_TOP_LEVEL})
option(VISCOROUGH_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI)" OFF)
option(VISCOROUGH_NATIVE
       "Compile for this machine's instruction set (-march=native): faster, but the \
module then runs only on CPUs with the same instruction-set extensions" OFF)

# The default build targets the compiler's baseline (x86-64 on x86-64, so any
# x86-64-v2 CPU numpy 2 runs on): a module installed once on a cluster's
# shared disk must import on every node. FFTW dispatches SIMD at run time.
if(VISCOROUGH_NATIVE)
  # Every target alike: Eigen's vector alignment must agree across translation
  # units.
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native VISCOROUGH_HAS_MARCH_NATIVE)
  if(NOT VISCOROUGH_HAS_MARCH_NATIVE)
    message(FATAL_ERROR "VISCOROUGH_NATIVE=ON, but ${CMAKE_CXX_COMPILER_ID} does not accept -march=native")
  endif()
  add_compile_options(-march=native)
endif()

# Warning flags of the project's own targets (viscorough::warnings). -Werror
# covers every warning the compiler gives from the project's code as written.
# The flow-sensitive middle-end warnings are left as warnings: GCC issues them
# after inlining Eigen and its own intrinsics headers, so whether they fire
# depends on the target's instruction set and on third-party code (GCC 12
# reports the self-initialised placeholder of _mm512_undefined_pd in
# avx512fintrin.h as -Wmaybe-uninitialized inside Eigen's predux, GCC PR 105593).
add_library(viscorough_warnings INTERFACE)
add_library(viscorough::warnings ALIAS viscorough_warnings)
target_compile_options(viscorough_warnings INTERFACE -Wall -Wextra)
if(VISCOROUGH_WARNINGS_AS_ERRORS)
  target_compile_options(viscorough_warnings INTERFACE -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(viscorough_warnings INTERFACE -Wno-error=maybe-uninitialized
      -Wno-error=array-bounds -Wno-error=stringop-overflow)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

add_subdirectory(cpp)
if(VISCOROUGH_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(VISCOROUGH_WITH_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(VISCOROUGH_WITH_BENCH)
  add_subdirectory(bench)
endif()

message(STATUS "viscorough ${PROJECT_VERSION}: Eigen ${Eigen3_VERSION}, FFTW ${FFTW3_VERSION}, "
               "python=${VISCOROUGH_WITH_PYTHON} tests=${VISCOROUGH_WITH_TESTS} "
               "bench=${VISCOROUGH_WITH_BENCH} native=${VISCOROUGH_NATIVE}")
