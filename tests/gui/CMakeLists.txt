if(MOREPUCKS_BUILD_GUI)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  morepucks_add_test(test_gui SOURCES test_main_window.cpp LIBS morepucks_gui_lib morepucks::controllers Qt5::Test
                     LABELS gui PTY)
endif()
