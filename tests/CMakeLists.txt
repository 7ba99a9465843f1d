# SPDX-License-Identifier: GPL-3.0-or-later
find_package(GTest REQUIRED)
include(GoogleTest)

# Support library shared by every suite (helpers in tests/support/).
add_library(morepucks_test_support STATIC support/test_support.cpp)
target_include_directories(morepucks_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(morepucks_test_support PUBLIC morepucks::model GTest::gtest GTest::gmock)
target_compile_definitions(morepucks_test_support PUBLIC
  MOREPUCKS_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOREPUCKS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MOREPUCKS_BINARY_DIR="${PROJECT_BINARY_DIR}")

# morepucks_add_test(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <labels...>])
# One gtest executable per area; tests are discovered at build time.
function(morepucks_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE morepucks_test_support morepucks::settings GTest::gtest_main ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
                       WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

if(MOREPUCKS_BUILD_TESTS)
  foreach(area model log control sim controllers cli vision comm app gui)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
      add_subdirectory(${area})
    endif()
  endforeach()
endif()

if(MOREPUCKS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
