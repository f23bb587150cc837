# The stability suite (stability.py, docs/stability.md): the extremes matrix,
# one ctest test a group, and fixed-seed fuzzing of valid and invalid scenes.
# Labels `hard` and `slow` (scripts/test.sh --all, CI). The long sweep is run by hand:
#   tests/stability/stability.py build/bin/granbath long 2000
foreach(group IN ITEMS langevin_stationary langevin_evolve kramers_moyal boltzmann monte_carlo
                       monte_carlo_3d)
  add_test(NAME hard/${group}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/stability.py
                   $<TARGET_FILE:granbath> matrix ${group})
  set_tests_properties(hard/${group} PROPERTIES LABELS hard TIMEOUT 900)
endforeach()
add_test(NAME hard/fuzz_valid
         COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/stability.py
                 $<TARGET_FILE:granbath> fuzz-valid 30 20261215)
add_test(NAME hard/fuzz_invalid
         COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/stability.py
                 $<TARGET_FILE:granbath> fuzz-invalid 60 20261216)
set_tests_properties(hard/fuzz_valid hard/fuzz_invalid PROPERTIES LABELS hard TIMEOUT 900)
# Past the quick start's time budget (214 s of test time): scripts/test.sh
# --all and CI run them (README).
foreach(group IN ITEMS langevin_stationary langevin_evolve kramers_moyal boltzmann monte_carlo
                       monte_carlo_3d fuzz_valid fuzz_invalid)
  set_property(TEST hard/${group} APPEND PROPERTY LABELS slow)
endforeach()
