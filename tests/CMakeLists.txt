# Unit tests: one GoogleTest executable per file; the file's prefix says which
# layer it tests (kernels_*, montecarlo_*, meshes_*, solver_*, app_*).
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
