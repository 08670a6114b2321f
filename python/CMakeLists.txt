# The Python package (docs/PYTHON.md): the extension module volsample._core
# (pybind11 over libvolsample) beside the pure-Python files of python/volsample/,
# all in ${CMAKE_BINARY_DIR}/python/volsample, so PYTHONPATH=build/python works.
#
# Debian's Python by default: the python3 on PATH may be another build without
# numpy (pyenv). Pass -DPython3_EXECUTABLE=... to choose (setup.py passes the
# interpreter pip runs in).
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 for the volsample module")
endif()
if(Python3_EXECUTABLE AND NOT PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE})
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "volsample: Python module not built (needs python3-dev and pybind11-dev)")
  return()
endif()
message(STATUS "volsample: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

set(VOLSAMPLE_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/volsample)
file(GLOB VOLSAMPLE_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO (a slow serial link) and no stripping.
pybind11_add_module(volsample_python MODULE NO_EXTRAS ${VOLSAMPLE_PYTHON_SOURCES})
target_compile_options(volsample_python PRIVATE ${VOLSAMPLE_WARNINGS})
target_link_libraries(volsample_python PRIVATE volsample)
# The modules (core/plugin_module.h: OpenVDB, assimp) are found next to _core:
# copies beside it, refreshed on every build (a module can change without _core).
add_custom_target(volsample_python_modules
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VOLSAMPLE_PYTHON_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:volsample_vdb>
          $<TARGET_FILE:volsample_assimp> ${VOLSAMPLE_PYTHON_DIR}/
  VERBATIM)
add_dependencies(volsample_python_modules ${VOLSAMPLE_MODULES})
add_dependencies(volsample_python volsample_python_modules)
set_target_properties(volsample_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${VOLSAMPLE_PYTHON_DIR}
  LIBRARY_OUTPUT_DIRECTORY_RELEASE ${VOLSAMPLE_PYTHON_DIR}
  LIBRARY_OUTPUT_DIRECTORY_RELWITHDEBINFO ${VOLSAMPLE_PYTHON_DIR}
  LIBRARY_OUTPUT_DIRECTORY_DEBUG ${VOLSAMPLE_PYTHON_DIR})

# The pure-Python part, copied next to the module (re-copied when it changes).
file(GLOB VOLSAMPLE_PYTHON_FILES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/volsample/*.py ${CMAKE_CURRENT_SOURCE_DIR}/volsample/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/volsample/py.typed)
foreach(f ${VOLSAMPLE_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${VOLSAMPLE_PYTHON_DIR}/${name} COPYONLY)
endforeach()

# The pytest suite (tests/python), run by ctest: the module from this build,
# the CLI of this build for the byte-equality tests.
if(VOLSAMPLE_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest"
                  RESULT_VARIABLE VOLSAMPLE_PYTEST_MISSING OUTPUT_QUIET ERROR_QUIET)
  if(VOLSAMPLE_PYTEST_MISSING)
    message(WARNING "volsample: python_tests not added: ${Python3_EXECUTABLE} lacks numpy or "
                    "pytest (scripts/setup-debian.sh installs python3-numpy python3-pytest)")
  else()
    add_test(NAME python_tests
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${PROJECT_SOURCE_DIR}/tests/python
             WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(python_tests PROPERTIES
      TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;VOLSAMPLE_CLI=$<TARGET_FILE:volsample_cli>")
  endif()
endif()
