# SPDX-License-Identifier: GPL-3.0-or-later
# Vision: frame sources, colour filter, localizer, calibration, tracker, runners, mock camera.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
add_library(morepucks_vision STATIC
  vision_config.cpp
  calibration.cpp
  color_classifier.cpp
  color_filter.cpp
  roi_pixels.cpp
  triangle_segmentation.cpp
  triangle_moments.cpp
  heading_fit.cpp
  localizer.cpp
  tracker.cpp
  frame_source.cpp
  track_video.cpp
  track_accuracy.cpp
  mock_camera.cpp
  runners.cpp
  color_calibration.cpp
  marker_preview.cpp)
add_library(morepucks::vision ALIAS morepucks_vision)
target_include_directories(morepucks_vision PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(morepucks_vision
  PUBLIC morepucks::model morepucks::log nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_videoio Threads::Threads
  PRIVATE morepucks::settings opencv_calib3d opencv_imgcodecs)
