# The finite-element layer: velocity mesh, effects and their registry, the
# discrete operator, the problem, and the solvers (stationary, time
# integration, spectrum, correlation). Depends on kernels/ and deal.II only.
file(GLOB fe_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.cc)
add_library(granbath_fe STATIC ${fe_sources})
target_include_directories(granbath_fe PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_fe PUBLIC granbath_kernels granbath_dealii PRIVATE granbath_warnings)
# CHOLMOD (SuiteSparse, which deal.II's UMFPACK brings along) for the
# symmetric positive definite mass matrix (fe/sparse_cholesky.h).
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
target_link_libraries(granbath_fe PRIVATE ${CHOLMOD_LIBRARY})
