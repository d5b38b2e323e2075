# The Python module `natmo` (pybind11): natmo_module.cpp. Optional: without a
# Python 3 that has numpy, or without pybind11, it is skipped with a message
# (scripts/bootstrap.sh installs python3-numpy, pybind11-dev and
# python3-pytest, so CI builds and tests it).
#
# The interpreter: python3-numpy serves Debian's /usr/bin/python3, and the
# first python3 on PATH may be another one (pyenv, a virtual environment)
# without numpy, so /usr/bin/python3 is taken unless Python3_EXECUTABLE
# names one. The module is built for that interpreter only.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "natmo: the Python module is skipped: no Python 3 with its development files (apt-get install python3-dev)")
  return()
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy"
                RESULT_VARIABLE numpy_status OUTPUT_QUIET ERROR_QUIET)
if(NOT numpy_status EQUAL 0)
  message(STATUS "natmo: the Python module is skipped: ${Python3_EXECUTABLE} has no numpy (apt-get install python3-numpy, or -DPython3_EXECUTABLE=an interpreter that has it)")
  return()
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "natmo: the Python module is skipped: no pybind11 (apt-get install pybind11-dev)")
  return()
endif()

# NO_EXTRAS: no link-time optimisation or stripping (a slow link of the
# static libraries for nothing measurable: the calls cross into them anyway).
pybind11_add_module(natmo_python NO_EXTRAS natmo_module.cpp)
set_target_properties(natmo_python PROPERTIES
  OUTPUT_NAME natmo
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_compile_definitions(natmo_python PRIVATE
  NATMO_VERSION="${PROJECT_VERSION}")
target_link_libraries(natmo_python PRIVATE
  natmo::compiler natmo::planning fmt::fmt natmo_warnings)

# Debian's layout: with the prefix /usr it is importable as is; under
# another prefix P, PYTHONPATH=P/lib/python3/dist-packages.
set(NATMO_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where the Python module is installed, relative to the prefix")
install(TARGETS natmo_python LIBRARY DESTINATION ${NATMO_PYTHON_INSTALL_DIR})

# For the tests (tests/python.cmake).
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
                RESULT_VARIABLE pytest_status OUTPUT_QUIET ERROR_QUIET)
set(NATMO_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(NATMO_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
if(pytest_status EQUAL 0)
  set(NATMO_PYTEST_FOUND ON PARENT_SCOPE)
else()
  message(STATUS "natmo: the Python tests are skipped: ${Python3_EXECUTABLE} has no pytest (apt-get install python3-pytest)")
endif()
message(STATUS "natmo: the Python module is built for ${Python3_EXECUTABLE} (${Python3_VERSION})")
