# The Python package's tests (docs/python.md): pytest under Debian's
# /usr/bin/python3 against the package in build/python and the granbath
# executable it is compared with, one ctest test per test function (label
# python); cmake --install into a fresh prefix (python/install); the docs'
# worked example (labels python and slow: four Monte Carlo runs, about a
# minute).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/test_granbath.py definitions REGEX "^def test_")
foreach(definition ${definitions})
  string(REGEX REPLACE "^def (test_[A-Za-z0-9_]+).*" "\\1" name "${definition}")
  add_test(NAME python/${name}
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
                   GRANBATH=$<TARGET_FILE:granbath>
                   ${GRANBATH_PYTHON3} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_granbath.py::${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python/${name} PROPERTIES LABELS python TIMEOUT 600)
endforeach()
add_test(NAME python/docs_example
         COMMAND ${GRANBATH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs_example_test.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(python/docs_example PROPERTIES LABELS "python;slow" TIMEOUT 1800)
add_test(NAME python/install
         COMMAND ${GRANBATH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/install_test.py
                 ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(python/install PROPERTIES LABELS python TIMEOUT 300)
