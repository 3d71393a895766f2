# The safeform Python package (docs/python.md): the _safeform extension built with pybind11 and
# the package's Python files, laid out under ${CMAKE_CURRENT_BINARY_DIR} as an importable
# `safeform` package (PYTHONPATH=build/release/python), and its pytest suite in ctest.
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(_safeform MODULE src/safeform_module.cpp)
target_link_libraries(_safeform PRIVATE safeform::safeform safeform_warnings)
set_target_properties(_safeform PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/safeform")

set(SAFEFORM_PYTHON_FILES __init__.py geometry.py plot.py qp.py replay.py robotarium.py run_folder.py
                          _safeform.pyi py.typed)
foreach(file IN LISTS SAFEFORM_PYTHON_FILES)
  configure_file(safeform/${file} "${CMAKE_CURRENT_BINARY_DIR}/safeform/${file}" COPYONLY)
endforeach()

if(SAFEFORM_BUILD_TESTS)
  add_test(NAME python.pytest
    COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests"
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
  set_tests_properties(python.pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};SAFEFORM_CLI=$<TARGET_FILE:safeform_cli>"
    LABELS python)
endif()
