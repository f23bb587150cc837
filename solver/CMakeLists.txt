# The FE solver: effects and their registry, the discrete operator, the
# problem (unknown, assembly, projection, diagnostics), and the solvers
# (stationary, time integration, spectrum, correlation, accuracy). Depends
# on meshes/, kernels/ and deal.II only.
file(GLOB solver_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.cc)
add_library(granbath_solver STATIC ${solver_sources})
target_include_directories(granbath_solver PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_solver PUBLIC granbath_meshes granbath_kernels granbath_dealii
                      PRIVATE granbath_warnings)
# CHOLMOD (SuiteSparse, which deal.II's UMFPACK brings along) for the
# symmetric positive definite mass matrix (solver/sparse_cholesky.h).
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
target_link_libraries(granbath_solver PRIVATE ${CHOLMOD_LIBRARY})
