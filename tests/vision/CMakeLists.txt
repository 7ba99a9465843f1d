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
    test_independent_frames.cpp
    vision_test_util.cpp
    vision_config_builder.cpp
  LIBS morepucks_test_renderer morepucks::vision opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d
  LABELS vision)

# The arena renderer independent of the tracker's geometry (its own camera through projectPoints):
# the oracle of the vision tests, of the closed-loop accuracy test and of render_arena.
add_library(morepucks_test_renderer STATIC arena_renderer.cpp)
target_include_directories(morepucks_test_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(morepucks_test_renderer PUBLIC opencv_core PRIVATE fmt::fmt opencv_imgproc opencv_calib3d)

# Renders an arena video independently of the tracker's geometry (ArenaRenderer), with its config and
# ground truth, for `morepucks-cli track --truth` (docs/benchmarks.md, Vision).
add_executable(render_arena render_arena.cpp)
target_link_libraries(render_arena PRIVATE morepucks_test_renderer fmt::fmt opencv_core opencv_imgproc opencv_calib3d opencv_videoio)
set_target_properties(render_arena PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
