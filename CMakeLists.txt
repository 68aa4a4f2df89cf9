cmake_minimum_required(VERSION 3.20)
project(vibroshear VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VIBROSHEAR_NATIVE "Tune the engine for the build machine's processor (-march=native)" ON)
option(VIBROSHEAR_TESTS "Build the tests" ON)
set(VIBROSHEAR_ARCH "" CACHE STRING "Explicit -march value (overrides VIBROSHEAR_NATIVE), e.g. x86-64-v3 for valgrind")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Math: Student's t quantiles
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)
# MPI (docs/cluster.md): `mpirun -np R vibroshear sweep ...` farms jobs over ranks. On when an
# MPI is found (Debian: libopenmpi-dev); without it the build is the plain one.
find_package(MPI QUIET COMPONENTS C)
option(VIBROSHEAR_MPI "Build the MPI job farm (needs an MPI, e.g. libopenmpi-dev)" ${MPI_C_FOUND})
if(VIBROSHEAR_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
endif()
message(STATUS "vibroshear: MPI job farm (VIBROSHEAR_MPI): ${VIBROSHEAR_MPI}")

add_library(vibroshear_warnings INTERFACE)
target_compile_options(vibroshear_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

set(VIBROSHEAR_TUNE "" CACHE STRING
    "Explicit -mtune value; empty: the compiler's own, except as below for AVX-512 AMD processors under g++ 12")
add_library(vibroshear_arch INTERFACE)
set(vibroshear_tune "${VIBROSHEAR_TUNE}")
if(VIBROSHEAR_ARCH)
  target_compile_options(vibroshear_arch INTERFACE -march=${VIBROSHEAR_ARCH})
elseif(VIBROSHEAR_NATIVE)
  target_compile_options(vibroshear_arch INTERFACE -march=native)
  # g++ 12 knows no AMD processor with AVX-512 (Zen 4 and 5 came in g++ 13 and 14): on
  # them -march=native enables AVX-512 but tunes for znver3, whose cost model has no
  # 512-bit instructions. Tuned for an Intel AVX-512 processor instead, the frictional
  # pair loop runs about 3 % faster on a Zen 5 processor (the same results bit for bit,
  # the other scenes as fast; docs/performance.md).
  if(NOT VIBROSHEAR_TUNE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -march=native -Q --help=target
                    OUTPUT_VARIABLE vibroshear_native ERROR_QUIET RESULT_VARIABLE vibroshear_native_rc)
    if(vibroshear_native_rc EQUAL 0 AND vibroshear_native MATCHES "-mtune=[ \t]*znver[123]"
       AND vibroshear_native MATCHES "-mavx512f[ \t]+\\[enabled\\]")
      set(vibroshear_tune icelake-server)
      message(STATUS "vibroshear: AVX-512 AMD processor that ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} tunes as znver3: -mtune=${vibroshear_tune}")
    endif()
  endif()
endif()
if(vibroshear_tune)
  target_compile_options(vibroshear_arch INTERFACE -mtune=${vibroshear_tune})
endif()

# Version and git commit, baked into every results file: a header regenerated at every
# build (cmake/git_version.cmake), so a rebuild after a commit records the new commit.
set(VIBROSHEAR_VERSION_HEADER ${PROJECT_BINARY_DIR}/generated/vibroshear_version.hpp)
add_custom_target(vibroshear_version ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${VIBROSHEAR_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/git_version.cmake
  BYPRODUCTS ${VIBROSHEAR_VERSION_HEADER}
  COMMENT "Recording the git commit")
add_library(vibroshear_version_info INTERFACE)
target_include_directories(vibroshear_version_info INTERFACE ${PROJECT_BINARY_DIR}/generated)
add_dependencies(vibroshear_version_info vibroshear_version)

add_subdirectory(engine)
add_subdirectory(sweep)
if(VIBROSHEAR_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
