# Pure physics: no deal.II, no I/O. Every .cc here is part of the library.
file(GLOB kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(granbath_kernels STATIC ${kernel_sources})
target_include_directories(granbath_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_kernels PUBLIC Boost::boost GSL::gsl PRIVATE granbath_warnings)
set_target_properties(granbath_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)
