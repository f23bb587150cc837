# Unit tests: one GoogleTest executable per file; the file's prefix says which
# layer it tests (kernels_*, montecarlo_*, meshes_*, solver_*, app_*). Files
# ending in _slow_test.cc hold the cases over about 15 s: label slow, run by
# scripts/test.sh --all and CI, not by plain scripts/test.sh (README).
include(GoogleTest)

function(granbath_unit_tests prefix library)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${prefix}_*.cc)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(test_${name} ${source})
    target_link_libraries(test_${name} PRIVATE ${library} granbath_warnings
                          GTest::gtest GTest::gtest_main)
    gtest_discover_tests(test_${name} TEST_PREFIX "unit/" DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS unit)
    if(name MATCHES "_slow_test$")
      # Labels unit and slow are set on the discovered cases after their own
      # file is read: gtest_discover_tests's PROPERTIES cannot carry a list of
      # two labels through to the discovery script.
      set(slow_labels ${CMAKE_CURRENT_BINARY_DIR}/test_${name}_slow_labels.cmake)
      file(WRITE ${slow_labels}
           "foreach(test IN LISTS test_${name}_TESTS)\n"
           "  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"unit;slow\")\n"
           "endforeach()\n")
      set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${slow_labels})
    endif()
  endforeach()
endfunction()

granbath_unit_tests(kernels granbath_kernels)
granbath_unit_tests(montecarlo granbath_montecarlo)
granbath_unit_tests(meshes granbath_meshes)
# solver_ tests build their scenes with the app layer's parser (tests/support/scene_builder.h).
granbath_unit_tests(solver granbath_app)
granbath_unit_tests(app granbath_app)

add_subdirectory(scenes)
add_subdirectory(rules)
add_subdirectory(stability)
add_subdirectory(mpi)
add_subdirectory(python)
