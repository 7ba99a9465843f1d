if(MOREPUCKS_BUILD_GUI)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  morepucks_add_test(test_gui SOURCES test_main_window.cpp test_plot_router.cpp LIBS morepucks_gui_lib morepucks::controllers Qt5::Test
                     LABELS gui)
  add_dependencies(test_gui morepucks_test_plugins)
  target_compile_definitions(test_gui PRIVATE MOREPUCKS_TEST_PLUGIN_DIR="${MOREPUCKS_TEST_PLUGIN_DIR}")
  # Runs the GUI probe (the main window with the screenshot harness): it must be built first.
  morepucks_add_test(test_gui_demo SOURCES test_demo_screenshots.cpp LIBS opencv_imgcodecs opencv_imgproc
                     LABELS gui)
  add_dependencies(test_gui_demo morepucks_gui_probe)
  # Runs the shipped morepucks executable against emulated robots of the test process.
  morepucks_add_test(test_gui_exit SOURCES test_gui_exit.cpp LIBS morepucks::comm LABELS gui)
  add_dependencies(test_gui_exit morepucks_gui)
endif()
