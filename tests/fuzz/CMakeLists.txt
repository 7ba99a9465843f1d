# SPDX-License-Identifier: GPL-3.0-or-later
# One fuzz target per parser that reads outside input. Each fuzz_<name>.cpp defines
# LLVMFuzzerTestOneInput; corpus/<name>/ holds its seed inputs (valid files from config/ and
# tests/data/), regressions/<name>/ every input that once crashed it, <name>.dict its dictionary.
#  - MOREPUCKS_BUILD_FUZZERS=ON (clang): fuzz_<name> is a libFuzzer binary (.ci/fuzz.sh runs them).
#  - otherwise: fuzz_replay_<name> feeds the corpus and the regressions once, as the test
#    Fuzz.<name>.ReplaysCorpusAndRegressions (in the normal, ASan + UBSan and TSan builds).
set(fuzz_targets
  "comm_reply\;morepucks::comm"
  "firmware\;morepucks::comm"
  "wifi\;morepucks::comm"
  "scenario\;morepucks::sim morepucks::controllers"
  "experiment\;morepucks::app morepucks::controllers"
  "vision_config\;morepucks::vision"
  "poses_csv\;morepucks::app"
  "plan\;morepucks::study morepucks::controllers"
  "study_records\;morepucks::study"
  "options\;morepucks::study"
  "edit\;morepucks::app morepucks::controllers"
  "truth_csv\;morepucks::vision")

foreach(entry IN LISTS fuzz_targets)
  list(GET entry 0 name)
  list(GET entry 1 libs)
  separate_arguments(libs)
  if(MOREPUCKS_BUILD_FUZZERS)
    set(exe fuzz_${name})
    add_executable(${exe} fuzz_${name}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  elseif(MOREPUCKS_BUILD_TESTS)
    set(exe fuzz_replay_${name})
    add_executable(${exe} fuzz_${name}.cpp replay_main.cpp)
    set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
    set(regressions "")
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
      set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME Fuzz.${name}.ReplaysCorpusAndRegressions
             COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${regressions})
    set_tests_properties(Fuzz.${name}.ReplaysCorpusAndRegressions PROPERTIES LABELS fuzz)
  else()
    continue()
  endif()
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE ${libs} morepucks::settings)
  target_compile_definitions(${exe} PRIVATE MOREPUCKS_FUZZ_EXPERIMENT_DIR="${PROJECT_SOURCE_DIR}/config/experiments"
                             MOREPUCKS_FUZZ_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/config/scenarios"
                             MOREPUCKS_FUZZ_STUDY_DIR="${PROJECT_SOURCE_DIR}/config/studies")
endforeach()
