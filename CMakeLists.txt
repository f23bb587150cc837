cmake_minimum_required(VERSION 3.16)

# deal.II's config must be found before project() so that its compiler flags
# can be used; we still set our own standard and build type.
find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
foreach(feature SUNDIALS UMFPACK ARPACK PETSC)
  if(NOT DEAL_II_WITH_${feature})
    message(FATAL_ERROR "granbath needs deal.II built with ${feature}")
  endif()
endforeach()
# The iterative stationary solve's BoomerAMG (solver/iterative_solver.h).
if(NOT DEAL_II_PETSC_WITH_HYPRE)
  message(FATAL_ERROR "granbath needs deal.II's PETSc built with hypre (BoomerAMG)")
endif()

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type: Release or Debug" FORCE)
endif()

# The version --version and every summary.json report (app/provenance.h).
project(granbath VERSION 0.1.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Executables (granbath, tests, benchmarks) all land in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(GRANBATH_WERROR "Treat compiler warnings as errors (scripts/build.sh, i.e. both quick-start commands and CI, turns it on)" OFF)

find_package(Boost REQUIRED)
find_package(GSL REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

# Random123 is header-only (Debian: librandom123-dev); find it explicitly so a
# missing package fails at configure time, not deep in a compile.
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
add_library(granbath_random123 INTERFACE)
target_include_directories(granbath_random123 SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR})
# Its headers carry no version: ask dpkg for the package that installed them
# (Debian's version string, e.g. 1.14.0+dfsg-4); "unknown" elsewhere.
set(GRANBATH_RANDOM123_VERSION unknown)
set(GRANBATH_RANDOM123_SOURCE "its headers carry no version and no package manager names one")
find_program(DPKG_QUERY dpkg-query)
if(DPKG_QUERY)
  execute_process(COMMAND ${DPKG_QUERY} -S ${RANDOM123_INCLUDE_DIR}/Random123/philox.h
                  RESULT_VARIABLE status OUTPUT_VARIABLE owner ERROR_QUIET
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  string(REGEX REPLACE ":.*" "" package "${owner}")
  if(status EQUAL 0 AND package MATCHES "^[a-z0-9.+-]+$")
    execute_process(COMMAND ${DPKG_QUERY} -W -f=\${Version} ${package}
                    RESULT_VARIABLE status OUTPUT_VARIABLE version ERROR_QUIET
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(status EQUAL 0 AND NOT version STREQUAL "")
      set(GRANBATH_RANDOM123_VERSION ${version})
      set(GRANBATH_RANDOM123_SOURCE "Debian package ${package}, as its headers carry no version")
    endif()
  endif()
endif()
message(STATUS "Random123 ${GRANBATH_RANDOM123_VERSION} (${GRANBATH_RANDOM123_SOURCE})")

# One warning policy for every target of ours (not for deal.II's headers,
# which are included as SYSTEM).
add_library(granbath_warnings INTERFACE)
target_compile_options(granbath_warnings INTERFACE -Wall -Wextra -Wshadow)
if(GRANBATH_WERROR)
  target_compile_options(granbath_warnings INTERFACE -Werror)
endif()

# deal.II with its own per-build-type setup (what DEAL_II_SETUP_TARGET does,
# as an interface target so that it propagates to tests and benchmarks): a
# Debug build links libdeal.ii.g.so and defines DEBUG, so deal.II's Asserts
# are active; a Release build links the optimised library with NDEBUG.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(deal_ii_config DEBUG)
else()
  set(deal_ii_config RELEASE)
endif()
add_library(granbath_dealii INTERFACE)
separate_arguments(deal_ii_flags UNIX_COMMAND
  "${DEAL_II_CXX_FLAGS} ${DEAL_II_CXX_FLAGS_${deal_ii_config}}")
separate_arguments(deal_ii_link_flags UNIX_COMMAND
  "${DEAL_II_LINKER_FLAGS} ${DEAL_II_LINKER_FLAGS_${deal_ii_config}}")
target_include_directories(granbath_dealii SYSTEM INTERFACE ${DEAL_II_INCLUDE_DIRS})
target_compile_options(granbath_dealii INTERFACE $<$<COMPILE_LANGUAGE:CXX>:${deal_ii_flags}>)
target_compile_definitions(granbath_dealii INTERFACE
  ${DEAL_II_USER_DEFINITIONS} ${DEAL_II_USER_DEFINITIONS_${deal_ii_config}})
target_link_libraries(granbath_dealii INTERFACE ${DEAL_II_LIBRARIES_${deal_ii_config}})
target_link_options(granbath_dealii INTERFACE ${deal_ii_link_flags})

enable_testing()

# The layers, lowest first; each includes only what is below it
# (docs/architecture.md).
add_subdirectory(kernels)
add_subdirectory(monte_carlo)
add_subdirectory(meshes)
add_subdirectory(solver)
add_subdirectory(app)
# The Python package on the app layer (docs/python.md).
add_subdirectory(python)
add_subdirectory(tests)

# Benchmarks are optional: built when Google Benchmark is installed.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
else()
  message(STATUS "Google Benchmark not found: benchmarks in bench/ are not built")
endif()
