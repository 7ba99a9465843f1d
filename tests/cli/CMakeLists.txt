# SPDX-License-Identifier: GPL-3.0-or-later
morepucks_add_test(test_cli SOURCES test_cli_simulate.cpp test_cli_plugins.cpp test_cli_edit.cpp test_cli_exit_codes.cpp LABELS cli)
add_dependencies(test_cli morepucks_cli morepucks_test_plugins)
target_compile_definitions(test_cli PRIVATE MOREPUCKS_TEST_PLUGIN_DIR="${MOREPUCKS_TEST_PLUGIN_DIR}")

# The installed SDK and the out-of-tree example plugin (about half a minute: an install, a CMake
# configure and one compile). Normal builds only: the sanitizer builds cover plugin loading with the
# in-tree plugins of tests/control, and their installed SDK is not one researchers use.
if(NOT MOREPUCKS_ENABLE_ASAN AND NOT MOREPUCKS_ENABLE_TSAN)
  morepucks_add_test(test_sdk SOURCES test_sdk.cpp LABELS cli)
  add_dependencies(test_sdk morepucks_cli)
  if(TARGET morepucks_gui)
    add_dependencies(test_sdk morepucks_gui)
    target_compile_definitions(test_sdk PRIVATE MOREPUCKS_HAVE_GUI=1)
  endif()
  target_compile_definitions(test_sdk PRIVATE MOREPUCKS_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
                             MOREPUCKS_CXX_LAUNCHER="${CMAKE_CXX_COMPILER_LAUNCHER}")
endif()
