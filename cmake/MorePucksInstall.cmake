# SPDX-License-Identifier: GPL-3.0-or-later
# `cmake --install`: the executables, the shipped configuration, and the controller SDK (headers,
# shared libraries and the MorePucks CMake package) under one GNUInstallDirs prefix.
include(CMakePackageConfigHelpers)
include(${CMAKE_CURRENT_LIST_DIR}/MorePucksController.cmake)

# The source tree's plugins link the same target name as out-of-tree ones.
add_library(MorePucks::control ALIAS morepucks_control)

file(STRINGS ${PROJECT_SOURCE_DIR}/include/morepucks/control/plugin.hpp abi_line
     REGEX "^#define MOREPUCKS_CONTROLLER_ABI_VERSION [0-9]+")
string(REGEX REPLACE ".* ([0-9]+)$" "\\1" MOREPUCKS_CONTROLLER_ABI_VERSION "${abi_line}")

install(TARGETS morepucks_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET morepucks_gui)
  install(TARGETS morepucks_gui RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS morepucks_model morepucks_control EXPORT MorePucksTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/morepucks/control ${PROJECT_SOURCE_DIR}/include/morepucks/model
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/morepucks)
# Read at run time: the GUI's demo experiment and its arena/vision files; the example plugin project.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config DESTINATION ${CMAKE_INSTALL_DATADIR}/morepucks)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/templates/plugin DESTINATION ${CMAKE_INSTALL_DATADIR}/morepucks/examples)

set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/MorePucks)
install(EXPORT MorePucksTargets NAMESPACE MorePucks:: DESTINATION ${config_dir})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/MorePucksConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/MorePucksConfig.cmake INSTALL_DESTINATION ${config_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/MorePucksConfigVersion.cmake COMPATIBILITY ExactVersion)
install(FILES ${PROJECT_BINARY_DIR}/MorePucksConfig.cmake ${PROJECT_BINARY_DIR}/MorePucksConfigVersion.cmake
              ${CMAKE_CURRENT_LIST_DIR}/MorePucksController.cmake DESTINATION ${config_dir})
