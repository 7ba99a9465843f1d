# SPDX-License-Identifier: GPL-3.0-or-later
morepucks_add_test(test_vision
  SOURCES
    test_vision_config.cpp
    test_color_filter.cpp
    test_calibration.cpp
    test_localizer.cpp
    test_tracker.cpp
    test_runners.cpp
    test_frame_source.cpp
    test_replay.cpp
    test_track_cli.cpp
    test_marker_preview.cpp
    test_simd_paths.cpp
    vision_test_util.cpp
    vision_config_builder.cpp
  LIBS morepucks::vision opencv_imgproc opencv_imgcodecs opencv_videoio
  LABELS vision)
# test_simd_paths.cpp checks the localizer's internal row classifier directly.
target_include_directories(test_vision PRIVATE ${PROJECT_SOURCE_DIR}/src/vision)
