# Several processes (docs/parallel.md): mpirun -np 2 gives the serial run's
# outputs bitwise; a bad scene is one error line under mpirun too.
find_program(GRANBATH_MPIRUN NAMES mpirun mpiexec REQUIRED)
set(scenes ${CMAKE_SOURCE_DIR}/tests/scenes)
# case:name:scene:shares|serial:relative tolerance (0 = bitwise; the FE sweep's
# points run on one core per rank, and deal.II's reductions depend on the
# thread count at round-off: 1e-12).
foreach(case_scene IN ITEMS same:monte_carlo:mc_elastic_bath_M2:shares:0
                            same:sweep_monte_carlo:sweep/mc_outer:shares:0
                            same:sweep_stationary:sweep/alpha_stationary:shares:1e-12
                            same:stationary:bath_only:serial:0
                            bad:bad_scene:bad_negative_mass:serial:0)
  string(REPLACE ":" ";" parts ${case_scene})
  list(GET parts 0 case)
  list(GET parts 1 name)
  list(GET parts 2 scene)
  list(GET parts 3 shares)
  list(GET parts 4 rtol)
  add_test(NAME mpi/${case}_${name}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.py
                   $<TARGET_FILE:granbath> ${GRANBATH_MPIRUN} ${case}
                   ${scenes}/${scene}.prm ${shares} ${rtol})
  # Two ranks on two cores: each test holds both.
  set_tests_properties(mpi/${case}_${name} PROPERTIES LABELS mpi TIMEOUT 300
                       PROCESSORS 2)
endforeach()
