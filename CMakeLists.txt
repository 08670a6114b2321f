cmake_minimum_required(VERSION 3.20)
project(volsample VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code, so the static library links into the Python module.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# ccache when present: the sanitizer, fuzz and Python builds share most objects.
find_program(VOLSAMPLE_CCACHE ccache)
if(VOLSAMPLE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${VOLSAMPLE_CCACHE})
endif()

option(VOLSAMPLE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VOLSAMPLE_TSAN "Build with ThreadSanitizer (docs/RELIABILITY.md)" OFF)
option(VOLSAMPLE_FUZZ "Build the libFuzzer targets in fuzz/ (clang; docs/RELIABILITY.md)" OFF)
option(VOLSAMPLE_BUILD_TESTS "Build the test suite" ON)
option(VOLSAMPLE_BUILD_BENCH "Build the benchmarks" ON)
option(VOLSAMPLE_BUILD_PYTHON "Build the Python module when pybind11 and Python 3 are found (python/)" ON)

find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
# Debian's NIFTIConfig.cmake points at the wrong library folder, so find
# niftilib (NIfTI-1 reader, with znzlib for .nii.gz) directly.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIBRARY niftiio REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
add_library(volsample_niftiio INTERFACE)
target_include_directories(volsample_niftiio INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(volsample_niftiio INTERFACE ${NIFTI_IO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB m)
find_package(Boost 1.74 REQUIRED)
# Mesh files (OBJ, STL, PLY, glTF, ...): Debian's libassimp-dev, in
# libvolsample_assimp.so below.
find_package(assimp REQUIRED)
# .vdb volumes (io/vdb.h; OpenVDB's headers only in src/io/vdb_module/, built as
# libvolsample_vdb.so below): Debian's libopenvdb-dev, found directly because
# Debian's FindOpenVDB.cmake insists on Boost.Iostreams' CMake files, which
# nothing here needs.
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(OPENVDB_LIBRARY openvdb REQUIRED)
# blosc: src/io/zarr.cpp compresses and decompresses Zarr chunks with it, and
# src/io/vdb_module/vdb_precheck.cpp validates each compressed chunk's header before OpenVDB reads it.
find_library(BLOSC_LIBRARY blosc REQUIRED)
# ISA-L's igzip: src/io/gzip_writer.cpp deflates gzip outputs with it (many
# times zlib's speed on voxel data; docs/FORMATS.md, "Compression").
find_path(ISAL_INCLUDE_DIR isa-l/igzip_lib.h REQUIRED)
find_library(ISAL_LIBRARY isal REQUIRED)
find_package(Imath REQUIRED)  # OpenVDB's headers use Imath's half (a link dependency)

set(VOLSAMPLE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)
if(VOLSAMPLE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VOLSAMPLE_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(VOLSAMPLE_FUZZ)
  # Coverage instrumentation for everything; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# The library: one concept per file under src/ (see docs/ARCHITECTURE.md).
file(GLOB_RECURSE VOLSAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# src/io/vdb_module/ is the OpenVDB module (below), not part of the library.
list(FILTER VOLSAMPLE_SOURCES EXCLUDE REGEX "/src/io/vdb_module/")
list(FILTER VOLSAMPLE_SOURCES EXCLUDE REGEX "/src/mesh/assimp_module/")
add_library(volsample STATIC ${VOLSAMPLE_SOURCES})
target_include_directories(volsample PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The fingerprint of the code that computes Eq. 1 tables, part of every key of
# the on-disk table cache (src/filters/table_cache.h): a change to any of these
# files, to Boost (its quadrature) or the compiler makes old cache files misses.
file(GLOB VOLSAMPLE_TABLE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/filters/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/filters/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/volsample/filters/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/src/shapes/shape.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/shapes/intervals.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/include/volsample/shapes/shape.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/volsample/shapes/intervals.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/volsample/core/math.h)
set(VOLSAMPLE_TABLE_FINGERPRINT_H ${CMAKE_CURRENT_BINARY_DIR}/generated/volsample_table_fingerprint.h)
add_custom_command(
  OUTPUT ${VOLSAMPLE_TABLE_FINGERPRINT_H}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${VOLSAMPLE_TABLE_SOURCES}" -DOUTPUT=${VOLSAMPLE_TABLE_FINGERPRINT_H}
          "-DEXTRA=boost ${Boost_VERSION};${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION};${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/table_fingerprint.cmake
  DEPENDS ${VOLSAMPLE_TABLE_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/table_fingerprint.cmake
  COMMENT "Fingerprint of the Eq. 1 table sources" VERBATIM)
target_sources(volsample PRIVATE ${VOLSAMPLE_TABLE_FINGERPRINT_H})
target_include_directories(volsample PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_options(volsample PRIVATE ${VOLSAMPLE_WARNINGS})
# Nothing here reads errno after a math call; without this, every std::sqrt in
# the voxelizer's kernels is a test and a branch to the library (for errno on
# negative input), and loops with one cannot be vectorized. Results are the
# same bit for bit: the instruction is the correctly rounded square root.
target_compile_options(volsample PRIVATE -fno-math-errno)
target_compile_definitions(volsample PUBLIC GLM_FORCE_XYZW_ONLY)
target_link_libraries(volsample PUBLIC glm::glm fmt::fmt TBB::tbb nlohmann_json::nlohmann_json
                                PRIVATE Boost::headers ZLIB::ZLIB PNG::PNG volsample_niftiio
                                        ${BLOSC_LIBRARY} ${ISAL_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(volsample PRIVATE ${ISAL_INCLUDE_DIR})

# OpenVDB (and Boost, Imath, ... behind it) cost every process 50-60 ms of
# dynamic loading, so it lives in a module that src/io/vdb.cpp dlopens for the
# first .vdb (src/io/vdb_module_api.h): next to the program or Python module
# holding libvolsample, or in the install's library folder. The module links
# its own copy of the library objects it uses and exports one symbol
# (exports.map says why): the Python module is loaded RTLD_LOCAL, so the
# module could not bind to symbols of the library's copy.
file(GLOB VOLSAMPLE_VDB_MODULE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/io/vdb_module/*.cpp)
add_library(volsample_vdb MODULE ${VOLSAMPLE_VDB_MODULE_SOURCES})
target_compile_options(volsample_vdb PRIVATE ${VOLSAMPLE_WARNINGS} -fno-math-errno)
target_include_directories(volsample_vdb PRIVATE ${OPENVDB_INCLUDE_DIR})
target_link_libraries(volsample_vdb PRIVATE volsample Boost::headers ${OPENVDB_LIBRARY}
                                            ${BLOSC_LIBRARY} Imath::Imath)
set(VOLSAMPLE_VDB_EXPORTS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/vdb_module/exports.map)
target_link_options(volsample_vdb PRIVATE LINKER:--version-script=${VOLSAMPLE_VDB_EXPORTS})
set_target_properties(volsample_vdb PROPERTIES CXX_VISIBILITY_PRESET hidden
                                               VISIBILITY_INLINES_HIDDEN ON
                                               LINK_DEPENDS ${VOLSAMPLE_VDB_EXPORTS})

# assimp (and draco behind it: about 45,000 relocations, 7-8 ms of every
# process's start) likewise: libvolsample_assimp.so, opened by
# src/mesh/mesh_io.cpp for the first mesh file that is not OFF
# (src/mesh/assimp_module_api.h). It links nothing of libvolsample.
file(GLOB VOLSAMPLE_ASSIMP_MODULE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh/assimp_module/*.cpp)
add_library(volsample_assimp MODULE ${VOLSAMPLE_ASSIMP_MODULE_SOURCES})
target_compile_options(volsample_assimp PRIVATE ${VOLSAMPLE_WARNINGS})
target_include_directories(volsample_assimp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(volsample_assimp PRIVATE GLM_FORCE_XYZW_ONLY)
target_link_libraries(volsample_assimp PRIVATE glm::glm fmt::fmt assimp::assimp)
set(VOLSAMPLE_ASSIMP_EXPORTS ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh/assimp_module/exports.map)
target_link_options(volsample_assimp PRIVATE LINKER:--version-script=${VOLSAMPLE_ASSIMP_EXPORTS})
set_target_properties(volsample_assimp PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                  VISIBILITY_INLINES_HIDDEN ON
                                                  LINK_DEPENDS ${VOLSAMPLE_ASSIMP_EXPORTS})
# The modules, wherever a target of the library is built, are next to it.
set(VOLSAMPLE_MODULES volsample_vdb volsample_assimp)

# Where an installed program finds the modules: bin/ -> lib/ (or lib64/, ...).
file(RELATIVE_PATH VOLSAMPLE_BINDIR_TO_LIBDIR ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_LIBDIR})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/core/plugin_module.cpp PROPERTIES
  COMPILE_DEFINITIONS "VOLSAMPLE_BINDIR_TO_LIBDIR=\"${VOLSAMPLE_BINDIR_TO_LIBDIR}\"")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/io/vdb.cpp PROPERTIES
  COMPILE_DEFINITIONS "VOLSAMPLE_VDB_MODULE_FILE=\"$<TARGET_FILE_NAME:volsample_vdb>\"")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/mesh/mesh_io.cpp PROPERTIES
  COMPILE_DEFINITIONS "VOLSAMPLE_ASSIMP_MODULE_FILE=\"$<TARGET_FILE_NAME:volsample_assimp>\"")
# A consumer of the installed package: its program finds the module through
# its RUNPATH (the package's library folder).
target_link_options(volsample INTERFACE
                    "$<INSTALL_INTERFACE:LINKER:-rpath,$<INSTALL_PREFIX>/${CMAKE_INSTALL_LIBDIR}>")

# The command-line tool on top of the library.
file(GLOB VOLSAMPLE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(volsample_cli ${VOLSAMPLE_CLI_SOURCES})
set_target_properties(volsample_cli PROPERTIES OUTPUT_NAME volsample)
target_compile_options(volsample_cli PRIVATE ${VOLSAMPLE_WARNINGS})
target_link_libraries(volsample_cli PRIVATE volsample CLI11::CLI11)
# jemalloc (Debian libjemalloc-dev), linked statically into the CLI only (the
# library and the Python module keep their host's allocator): with its
# transparent huge pages a mesh command's tens of MiB of temporaries (half-
# edges, feature tables, bins) fault in 2 MiB at a time instead of 4 KiB:
# 5,900 -> 1,650 page faults and 0.18 -> 0.15 s for bunny00 at --res 64
# (docs/BENCHMARKS.md, "Whole commands"). The sanitizers bring their own
# allocator, so their builds keep glibc's.
if(NOT (VOLSAMPLE_SANITIZE OR VOLSAMPLE_TSAN OR VOLSAMPLE_FUZZ))
  find_library(JEMALLOC_STATIC_LIBRARY libjemalloc_pic.a REQUIRED)
  find_package(Threads REQUIRED)
  target_link_libraries(volsample_cli PRIVATE ${JEMALLOC_STATIC_LIBRARY} Threads::Threads
                                              ${CMAKE_DL_LIBS} m)
  target_compile_definitions(volsample_cli PRIVATE VOLSAMPLE_JEMALLOC)
endif()
add_dependencies(volsample_cli ${VOLSAMPLE_MODULES})

if(VOLSAMPLE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB VOLSAMPLE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cpp)
  add_executable(volsample_tests ${VOLSAMPLE_TEST_SOURCES})
  target_compile_options(volsample_tests PRIVATE ${VOLSAMPLE_WARNINGS})
  target_link_libraries(volsample_tests PRIVATE volsample GTest::gtest GTest::gtest_main ZLIB::ZLIB
                                                ${OPENVDB_LIBRARY} Imath::Imath)
  # tests/vdb_precheck_test.cpp writes files with OpenVDB itself.
  target_include_directories(volsample_tests PRIVATE ${OPENVDB_INCLUDE_DIR})
  target_compile_definitions(volsample_tests PRIVATE
    VOLSAMPLE_CLI="$<TARGET_FILE:volsample_cli>"
    VOLSAMPLE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(volsample_tests volsample_cli ${VOLSAMPLE_MODULES})
  include(GoogleTest)
  gtest_discover_tests(volsample_tests DISCOVERY_TIMEOUT 60)
  # The folder layering of docs/ARCHITECTURE.md, and no reference outside the repository
  # (scripts/check-layering.py). find_program, not find_package(Python3): python/ picks its own.
  find_program(VOLSAMPLE_PYTHON3 NAMES python3)
  if(VOLSAMPLE_PYTHON3)
    add_test(NAME Layering.Check
             COMMAND ${VOLSAMPLE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-layering.py
                     --root ${CMAKE_CURRENT_SOURCE_DIR} --self-test --quiet)
  else()
    message(WARNING "volsample: Layering.Check not added: no python3")
  endif()
endif()

# The Python module (python/, docs/PYTHON.md) and the C++ package that
# `cmake --install` puts in place for find_package(volsample) (cmake/install.cmake).
# Sanitizer builds leave out the module and the package test: an instrumented
# module cannot load into Debian's uninstrumented python3, nor an instrumented
# static library link into an uninstrumented consumer.
set(VOLSAMPLE_INSTRUMENTED OFF)
if(VOLSAMPLE_SANITIZE OR VOLSAMPLE_TSAN OR VOLSAMPLE_FUZZ)
  set(VOLSAMPLE_INSTRUMENTED ON)
endif()
if(VOLSAMPLE_BUILD_PYTHON AND NOT VOLSAMPLE_INSTRUMENTED)
  add_subdirectory(python)
endif()
include(cmake/install.cmake)

if(VOLSAMPLE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB VOLSAMPLE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  if(VOLSAMPLE_BENCH_SOURCES)
    add_executable(volsample_bench ${VOLSAMPLE_BENCH_SOURCES})
    target_compile_options(volsample_bench PRIVATE ${VOLSAMPLE_WARNINGS})
    target_link_libraries(volsample_bench PRIVATE volsample benchmark::benchmark benchmark::benchmark_main)
    add_dependencies(volsample_bench ${VOLSAMPLE_MODULES})
    # The example scenes, wherever the bench runs from (__FILE__ may be relative under ccache).
    target_compile_definitions(volsample_bench PRIVATE VOLSAMPLE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  # The exact cell fractions of a mesh for bench/cell_vs_mesh2voxel.py (by name, not in "all").
  add_executable(volsample_cell_fractions EXCLUDE_FROM_ALL bench/cell_tool/cell_fractions.cpp)
  target_compile_options(volsample_cell_fractions PRIVATE ${VOLSAMPLE_WARNINGS})
  target_link_libraries(volsample_cell_fractions PRIVATE volsample TBB::tbb fmt::fmt)
  # The OpenVDB peer of the mesh benchmark (bench/mesh_vs_openvdb.sh); OpenVDB
  # itself is found above (the library writes .vdb).
  if(OPENVDB_INCLUDE_DIR AND OPENVDB_LIBRARY)
    # Not part of "all": bench/mesh_vs_openvdb.sh builds it by name.
    add_executable(volsample_openvdb_peer EXCLUDE_FROM_ALL bench/openvdb_peer/mesh_to_level_set.cpp)
    target_include_directories(volsample_openvdb_peer PRIVATE ${OPENVDB_INCLUDE_DIR})
    target_link_libraries(volsample_openvdb_peer PRIVATE volsample ${OPENVDB_LIBRARY} TBB::tbb)
  endif()
endif()

# libFuzzer targets, one per parser (docs/RELIABILITY.md, scripts/fuzz.sh).
if(VOLSAMPLE_FUZZ)
  file(GLOB VOLSAMPLE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cpp)
  foreach(src ${VOLSAMPLE_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${VOLSAMPLE_WARNINGS})
    target_link_libraries(${name} PRIVATE volsample)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(${name} ${VOLSAMPLE_MODULES})
  endforeach()
endif()
