# Velocity meshes: axis sizing and grading, the automatic domain, the stage
# planner of a mesh that follows P, the point locator of a tensor-product
# mesh. Depends on kernels/ and deal.II only.
file(GLOB meshes_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(granbath_meshes STATIC ${meshes_sources})
target_include_directories(granbath_meshes PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_meshes PUBLIC granbath_kernels granbath_dealii PRIVATE granbath_warnings)
