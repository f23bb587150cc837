cmake_minimum_required(VERSION 3.16)

# deal.II's config must be found before project() so that its compiler flags
# can be used; we still set our own standard and build type.
find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
if(NOT DEAL_II_WITH_SUNDIALS OR NOT DEAL_II_WITH_UMFPACK)
  message(FATAL_ERROR "granbath needs deal.II built with SUNDIALS and UMFPACK")
endif()

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

project(granbath LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Boost REQUIRED)
find_package(GSL REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

enable_testing()

add_subdirectory(kernels)
add_subdirectory(meshes)
add_subdirectory(solver)
add_subdirectory(tests)
add_subdirectory(bench)
