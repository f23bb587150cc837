# The master-equation Monte Carlo has no FE dependency and is its own library.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/monte_carlo/CMakeLists.txt)
  add_subdirectory(monte_carlo)
endif()

# The FE solver library: meshes/, solver/ and solver/effects/.
file(GLOB solver_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.cc
  ${CMAKE_SOURCE_DIR}/meshes/*.cc)
list(REMOVE_ITEM solver_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(granbath_solver STATIC ${solver_sources})
target_include_directories(granbath_solver PUBLIC ${CMAKE_SOURCE_DIR})
# deal.II, set up by hand rather than deal_ii_setup_target() so that its flags,
# include directories and library propagate (PUBLIC) to tests and benchmarks.
separate_arguments(deal_ii_flags UNIX_COMMAND
  "${DEAL_II_CXX_FLAGS} ${DEAL_II_CXX_FLAGS_RELEASE}")
target_include_directories(granbath_solver SYSTEM PUBLIC ${DEAL_II_INCLUDE_DIRS})
target_compile_options(granbath_solver PUBLIC $<$<COMPILE_LANGUAGE:CXX>:${deal_ii_flags}>)
target_compile_definitions(granbath_solver PUBLIC
  ${DEAL_II_USER_DEFINITIONS} ${DEAL_II_USER_DEFINITIONS_RELEASE})
target_link_libraries(granbath_solver PUBLIC ${DEAL_II_LIBRARIES_RELEASE}
  granbath_kernels nlohmann_json::nlohmann_json)
separate_arguments(deal_ii_link_flags UNIX_COMMAND
  "${DEAL_II_LINKER_FLAGS} ${DEAL_II_LINKER_FLAGS_RELEASE}")
target_link_options(granbath_solver PUBLIC ${deal_ii_link_flags})
if(TARGET granbath_montecarlo)
  target_link_libraries(granbath_solver PUBLIC granbath_montecarlo)
  target_compile_definitions(granbath_solver PUBLIC GRANBATH_WITH_MONTE_CARLO)
endif()

add_executable(granbath main.cc)
target_link_libraries(granbath PRIVATE granbath_solver)
