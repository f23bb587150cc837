# The Python package granbath (docs/python.md): the extension granbath._core,
# built with pybind11 for Debian's /usr/bin/python3 on the app layer, and the
# package's pure-Python part. Both land in build/python/granbath, so that
#   PYTHONPATH=build/python /usr/bin/python3 -c "import granbath"
# works from the build tree; cmake --install puts them into
# ${GRANBATH_PYTHON_INSTALL_DIR} (Debian's dist-packages by default).
find_program(GRANBATH_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT GRANBATH_PYTHON3)
  find_program(GRANBATH_PYTHON3 NAMES python3 REQUIRED)
endif()
# pybind11 2.10 finds Python through PYTHON_EXECUTABLE: Debian's, whose
# numpy the package needs (another python3 may come first on PATH).
set(PYTHON_EXECUTABLE ${GRANBATH_PYTHON3} CACHE FILEPATH "The Python the module is built for")
find_package(pybind11 CONFIG REQUIRED)
set(GRANBATH_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python package granbath (relative to the prefix)")

set(package_dir ${CMAKE_BINARY_DIR}/python/granbath)
# The commit granbath was built from (app/CMakeLists.txt writes it).
set_source_files_properties(${CMAKE_BINARY_DIR}/app/build_commit.cc PROPERTIES GENERATED TRUE)
# NO_EXTRAS: no link-time optimisation (the core is in granbath_app, built
# without it; LTO would only lengthen the link).
pybind11_add_module(granbath_python NO_EXTRAS granbath_module.cc
                    ${CMAKE_BINARY_DIR}/app/build_commit.cc)
add_dependencies(granbath_python granbath_build_commit)
set_target_properties(granbath_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(granbath_python PRIVATE granbath_app granbath_warnings)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/granbath/__init__.py
               ${package_dir}/__init__.py COPYONLY)

install(TARGETS granbath_python LIBRARY DESTINATION ${GRANBATH_PYTHON_INSTALL_DIR}/granbath)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/granbath/__init__.py
        DESTINATION ${GRANBATH_PYTHON_INSTALL_DIR}/granbath)
