# The application layer: scene parsing, the task registry and the tasks, the
# summary writer and output files; main.cc is the executable.
file(GLOB app_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/tasks/*.cc)
list(REMOVE_ITEM app_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(granbath_app STATIC ${app_sources})
# Every task draws its plot with scripts/plot_*.py from the source tree
# (run_plot_script, output.cc).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/output.cc PROPERTIES
  COMPILE_DEFINITIONS "GRANBATH_SCRIPTS_DIR=\"${CMAKE_SOURCE_DIR}/scripts\"")
# What --version and summary.json's provenance block say (app/provenance.h).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/provenance.cc PROPERTIES
  COMPILE_DEFINITIONS "GRANBATH_VERSION=\"${PROJECT_VERSION}\";GRANBATH_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";GRANBATH_RANDOM123_VERSION=\"${GRANBATH_RANDOM123_VERSION}\";GRANBATH_RANDOM123_SOURCE=\"${GRANBATH_RANDOM123_SOURCE}\"")
target_include_directories(granbath_app PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_app
  PUBLIC granbath_solver granbath_montecarlo nlohmann_json::nlohmann_json
  PRIVATE granbath_warnings)

# The commit granbath is built from (executable_commit(), app/provenance.h):
# build_commit.cc, written at every build by cmake/build_commit.cmake and
# changed only by a new commit or a change of the dirty flag. It is this
# executable's alone, so that a commit recompiles one tiny unit and relinks
# granbath, not every test that links granbath_app.
find_package(Git QUIET)
set(build_commit_cc ${CMAKE_CURRENT_BINARY_DIR}/build_commit.cc)
add_custom_target(granbath_build_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${build_commit_cc}
          -DGIT=${GIT_EXECUTABLE} -P ${CMAKE_SOURCE_DIR}/cmake/build_commit.cmake
  BYPRODUCTS ${build_commit_cc}
  COMMENT "The git commit of granbath"
  VERBATIM)

add_executable(granbath main.cc ${build_commit_cc})
add_dependencies(granbath granbath_build_commit)
target_link_libraries(granbath PRIVATE granbath_app granbath_warnings)
install(TARGETS granbath RUNTIME DESTINATION bin)
