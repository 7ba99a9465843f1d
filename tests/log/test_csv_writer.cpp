// SPDX-License-Identifier: GPL-3.0-or-later
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "morepucks/log/csv_writer.hpp"
#include "morepucks/model/error.hpp"

#include "support/test_support.hpp"

namespace morepucks::log {
namespace {

TEST(CsvWriter, WritesHeaderAndRows) {
  test::TempDir dir;
  {
    CsvWriter w(dir.file("a.csv"), "t,value");
    w.writeRow("0.0,1");
    w.writeRow("0.1,2");
    EXPECT_EQ(w.rowsWritten(), 2U);
  }
  EXPECT_EQ(test::readFile(dir.file("a.csv")), "t,value\n0.0,1\n0.1,2\n");
}

TEST(CsvWriter, RefusesToReplaceAnEarlierFileUnlessAsked) {
  test::TempDir dir;
  { CsvWriter w(dir.file("a.csv"), "h"); }
  MOREPUCKS_EXPECT_THROW_WITH(CsvWriter(dir.file("a.csv"), "h"), IoError, "a.csv: cannot create log file");
  { CsvWriter w(dir.file("a.csv"), "h2", true); }
  EXPECT_EQ(test::readFile(dir.file("a.csv")), "h2\n");
}

TEST(CsvWriter, FieldsWithSeparatorsAreQuoted) {
  EXPECT_EQ(csvField("plain"), "plain");
  EXPECT_EQ(csvField("a,b"), "\"a,b\"");
  EXPECT_EQ(csvField("say \"hi\""), "\"say \"\"hi\"\"\"");
}

// A child process writes rows as fast as it can and is killed with SIGKILL: every line of what it
// left must be complete (header + rows of the expected shape) except that the very last one may be
// unfinished (Linux can stop a write(2) to a regular file between pages when the process is killed);
// batches must have reached the file.
TEST(CsvWriter, SurvivesSigkillWithOnlyCompleteLines) {
  test::TempDir dir;
  const std::string path = dir.file("killed.csv");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    CsvWriter w(path, "i,a,b,c", false, 4096, std::chrono::milliseconds(10));
    for (long i = 0;; ++i) {
      w.writeRow(std::to_string(i) + ",1.234567,2.345678,3.456789");
    }
  }
  // Killed while writing, once several batches have reached the file (not after a guessed time).
  EXPECT_TRUE(test::waitFor([&] {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    return !ec && size > 4 * 4096;
  }));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::string content = test::readFile(path);
  ASSERT_FALSE(content.empty());
  std::istringstream in(content);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "i,a,b,c");
  long expected = 0;
  while (std::getline(in, line)) {
    const std::string row = std::to_string(expected) + ",1.234567,2.345678,3.456789";
    if (in.eof()) {  // no newline: only the last line can be cut, and only as a prefix of its row
      EXPECT_EQ(row.compare(0, line.size(), line), 0) << "unfinished last line \"" << line << "\"";
      break;
    }
    EXPECT_EQ(line, row);
    ++expected;
  }
  EXPECT_GT(expected, 100) << "batches should have been flushed while running";
}

}  // namespace
}  // namespace morepucks::log
