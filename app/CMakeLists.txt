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
target_include_directories(granbath_app PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_app
  PUBLIC granbath_solver granbath_montecarlo nlohmann_json::nlohmann_json
  PRIVATE granbath_warnings)

add_executable(granbath main.cc)
target_link_libraries(granbath PRIVATE granbath_app granbath_warnings)
