# Several processes (docs/parallel.md): mpirun -np 2 gives the serial run's
# outputs bitwise; a bad scene is one error line under mpirun too.
find_program(GRANBATH_MPIRUN NAMES mpirun mpiexec REQUIRED)
set(scenes ${CMAKE_SOURCE_DIR}/tests/scenes)
# case:name:scene:shares|serial:relative tolerance (0 = bitwise; the FE sweep's
# points run on one core per rank, and deal.II's reductions depend on the
# thread count at round-off: 1e-12).
foreach(case_scene IN ITEMS same:monte_carlo:mc_elastic_bath_M2:shares:0
                            same:monte_carlo_3d:mc_spheres_no_bath_M2:shares:0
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

# Interruption under mpirun (tests/scenes/interrupt_test.py with MPIRUN): a
# signal to mpirun stops every rank of a shared Monte Carlo, rank 0 writes the
# batches of all; SIGKILL to mpirun and the ranks leaves the ranks' own timer
# checkpoints (checkpoint.json, checkpoint.rank-1.json); --resume with 2 ranks
# (and, after the kill, with 1 process) ends bitwise equal to the serial run.
# A sweep under mpirun: the complete points are kept, the scene run again
# with 2 ranks ends equal to the serial sweep.
foreach(case_scene_signal IN ITEMS signal:monte_carlo_M100:INT
                                   checkpoint:monte_carlo_M100:KILL
                                   sweep:sweep_monte_carlo:INT)
  string(REPLACE ":" ";" parts ${case_scene_signal})
  list(GET parts 0 case)
  list(GET parts 1 scene)
  list(GET parts 2 signal)
  add_test(NAME mpi/interrupt_${case}_${scene}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/scenes/interrupt_test.py
                   $<TARGET_FILE:granbath> ${case}
                   ${scenes}/interrupt/${scene}.prm ${signal} ${GRANBATH_MPIRUN})
  set_tests_properties(mpi/interrupt_${case}_${scene} PROPERTIES
                       LABELS "mpi;interrupt" TIMEOUT 600 PROCESSORS 2)
endforeach()
# Past the quick start's time budget (each starts mpirun and 2 ranks):
# scripts/test.sh --all and CI run them (README).
get_property(mpi_tests DIRECTORY PROPERTY TESTS)
foreach(test ${mpi_tests})
  set_property(TEST ${test} APPEND PROPERTY LABELS slow)
endforeach()
