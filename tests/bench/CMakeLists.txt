# SPDX-License-Identifier: GPL-3.0-or-later
# Google Benchmark programs, one per area: <build>/bin/bench_<area>. Results and the measured ratios
# are recorded in docs/benchmarks.md.
foreach(area sim vision comm runtime gui control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${area}.cpp)
    add_executable(bench_${area} bench_${area}.cpp)
    target_link_libraries(bench_${area} PRIVATE morepucks::core morepucks::controllers morepucks::settings
                          benchmark::benchmark)
    target_compile_definitions(bench_${area} PRIVATE MOREPUCKS_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                                      MOREPUCKS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  endif()
endforeach()

# Vision baselines need the contrib ArUco module (Debian: libopencv-contrib-dev).
if(TARGET bench_vision)
  find_package(OpenCV 4 REQUIRED COMPONENTS aruco)
  target_link_libraries(bench_vision PRIVATE morepucks::vision opencv_aruco opencv_imgproc)
  # The vision tests' config builder (no GoogleTest in it).
  target_sources(bench_vision PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision/vision_config_builder.cpp)
  # ... and the localizer's internal row classifier (BM_ClassifyRoi).
  target_include_directories(bench_vision PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision ${PROJECT_SOURCE_DIR}/src/vision)
endif()

# The runtime benchmark tracks a frame too: the vision tests' config builder.
if(TARGET bench_runtime)
  target_sources(bench_runtime PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision/vision_config_builder.cpp)
  target_include_directories(bench_runtime PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision)
endif()
