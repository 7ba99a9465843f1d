// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace morepucks::test {

/// Path of a file in tests/data/.
std::string dataPath(const std::string& name);
/// Path of a file in the source tree (relative to the repository root).
std::string sourcePath(const std::string& relative);
/// Path of a built executable in <build>/bin/.
std::string binaryPath(const std::string& name);

/// A fresh temporary folder, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// Reads a whole file. Fails the test if it cannot.
std::string readFile(const std::string& path);
/// Writes a whole file.
void writeFile(const std::string& path, const std::string& content);

/// Result of running a command through /bin/sh.
struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr, interleaved
};
CommandResult runCommand(const std::string& command);

}  // namespace morepucks::test

/// Expects `statement` to throw `exception_type` whose what() contains `substring`.
#define MOREPUCKS_EXPECT_THROW_WITH(statement, exception_type, substring)                                   \
  do {                                                                                                      \
    try {                                                                                                   \
      statement;                                                                                            \
      ADD_FAILURE() << "expected " #exception_type " from " #statement;                                     \
    } catch (const exception_type& e_) {                                                                    \
      EXPECT_NE(std::string(e_.what()).find(substring), std::string::npos) << "message was: " << e_.what(); \
    }                                                                                                       \
  } while (false)
