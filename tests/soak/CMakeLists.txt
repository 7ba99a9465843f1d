# SPDX-License-Identifier: GPL-3.0-or-later
# The soak test's driver: not a ctest test (it runs for minutes); tests/soak/soak.sh runs it, and
# .ci/test runs its 2-minute version.
add_executable(morepucks_soak soak_run.cpp)
target_link_libraries(morepucks_soak PRIVATE morepucks::app morepucks::controllers CLI11::CLI11 morepucks::settings)
set_target_properties(morepucks_soak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
