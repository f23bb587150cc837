# Unit tests: one GoogleTest executable per file; the file's prefix says which
# library it tests (kernels_*, montecarlo_*, solver_*).
include(GoogleTest)

function(granbath_unit_tests prefix library)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${prefix}_*.cc)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(test_${name} ${source})
    target_link_libraries(test_${name} PRIVATE ${library} GTest::gtest GTest::gtest_main)
    gtest_discover_tests(test_${name} TEST_PREFIX "unit/" DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS unit)
  endforeach()
endfunction()

granbath_unit_tests(kernels granbath_kernels)
if(TARGET granbath_montecarlo)
  granbath_unit_tests(montecarlo granbath_montecarlo)
endif()
if(TARGET granbath_solver)
  granbath_unit_tests(solver granbath_solver)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/CMakeLists.txt)
  add_subdirectory(scenes)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/convergence/CMakeLists.txt)
  add_subdirectory(convergence)
endif()
