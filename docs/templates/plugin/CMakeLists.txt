# SPDX-License-Identifier: GPL-3.0-or-later
# An out-of-tree controller plugin for MORE-pucks. Build it against an installed SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
# then load build/example_orbit.so with `--plugins build` (docs/writing-a-controller.md).
cmake_minimum_required(VERSION 3.25)
project(example_orbit_plugin LANGUAGES CXX)

find_package(MorePucks REQUIRED)
morepucks_add_controller(example_orbit example_orbit.cpp)
