# SPDX-License-Identifier: GPL-3.0-or-later
# morepucks_add_controller(<name> <sources>...): builds a controller plugin, a MODULE library
# <name>.so that `--plugins` loads. Installed with the SDK (find_package(MorePucks)); the source tree
# uses the same function for its test plugins.
function(morepucks_add_controller name)
  if(NOT ARGN)
    message(FATAL_ERROR "morepucks_add_controller(${name}): give the controller's source files")
  endif()
  add_library(${name} MODULE ${ARGN})
  # Linking the shared control library (not a copy of it) is what makes the plugin's controllers
  # use the host's registry, parameter code and exception types.
  target_link_libraries(${name} PRIVATE MorePucks::control)
  target_compile_features(${name} PRIVATE cxx_std_17)
  # Plugins list their controllers in MOREPUCKS_CONTROLLER_PLUGIN(...); static self-registration
  # would bypass the loader's checks, so registry.hpp refuses it in a plugin build.
  target_compile_definitions(${name} PRIVATE MOREPUCKS_BUILDING_PLUGIN=1)
  set_target_properties(${name} PROPERTIES PREFIX "" SUFFIX ".so" CXX_EXTENSIONS OFF)
endfunction()
