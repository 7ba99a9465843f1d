morepucks_add_test(test_control SOURCES test_parameters.cpp test_param_fields.cpp test_feedback_linearization.cpp test_graph.cpp test_control_step.cpp test_safety_filter.cpp LIBS morepucks::sim LABELS control)

# Controller plugins for the loader's tests, built the way researchers build theirs. plugins/good/
# holds the ones that load; plugins/refused/ one for each refusal.
set(MOREPUCKS_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins)
foreach(plugin good_plugin nonconforming_plugin bad_abi_plugin clash_plugin throwing_plugin no_entry_plugin)
  morepucks_add_controller(${plugin} plugins/${plugin}.cpp)
  target_link_libraries(${plugin} PRIVATE morepucks::settings)
  set(folder refused)
  if(plugin STREQUAL "good_plugin" OR plugin STREQUAL "nonconforming_plugin")
    set(folder good)
  endif()
  set_target_properties(${plugin} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MOREPUCKS_TEST_PLUGIN_DIR}/${folder})
  list(APPEND MOREPUCKS_TEST_PLUGINS ${plugin})
endforeach()
add_custom_target(morepucks_test_plugins DEPENDS ${MOREPUCKS_TEST_PLUGINS})
set(MOREPUCKS_TEST_PLUGIN_DIR ${MOREPUCKS_TEST_PLUGIN_DIR} PARENT_SCOPE)

morepucks_add_test(test_plugins SOURCES test_plugins.cpp LIBS morepucks::controllers morepucks::sim ${CMAKE_DL_LIBS}
                   LABELS control)
add_dependencies(test_plugins morepucks_test_plugins)
target_compile_definitions(test_plugins PRIVATE MOREPUCKS_TEST_PLUGIN_DIR="${MOREPUCKS_TEST_PLUGIN_DIR}")
