# The Python package `accelid` (pybind11 + numpy), built into <build>/python/accelid so that
# PYTHONPATH=<build>/python imports it straight from the build tree.
#
# The contract is Debian's Python 3 (/usr/bin/python3 with python3-numpy, -pytest, -matplotlib), not whatever
# `python3` is first on PATH (e.g. a pyenv interpreter without numpy): give -DPython_EXECUTABLE=... to use
# another one. pybind11's FindPython mode finds the interpreter and the headers of that same Python.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the accelid bindings are built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(FATAL_ERROR "ACCELID_PYTHON is ON but Python 3 with its headers was not found "
    "(Python_EXECUTABLE = '${Python_EXECUTABLE}'): run `bash scripts/install-deps` (python3-dev) or configure "
    "with -DACCELID_PYTHON=OFF")
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "ACCELID_PYTHON is ON but pybind11 was not found: run `bash scripts/install-deps` "
    "(pybind11-dev) or configure with -DACCELID_PYTHON=OFF")
endif()

# numpy is needed to import the module; pytest and matplotlib to run its tests and the example.
set(accelid_python_imports numpy)
if(ACCELID_BUILD_TESTS)
  list(APPEND accelid_python_imports pytest matplotlib)
endif()
foreach(import IN LISTS accelid_python_imports)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import ${import}" RESULT_VARIABLE missing OUTPUT_QUIET ERROR_QUIET)
  if(missing)
    message(FATAL_ERROR "ACCELID_PYTHON is ON but ${Python_EXECUTABLE} cannot import ${import}: run "
      "`bash scripts/install-deps` (python3-numpy python3-pytest python3-matplotlib) or configure with "
      "-DACCELID_PYTHON=OFF")
  endif()
endforeach()

set(ACCELID_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/accelid)
set(ACCELID_PYTHON_SOURCES
  acceleration.cpp
  coefficients.cpp
  estimators.cpp
  evaluate.cpp
  gravity.cpp
  model_simulate.cpp
  module.cpp
  pipeline.cpp
  training_and_io.cpp)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR}/src "*.cpp" ${ACCELID_PYTHON_SOURCES})
list(TRANSFORM ACCELID_PYTHON_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/)
# NO_EXTRAS: no link-time optimisation (the library it links is not built for LTO, and GCC 12's LTO pass
# reports false -Wstringop-overflow warnings inside libstdc++) and no stripping (keeps symbols for debugging).
pybind11_add_module(accelid_python MODULE NO_EXTRAS ${ACCELID_PYTHON_SOURCES})
set_target_properties(accelid_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${ACCELID_PYTHON_PACKAGE_DIR}
  CXX_EXTENSIONS OFF)
target_link_libraries(accelid_python PRIVATE accelid::accelid)
accelid_set_warnings(accelid_python)

# The pure-Python part of the package is copied next to the extension at build time (so an edit shows up
# after `cmake --build`, without re-configuring).
set(ACCELID_PYTHON_FILES
  __init__.py
  plot.py)
accelid_check_listed(${CMAKE_CURRENT_SOURCE_DIR}/accelid "*.py" ${ACCELID_PYTHON_FILES})
list(TRANSFORM ACCELID_PYTHON_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/accelid/)
set(accelid_python_copies)
foreach(file IN LISTS ACCELID_PYTHON_FILES)
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${ACCELID_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${ACCELID_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${file} COMMENT "Copying accelid/${name}")
  list(APPEND accelid_python_copies ${ACCELID_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(accelid_python_files ALL DEPENDS ${accelid_python_copies})
add_dependencies(accelid_python accelid_python_files)

if(ACCELID_BUILD_TESTS)
  set(accelid_python_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "MPLBACKEND=Agg" "PYTHONDONTWRITEBYTECODE=1")
  if(TARGET accelid_cli)
    list(APPEND accelid_python_env "ACCELID_CLI=$<TARGET_FILE:accelid_cli>")
  endif()
  # -p no:cacheprovider: no .pytest_cache in the source tree.
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "${accelid_python_env}" TIMEOUT 300)
  # The example end to end (run_example.cmake): it must write a non-empty figure.
  add_test(NAME python.example
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${Python_EXECUTABLE} -DSCRIPT=${PROJECT_SOURCE_DIR}/examples/hard_scenario.py
      -DFIGURE=${CMAKE_CURRENT_BINARY_DIR}/example/hard_scenario.png -P ${CMAKE_CURRENT_SOURCE_DIR}/run_example.cmake)
  set_tests_properties(python.example PROPERTIES ENVIRONMENT "${accelid_python_env}" TIMEOUT 300)
  # `pip install .` into a temporary venv and `import accelid` from outside the trees (pyproject.toml,
  # setup.py). It reuses this build directory (nothing is compiled again), so it runs only where the extension
  # is a plain build: a sanitizer build's module cannot be imported by an unsanitized python.
  string(TOUPPER "${CMAKE_BUILD_TYPE}" accelid_build_type)
  if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize" AND NOT CMAKE_CXX_FLAGS_${accelid_build_type} MATCHES "sanitize")
    add_test(NAME python.venv_install
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/venv_install_test.sh ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}
        ${PROJECT_BINARY_DIR})
    set_tests_properties(python.venv_install PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
  endif()
endif()
