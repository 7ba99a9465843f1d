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

# morepucks_add_test(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <label>])
# One gtest executable per area; tests are discovered at build time. Suites that open
# pseudo-terminals (emulated e-pucks) run side by side like any other: an emulator in a test process
# gives its device as a symlink of its own, removed before the terminal closes
# (comm::EmulatorConfig::private_link), so a link reconnecting after its robot was killed finds no
# device, never the /dev/pts/N the system has handed to another test's robot.
function(morepucks_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE morepucks_test_support morepucks::settings GTest::gtest_main ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  list(LENGTH ARG_LABELS label_count)
  if(NOT label_count EQUAL 1)
    # gtest_discover_tests writes PROPERTIES unquoted: a second label would shift every later
    # key/value pair (the ENVIRONMENT would be lost).
    message(FATAL_ERROR "morepucks_add_test(${name}): give exactly one label")
  endif()
  set(env "")
  if(MOREPUCKS_ENABLE_ASAN)
    set(env ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizers/lsan.supp:print_suppressions=0")
  elseif(MOREPUCKS_ENABLE_TSAN)
    set(env ENVIRONMENT "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizers/tsan.supp:halt_on_error=1")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}" ${env}
                       WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

if(MOREPUCKS_BUILD_TESTS)
  foreach(area model log control sim study controllers cli vision comm app gui soak)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
      add_subdirectory(${area})
    endif()
  endforeach()
endif()

# Fuzz targets of every parser (libFuzzer with MOREPUCKS_BUILD_FUZZERS) or, in every other build,
# their corpus replays as tests.
add_subdirectory(fuzz)

if(MOREPUCKS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(MOREPUCKS_BUILD_TESTS)
  # A study as a Slurm job array on a single-node Slurm started by the script (skipped, exit 2, where
  # the machine cannot run Slurm: not root, packages missing).
  add_test(NAME Slurm.StudyArrayMergesToTheUnshardedResult
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/slurm_study_test.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(Slurm.StudyArrayMergesToTheUnshardedResult PROPERTIES
                       LABELS study SKIP_RETURN_CODE 2 TIMEOUT 600 RESOURCE_LOCK slurm)
endif()
