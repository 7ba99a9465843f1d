# SPDX-License-Identifier: GPL-3.0-or-later
add_library(morepucks_log STATIC
  csv_writer.cpp
  gzip_member.cpp
  row_slices.cpp
  atomic_file.cpp
  logging.cpp
  trajectory_plot.cpp
  chart.cpp
  progress.cpp
  output_dir.cpp
  event_log.cpp
  log_format.cpp
  line_reader.cpp
  run_metrics.cpp)
add_library(morepucks::log ALIAS morepucks_log)
target_link_libraries(morepucks_log PUBLIC morepucks::model spdlog::spdlog
                      PRIVATE ZLIB::ZLIB opencv_core opencv_imgproc opencv_imgcodecs)
