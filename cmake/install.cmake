# The C++ package: `cmake --install build --prefix P` puts the public headers,
# libvolsample.a, the CLI and a CMake package config under P, so that another
# project does
#   find_package(volsample CONFIG REQUIRED)     # with CMAKE_PREFIX_PATH=P
#   target_link_libraries(app PRIVATE volsample::volsample)
# The library is static, so its private dependencies (zlib, libpng,
# niftiio/znz, Boost headers) are link dependencies of consumers too (OpenVDB
# and assimp are not: they are loaded with libvolsample_vdb.so and
# libvolsample_assimp.so, installed beside the library):
# volsampleConfig.cmake finds them again (find_dependency). Components:
# volsample_dev (library, headers, config) and volsample_cli (bin/volsample).
include(CMakePackageConfigHelpers)

set(VOLSAMPLE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/volsample)

# find_dependency() lines for the config: one per package whose imported
# targets libvolsample links (namespace -> package name).
set(VOLSAMPLE_KNOWN_PACKAGES glm fmt TBB nlohmann_json ZLIB PNG assimp Boost Imath)
set(VOLSAMPLE_PACKAGE_VERSION_nlohmann_json " 3")
set(VOLSAMPLE_PACKAGE_VERSION_Boost " 1.74")
set(VOLSAMPLE_CONFIG_DEPENDENCIES "")
get_target_property(volsample_links volsample LINK_LIBRARIES)
set(volsample_packages "")
foreach(lib ${volsample_links})
  if(lib MATCHES "^([A-Za-z0-9_]+)::")
    set(pkg ${CMAKE_MATCH_1})
    if(pkg IN_LIST VOLSAMPLE_KNOWN_PACKAGES)
      list(APPEND volsample_packages ${pkg})
    else()
      message(WARNING "cmake/install.cmake: libvolsample links ${lib}; add its package to "
                      "VOLSAMPLE_KNOWN_PACKAGES so installed consumers find it")
    endif()
  endif()
endforeach()
list(REMOVE_DUPLICATES volsample_packages)
foreach(pkg ${volsample_packages})
  string(APPEND VOLSAMPLE_CONFIG_DEPENDENCIES
         "find_dependency(${pkg}${VOLSAMPLE_PACKAGE_VERSION_${pkg}})\n")
endforeach()

# The NIfTI helper target carries niftiio/znz into the export (absolute paths,
# as find_library found them).
install(TARGETS volsample volsample_niftiio EXPORT volsampleTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT volsample_dev)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/volsample
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT volsample_dev)
install(EXPORT volsampleTargets NAMESPACE volsample:: DESTINATION ${VOLSAMPLE_CMAKE_DIR}
        COMPONENT volsample_dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/volsampleConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/volsampleConfig.cmake
                              INSTALL_DESTINATION ${VOLSAMPLE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/volsampleConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/volsampleConfig.cmake
              ${PROJECT_BINARY_DIR}/volsampleConfigVersion.cmake
        DESTINATION ${VOLSAMPLE_CMAKE_DIR} COMPONENT volsample_dev)
install(TARGETS volsample_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT volsample_cli)
# The modules (core/plugin_module.h: OpenVDB for .vdb files, assimp for mesh
# files other than OFF), which both the CLI and the library load on first use:
# in the library folder, found from bin/ by the CLI and through the RUNPATH
# the package gives its consumers (CMakeLists.txt).
foreach(component volsample_dev volsample_cli)
  install(TARGETS ${VOLSAMPLE_MODULES} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          COMPONENT ${component})
endforeach()

# The package test: install into a scratch prefix, then configure, build and
# run the consumer project in tests/package_consumer/ against it.
if(VOLSAMPLE_BUILD_TESTS AND NOT VOLSAMPLE_INSTRUMENTED)
  add_test(NAME package_consumer
           COMMAND ${CMAKE_COMMAND}
                   -DVOLSAMPLE_BINARY_DIR=${PROJECT_BINARY_DIR}
                   -DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/package_consumer
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/package_consumer
                   -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                   -P ${PROJECT_SOURCE_DIR}/tests/package_consumer/run.cmake)
  set_tests_properties(package_consumer PROPERTIES TIMEOUT 300)
endif()
