# Scene tests: every tests/scenes/*.prm is one ctest test, run by
# run_scene_test.py against the granbath executable (see that script).
find_program(SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SYSTEM_PYTHON3)
  find_program(SYSTEM_PYTHON3 NAMES python3 REQUIRED)
endif()
file(GLOB scene_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.prm)
foreach(scene ${scene_tests})
  get_filename_component(name ${scene} NAME_WE)
  add_test(NAME scene/${name}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/run_scene_test.py
                   $<TARGET_FILE:granbath> ${scene}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(scene/${name} PROPERTIES LABELS scene TIMEOUT 600)
endforeach()

# Every shipped scene must parse and pass its checks (granbath --validate).
file(GLOB_RECURSE shipped_scenes CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/parameters/*.prm)
foreach(scene ${shipped_scenes})
  if(scene MATCHES "/include/")
    continue()
  endif()
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/parameters ${scene})
  add_test(NAME validate/${rel} COMMAND granbath --validate ${scene})
  set_tests_properties(validate/${rel} PROPERTIES LABELS validate
                       FAIL_REGULAR_EXPRESSION "warning")
endforeach()

# Every shipped scene with recorded Expectations passes them (granbath
# --check, docs/accuracy.md "Regression checks"): the cheap ones (a few
# seconds each) under label check-shipped in the default suite, the rest
# under label slow (scripts/test.sh --all). Times: docs/accuracy.md.
set(check_shipped_cheap default.prm paper/fig1_M100_kramers_moyal.prm
                        paper/fig1_M100_langevin.prm paper/fig1_M25_kramers_moyal.prm
                        paper/fig1_M25_langevin.prm paper/fig1_M2_kramers_moyal.prm
                        paper/fig1_M2_langevin.prm paper/fig1_M5_kramers_moyal.prm
                        paper/fig1_M5_langevin.prm 3d/monte_carlo_M100.prm 3d/langevin_M100.prm
                        3d/kramers_moyal_M25.prm
                        3d/monte_carlo_M25.prm)
foreach(scene ${shipped_scenes})
  if(scene MATCHES "/include/")
    continue()
  endif()
  file(READ ${scene} text)
  if(NOT text MATCHES "\nsubsection Expectations")
    continue()
  endif()
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/parameters ${scene})
  # run_scene_test.py: granbath --check into a fresh directory (a sweep
  # would otherwise resume its points from an earlier run, not recompute).
  add_test(NAME check-shipped/${rel}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/run_scene_test.py
                   $<TARGET_FILE:granbath> ${scene}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  if(rel IN_LIST check_shipped_cheap)
    set_tests_properties(check-shipped/${rel} PROPERTIES LABELS check-shipped TIMEOUT 300)
  else()
    set_tests_properties(check-shipped/${rel} PROPERTIES LABELS slow TIMEOUT 3600)
  endif()
endforeach()

# Task = sweep (sweep_test.py): rows equal single runs, a failing point, resume
# after deleted/corrupted markers and after a kill.
foreach(case_scene IN ITEMS equals:alpha_stationary equals:mc_outer failing:failing_point
                            resume:alpha_stationary interrupt:mass_slow
                            theory:theory_curve)
  string(REPLACE ":" ";" parts ${case_scene})
  list(GET parts 0 case)
  list(GET parts 1 scene)
  add_test(NAME sweep/${case}_${scene}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py
                   $<TARGET_FILE:granbath> ${case}
                   ${CMAKE_CURRENT_SOURCE_DIR}/sweep/${scene}.prm)
  set_tests_properties(sweep/${case}_${scene} PROPERTIES LABELS sweep TIMEOUT 300)
endforeach()

# Task = convergence (convergence_test.py): work_precision.csv == .json, errors
# against the reference they name, the PNG; without python a warning, no PNG.
foreach(case IN ITEMS files noplot)
  add_test(NAME convergence/${case}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/convergence_test.py
                   $<TARGET_FILE:granbath> ${case}
                   ${CMAKE_CURRENT_SOURCE_DIR}/convergence/files.prm)
  set_tests_properties(convergence/${case} PROPERTIES LABELS convergence TIMEOUT 300)
endforeach()
# The plot of every run (plots_test.py, docs/plots.md): each task's PNG, the
# data the plots show against exact answers, Output/Plot = false, and no
# matplotlib (a warning, exit 0).
foreach(case_scene_png IN ITEMS png:stationary_langevin:stationary.png
                                png:evolve_bath:evolve.png
                                png:monte_carlo_bath:monte_carlo.png
                                png:compare_M100:compare.png
                                compare-range:compare_M2:compare.png
                                slice-range:stationary_km_M2:stationary.png
                                evolve-range:evolve_km_M2:evolve.png
                                stationary:stationary_langevin:- stationary:stationary_density:-
                                radial:stationary_langevin:- radial:stationary_langevin_drift:-
                                isotropic:stationary_km:- anisotropic:stationary_km_drift:-
                                evolve:evolve_bath:- monte-carlo:monte_carlo_bath:-
                                off:plot_off:- nomatplotlib:stationary_langevin:stationary.png)
  string(REPLACE ":" ";" parts ${case_scene_png})
  list(GET parts 0 case)
  list(GET parts 1 scene)
  list(GET parts 2 png)
  add_test(NAME plots/${case}_${scene}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/plots_test.py
                   $<TARGET_FILE:granbath> ${case}
                   ${CMAKE_CURRENT_SOURCE_DIR}/plots/${scene}.prm ${png})
  set_tests_properties(plots/${case}_${scene} PROPERTIES LABELS plots TIMEOUT 120)
endforeach()

# granbath --check / --record (check_test.py): a wrong expectation fails and
# names the quantity, --record then --check passes, no expectations is an
# error, malformed expectations fail --validate; every numeric summary key of
# each task is a known quantity (all-quantities, on a quick scene per task).
foreach(case IN ITEMS wrong record no-expectations validate)
  add_test(NAME check/${case}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_test.py
                   $<TARGET_FILE:granbath> ${case})
  set_tests_properties(check/${case} PROPERTIES LABELS check TIMEOUT 300)
endforeach()
foreach(scene IN ITEMS bath_only mc_elastic_bath_M2 check/evolve_short sweep/alpha_stationary)
  string(REPLACE "/" "_" name ${scene})
  add_test(NAME check/all-quantities_${name}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_test.py
                   $<TARGET_FILE:granbath> all-quantities
                   ${CMAKE_CURRENT_SOURCE_DIR}/${scene}.prm)
  set_tests_properties(check/all-quantities_${name} PROPERTIES LABELS check TIMEOUT 300)
endforeach()

# What made a result (provenance_test.py, app/provenance.h): granbath
# --version's form and its commit (the checkout's HEAD), the provenance block
# of every task's summary.json, --check's note on another build's baseline.
foreach(case IN ITEMS version summary note)
  add_test(NAME provenance/${case}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/provenance_test.py
                   $<TARGET_FILE:granbath> ${case} ${PROJECT_VERSION} ${CMAKE_BUILD_TYPE}
                   ${DEAL_II_PACKAGE_VERSION} ${CMAKE_SOURCE_DIR})
  set_tests_properties(provenance/${case} PROPERTIES LABELS provenance TIMEOUT 300)
endforeach()

# Interruption and resume (interrupt_test.py): SIGINT/SIGTERM mid-run gives the
# partial outputs flagged incomplete and exit 128 + signal; --resume ends
# bitwise equal to an uninterrupted run; timer checkpoints survive SIGKILL; a
# plot killed by a signal leaves the run incomplete, not complete without it.
foreach(case_scene_signal IN ITEMS signal:evolve_M100:INT signal:monte_carlo_M100:TERM
                                   signal:compare_M100:INT signal:evolve_M100_estimate:INT
                                   signal:evolve_staged:INT signal:evolve_staged_estimate:INT
                                   signal:stationary_boltzmann:INT
                                   checkpoint:evolve_M100:KILL checkpoint:evolve_staged:KILL
                                   checkpoint:evolve_staged_boltzmann:KILL
                                   checkpoint:monte_carlo_M100:KILL
                                   sweep:sweep_monte_carlo:TERM
                                   plotkill:monte_carlo_M100:KILL
                                   plotkill:sweep_monte_carlo:KILL)
  string(REPLACE ":" ";" parts ${case_scene_signal})
  list(GET parts 0 case)
  list(GET parts 1 scene)
  list(GET parts 2 signal)
  add_test(NAME interrupt/${case}_${scene}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.py
                   $<TARGET_FILE:granbath> ${case}
                   ${CMAKE_CURRENT_SOURCE_DIR}/interrupt/${scene}.prm ${signal})
  set_tests_properties(interrupt/${case}_${scene} PROPERTIES LABELS interrupt TIMEOUT 900)
endforeach()

# Resource guards stop before allocating: seconds, where the run would take
# minutes and swap (docs/stability.md, "Resource guards").
set_tests_properties(scene/bad_memory_fine_mesh scene/bad_memory_budget
                     scene/bad_memory_jump_kernel scene/bad_memory_monte_carlo
                     scene/bad_memory_stage
                     PROPERTIES TIMEOUT 30)

# Past the quick start's time budget (the staged boltzmann checkpoint test
# 190 s, the M = 100 compare 93 s on the idle machine; the M = 100 compare's
# PNG, the M = 2 compare's range plot and the killed M = 100 Monte Carlo plot
# 24 s each on the loaded machine): scripts/test.sh --all and CI run them
# (README).
set_property(TEST interrupt/checkpoint_evolve_staged_boltzmann scene/mc_compare_M100
                  plots/png_compare_M100 plots/compare-range_compare_M2
                  interrupt/plotkill_monte_carlo_M100
             APPEND PROPERTY LABELS slow)
