// SPDX-License-Identifier: GPL-3.0-or-later
// The compact log format: CsvWriter's gzip stream read back by LineReader and by gzip(1) (an
// independent decoder), plain files through the same reader, and a compressed log cut short.
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/gzip_member.hpp"
#include "morepucks/log/line_reader.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/model/error.hpp"

#include "support/test_support.hpp"

namespace morepucks::log {
namespace {

std::vector<std::string> readLines(const std::string& path, bool* cut_short = nullptr) {
  LineReader in(path);
  std::vector<std::string> out;
  std::string line;
  while (in.next(line)) {
    out.push_back(line);
  }
  if (cut_short != nullptr) {
    *cut_short = in.cutShort();
  }
  return out;
}

/// What gzip(1) makes of a file: its own decoder, not zlib's gzread.
std::string gunzip(const std::string& path) {
  std::string out;
  FILE* p = ::popen(("gzip -dc '" + path + "' 2>/dev/null").c_str(), "r");
  if (p == nullptr) {
    return out;
  }
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) {
    out.append(buf, n);
  }
  ::pclose(p);
  return out;
}

std::string row(long i) {
  return std::to_string(i) + "," + std::to_string(0.001 * static_cast<double>(i)) + ",robot-" + std::to_string(i % 7);
}

TEST(CompressedLog, RowsReadBackByTheReaderAndByGzip) {
  test::TempDir dir;
  const std::string path = dir.file("a.csv.gz");
  std::string expected = "i,t,name\n";
  {
    CsvWriter w(path, "i,t,name", false, 4096);  // many batches: many gzip members
    for (long i = 0; i < 20000; ++i) {
      w.writeRow(row(i));
      expected += row(i) + "\n";
    }
  }
  EXPECT_EQ(gunzip(path), expected);
  bool cut = true;
  const auto lines = readLines(path, &cut);
  ASSERT_EQ(lines.size(), 20001U);
  EXPECT_EQ(lines[0], "i,t,name");
  EXPECT_EQ(lines[12345], row(12344));
  EXPECT_FALSE(cut);
  EXPECT_LT(std::filesystem::file_size(path), expected.size() / 3) << "numbers compress at least 3:1";
}

TEST(CompressedLog, MembersCompressedElsewhereJoinTheWritersRowsInOrder) {
  test::TempDir dir;
  const std::string path = dir.file("m.csv.gz");
  std::string expected = "i,t,name\n";
  {
    CsvWriter w(path, "i,t,name");
    ASSERT_TRUE(w.compressed());
    GzipMember other;  // (as a slice on another thread would)
    long i = 0;
    for (int round = 0; round < 5; ++round) {
      for (int k = 0; k < 7; ++k, ++i) {
        w.writeRow(row(i));
        expected += row(i) + "\n";
      }
      std::string rows;
      for (int k = 0; k < 3000; ++k, ++i) {
        rows += row(i) + "\n";
      }
      w.writeCompressedRows(other.compress(rows), 3000);
      expected += rows;
    }
    EXPECT_EQ(w.rowsWritten(), 5U * 3007U);
  }
  EXPECT_EQ(gunzip(path), expected);
  bool cut = true;
  const auto lines = readLines(path, &cut);
  ASSERT_EQ(lines.size(), 1U + 5U * 3007U);
  EXPECT_EQ(lines[8], row(7));
  EXPECT_EQ(lines.back(), row(5 * 3007 - 1));
  EXPECT_FALSE(cut);
  CsvWriter plain(dir.file("p.csv"), "h");
  EXPECT_FALSE(plain.compressed());
  GzipMember gz;
  MOREPUCKS_EXPECT_THROW_WITH(plain.writeCompressedRows(gz.compress("a\n"), 1), InvalidArgument,
                              "p.csv: compressed rows given to a plain log");
}

TEST(CompressedLog, PlainFilesReadTheSameAndAnUnfinishedLineIsDropped) {
  test::TempDir dir;
  const std::string path = dir.file("p.csv");
  std::ofstream(path) << "h\r\na,1\n\nb,2\nc,";
  bool cut = false;
  EXPECT_EQ(readLines(path, &cut), (std::vector<std::string>{"h", "a,1", "", "b,2"}));
  EXPECT_TRUE(cut);
  std::ofstream(dir.file("q.csv")) << "h\nz\n";
  EXPECT_EQ(readLines(dir.file("q.csv"), &cut), (std::vector<std::string>{"h", "z"}));
  EXPECT_FALSE(cut);
}

TEST(CompressedLog, AMissingOrCorruptFileIsAnErrorNamingIt) {
  test::TempDir dir;
  MOREPUCKS_EXPECT_THROW_WITH(LineReader(dir.file("none.csv.gz")), IoError, "none.csv.gz: cannot open log file");
  {
    CsvWriter w(dir.file("c.csv.gz"), "h");
    for (long i = 0; i < 1000; ++i) {
      w.writeRow(row(i));
    }
  }
  std::string bytes = test::readFile(dir.file("c.csv.gz"));
  for (std::size_t k = 20; k < bytes.size() - 8; k += 7) {
    bytes[k] = static_cast<char>(bytes[k] ^ 0x5A);  // the deflate stream scrambled
  }
  std::ofstream(dir.file("c.csv.gz"), std::ios::binary | std::ios::trunc) << bytes;
  MOREPUCKS_EXPECT_THROW_WITH(readLines(dir.file("c.csv.gz")), IoError, "c.csv.gz: cannot read after line");
}

TEST(CompressedLog, FindLogFilePrefersWhatExists) {
  test::TempDir dir;
  EXPECT_EQ(logFileName("trajectory.csv", LogFormat::csv_gz), "trajectory.csv.gz");
  EXPECT_EQ(findLogFile(dir.path().string(), "d.csv"), dir.file("d.csv"));
  std::ofstream(dir.file("d.csv.gz")) << "";
  EXPECT_EQ(findLogFile(dir.path().string(), "d.csv"), dir.file("d.csv.gz"));
  std::ofstream(dir.file("d.csv")) << "";
  EXPECT_EQ(findLogFile(dir.path().string(), "d.csv"), dir.file("d.csv"));
  EXPECT_EQ(logFormatFromString("csv.gz"), LogFormat::csv_gz);
  MOREPUCKS_EXPECT_THROW_WITH(logFormatFromString("hdf5"), InvalidArgument, "unknown log format \"hdf5\"");
}

// A writer killed with SIGKILL: what it left reads, by gzip(1) too, as whole rows up to its last
// batch (each batch a whole gzip member; the kill may cut the member being written, which the
// reader then reports as cut short).
TEST(CompressedLog, AKilledWriterLeavesWholeRowsUpToItsLastBatch) {
  test::TempDir dir;
  const std::string path = dir.file("killed.csv.gz");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    CsvWriter w(path, "i,t,name", false, 4096, std::chrono::milliseconds(10));
    for (long i = 0;; ++i) {
      w.writeRow(row(i));
    }
  }
  EXPECT_TRUE(test::waitFor([&] {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    return !ec && size > 8 * 4096;
  }));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto lines = readLines(path);
  ASSERT_GT(lines.size(), 1000U);
  EXPECT_EQ(lines[0], "i,t,name");
  for (std::size_t k = 1; k < lines.size(); ++k) {
    ASSERT_EQ(lines[k], row(static_cast<long>(k) - 1)) << "line " << k + 1;
  }
  const std::string by_gzip = gunzip(path);
  EXPECT_GE(by_gzip.size(), lines.size() * 10) << "gzip(1) decodes the same prefix";
}

}  // namespace
}  // namespace morepucks::log
