# The rules docs/architecture.md states about the code (check_rules.py): the
# layers' includes, no test of an effect's name outside the effects, the
# function length, no history in comments, the clang-format layout, the
# dimension-generic FE code.
foreach(rule IN ITEMS layers model-names functions comments format dimensions)
  add_test(NAME rules/${rule}
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_rules.py
                   ${CMAKE_SOURCE_DIR} ${rule})
  set_tests_properties(rules/${rule} PROPERTIES LABELS rules TIMEOUT 60)
endforeach()
