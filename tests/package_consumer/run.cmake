# ctest's package_consumer test (cmake -P): installs this build's volsample_dev
# component into a scratch prefix, then configures, builds and runs the
# consumer project against it with find_package(volsample CONFIG REQUIRED).
# Inputs: VOLSAMPLE_BINARY_DIR, CONSUMER_SOURCE_DIR, WORK_DIR,
# CMAKE_CXX_COMPILER and CXX_COMPILER_LAUNCHER (may be empty).
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "package_consumer: failed (${rc}): ${cmd}")
  endif()
endfunction()

run(${CMAKE_COMMAND} --install ${VOLSAMPLE_BINARY_DIR} --prefix ${prefix}
    --component volsample_dev)
# Only the public headers, the library and the package files are installed.
foreach(f include/volsample/core/volume.h lib/cmake/volsample/volsampleConfig.cmake
          lib/libvolsample_vdb.so lib/libvolsample_assimp.so)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "package_consumer: ${prefix}/${f} was not installed")
  endif()
endforeach()
file(GLOB_RECURSE stray ${prefix}/*.cpp)
if(stray)
  message(FATAL_ERROR "package_consumer: sources were installed: ${stray}")
endif()

set(launcher)
if(CXX_COMPILER_LAUNCHER)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CXX_COMPILER_LAUNCHER})
endif()
run(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} ${launcher})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
execute_process(COMMAND ${WORK_DIR}/build/consumer WORKING_DIRECTORY ${WORK_DIR}/build
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "package_consumer: the consumer failed (${rc})")
endif()
