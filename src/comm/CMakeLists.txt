# SPDX-License-Identifier: GPL-3.0-or-later
# Communication layer: BTcom and Wi-Fi codecs, serial ports (Boost.Asio), robot links, the guardian, e-puck
# emulators. It builds on model and log only (the layer check in src/CMakeLists.txt holds it to that).
add_library(morepucks_comm STATIC
  codec.cpp
  port.cpp
  robot_link.cpp
  link_session.cpp
  link_scheduler.cpp
  sensor_aggregator.cpp
  firmware.cpp
  emulator.cpp
  guardian.cpp
  wifi_codec.cpp
  wifi_emulator.cpp
  wifi_link.cpp)
add_library(morepucks::comm ALIAS morepucks_comm)
target_link_libraries(morepucks_comm
  PUBLIC morepucks::model morepucks::log Boost::headers Threads::Threads
  PRIVATE morepucks::settings util)
# GCC 12 warns (-Wtsan) that Boost.Asio's atomic_thread_fence is invisible to ThreadSanitizer; the
# headers are included by every user of the comm API, so the suppression is PUBLIC.
if(MOREPUCKS_ENABLE_TSAN AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(morepucks_comm PUBLIC -Wno-tsan)
endif()
