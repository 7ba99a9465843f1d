# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
# RelWithDebInfo keeps line tables only (-g1: backtraces and sanitizer reports name file:line) — full
# -g costs a third of the compile time. For a debugger session with locals, configure with
# -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g -DNDEBUG" (or use a Debug build). A cache entry, not the
# _INIT variable: CMake appends its own "-O2 -g -DNDEBUG" to _INIT, and the later -g wins.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "C++ flags of RelWithDebInfo builds")
project(morepucks VERSION 0.1.0 DESCRIPTION "Multi-robot e-puck lab platform" LANGUAGES CXX)

include(FeatureSummary)
include(GNUInstallDirs)

option(MOREPUCKS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MOREPUCKS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(MOREPUCKS_BUILD_GUI "Build the Qt 5 GUI (morepucks)" ON)
option(MOREPUCKS_WERROR "Treat compiler warnings as errors" ON)
option(MOREPUCKS_ENABLE_ASAN "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MOREPUCKS_ENABLE_TSAN "Build with ThreadSanitizer" OFF)
option(MOREPUCKS_BUILD_FUZZERS "Build the libFuzzer targets (clang; instruments everything, .ci/fuzz.sh)" OFF)
add_feature_info(tests MOREPUCKS_BUILD_TESTS "GoogleTest suites (ctest)")
add_feature_info(benchmarks MOREPUCKS_BUILD_BENCHMARKS "Google Benchmark programs")
add_feature_info(gui MOREPUCKS_BUILD_GUI "Qt 5 Widgets GUI")
add_feature_info(asan MOREPUCKS_ENABLE_ASAN "AddressSanitizer + UBSan")
add_feature_info(tsan MOREPUCKS_ENABLE_TSAN "ThreadSanitizer")
add_feature_info(fuzzers MOREPUCKS_BUILD_FUZZERS "libFuzzer targets of every parser")

if(MOREPUCKS_ENABLE_ASAN AND MOREPUCKS_ENABLE_TSAN)
  message(FATAL_ERROR "ASan and TSan cannot be combined; pick one")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Installed executables and libraries find the shared control library next to them, from any prefix.
file(RELATIVE_PATH MOREPUCKS_BIN_TO_LIB ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN/${MOREPUCKS_BIN_TO_LIB};$ORIGIN")

# ---- dependencies (all Debian 12 packages; nothing is downloaded) -------------------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Spectra 1.0 REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)

# ---- shared compile settings (usage requirements only) ------------------------------------------
add_library(morepucks_settings INTERFACE)
add_library(morepucks::settings ALIAS morepucks_settings)
target_compile_features(morepucks_settings INTERFACE cxx_std_17)
target_compile_options(morepucks_settings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual
  -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${MOREPUCKS_WERROR}>:-Werror>)
if(MOREPUCKS_ENABLE_ASAN)
  target_compile_options(morepucks_settings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                      -fno-sanitize-recover=undefined)
  target_link_options(morepucks_settings INTERFACE -fsanitize=address,undefined)
endif()
if(MOREPUCKS_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MOREPUCKS_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  # Coverage for libFuzzer, ASan + UBSan on all code, and a UBSan finding stops the run.
  target_compile_options(morepucks_settings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                      -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(morepucks_settings INTERFACE -fsanitize=address,undefined)
endif()
if(MOREPUCKS_ENABLE_TSAN)
  target_compile_options(morepucks_settings INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(morepucks_settings INTERFACE -fsanitize=thread)
endif()

# ---- layers ---------------------------------------------------------------------------------------
add_subdirectory(src)
add_subdirectory(controllers)
add_subdirectory(src/cli)
if(MOREPUCKS_BUILD_GUI)
  add_subdirectory(gui)
endif()
include(cmake/MorePucksInstall.cmake)

if(MOREPUCKS_BUILD_TESTS OR MOREPUCKS_BUILD_BENCHMARKS OR MOREPUCKS_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests)
endif()

feature_summary(WHAT ENABLED_FEATURES DISABLED_FEATURES)
