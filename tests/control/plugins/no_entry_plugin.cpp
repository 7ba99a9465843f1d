// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: a shared library without the controller entry points; the loader must refuse it.
extern "C" __attribute__((visibility("default"))) int morepucks_test_unrelated_function() {
  return 1;
}
