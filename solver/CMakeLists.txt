# The master-equation Monte Carlo has no FE dependency and is its own library.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/monte_carlo/CMakeLists.txt)
  add_subdirectory(monte_carlo)
endif()
