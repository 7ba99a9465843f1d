// SPDX-License-Identifier: GPL-3.0-or-later
// Reads a log file line by line, plain or gzip-compressed alike (zlib tells them apart by their
// first bytes), the one way every reader in the project opens a CSV log.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace morepucks::log {

class LineReader {
 public:
  /// Opens `path`. @throws IoError when it cannot be opened
  explicit LineReader(const std::string& path);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  /// The next complete line, without its newline (and without a trailing '\r'); false at the end.
  /// A last line without a newline is unfinished (a writer killed mid-row, or a compressed log cut
  /// short): it is not returned and cutShort() tells. @throws IoError on a read error or a corrupt
  /// compressed stream, naming the file and the line.
  bool next(std::string& line);
  /// Whether the file ended in an unfinished line or an unfinished compressed stream.
  bool cutShort() const { return cut_short_; }
  /// The number of the line last returned (1 = the first).
  std::size_t lineNumber() const { return line_number_; }
  const std::string& path() const { return path_; }

 private:
  bool fill();

  struct File;
  std::string path_;
  std::unique_ptr<File> file_;
  std::string buffer_;
  std::size_t pos_ = 0;
  bool eof_ = false;
  bool cut_short_ = false;
  std::size_t line_number_ = 0;
};

/// A log's complete lines (plain or gzip-compressed), each ending in '\n'; an unfinished last line is
/// left out. For small logs that a parser reads from a stream. @throws IoError
std::string readCompleteLines(const std::string& path);

}  // namespace morepucks::log
