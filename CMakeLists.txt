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
option(VISCOROUGH_NATIVE "Compile for this machine's instruction set (-march=native)" ON)

if(VISCOROUGH_NATIVE)
  # pip install . builds on the machine that runs it. Every target alike:
  # Eigen's vector alignment must agree across translation units. Measured
  # 5 % faster on a case of the paper's study (AVX2 and FMA for Eigen's loops).
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native VISCOROUGH_HAS_MARCH_NATIVE)
  if(VISCOROUGH_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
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
