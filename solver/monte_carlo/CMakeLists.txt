# Master-equation Monte Carlo: no deal.II. Every .cc here is part of the library.
file(GLOB montecarlo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(granbath_montecarlo STATIC ${montecarlo_sources})
target_include_directories(granbath_montecarlo PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_montecarlo
  PUBLIC granbath_kernels Threads::Threads PkgConfig::FFTW3 nlohmann_json::nlohmann_json)
# -fno-math-errno: sqrt inlines without an errno branch (errno is never read).
target_compile_options(granbath_montecarlo PRIVATE -Wall -Wextra -fno-math-errno)
# The hot loop is the library's whole cost: optimise it even in Debug-less builds
# that leave CMAKE_BUILD_TYPE empty. No -march: the CI machine may differ.
if(NOT CMAKE_BUILD_TYPE MATCHES "Debug")
  target_compile_options(granbath_montecarlo PRIVATE -O3)
endif()
set_target_properties(granbath_montecarlo PROPERTIES POSITION_INDEPENDENT_CODE ON)
