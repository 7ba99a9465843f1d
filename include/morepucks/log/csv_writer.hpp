// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "morepucks/log/gzip_member.hpp"

namespace morepucks::log {

/// Append-only CSV writer that is safe against crashes: rows are buffered in memory and handed to
/// the kernel only as whole lines (one write(2) per batch), so a process killed at any instant, even
/// with SIGKILL, leaves a file in which every line is complete except possibly the last: Linux can
/// stop a write to a regular file between two pages when the process is killed, which cuts the
/// batch. An unfinished last line has no newline; readers drop it (app::readPosesCsv does). Batches
/// are flushed when
/// `batch_bytes` are pending, when `max_delay` has passed since the oldest pending row, on
/// flush() and on destruction.
///
/// A path ending in ".gz" is written gzip-compressed (zlib, fastest level): each batch is one whole
/// gzip member (GzipMember), so a killed process leaves a file that zcat and LineReader read up to
/// its last whole batch (LineReader::cutShort() tells when a member was cut in its write).
///
/// Not thread-safe: one writer per thread, or external locking.
class CsvWriter {
 public:
  /// Creates `path`; refuses to replace an existing file unless `overwrite`. @throws IoError
  CsvWriter(const std::string& path, std::string_view header, bool overwrite = false,
            std::size_t batch_bytes = std::size_t{64} * 1024,
            std::chrono::milliseconds max_delay = std::chrono::milliseconds(250));
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Appends one row; `row` must not contain a newline (it is added). @throws IoError
  void writeRow(std::string_view row);
  /// Appends `count` rows given as one text, each row ending in '\n' (formatted elsewhere, e.g. in
  /// slices on several threads). @throws IoError
  void writeRows(std::string_view rows, std::size_t count);
  /// Appends `count` rows already compressed into one gzip member (GzipMember, on another thread)
  /// after the pending ones. @throws InvalidArgument for a plain log, IoError
  void writeCompressedRows(std::string_view member, std::size_t count);
  /// Whether the log is gzip-compressed (its path ends in ".gz"): each batch is one gzip member.
  bool compressed() const { return gzip_ != nullptr; }
  /// Hands every pending row to the kernel. @throws IoError
  void flush();
  /// flush() followed by fsync(2).
  void sync();
  const std::string& path() const { return path_; }
  std::size_t rowsWritten() const { return rows_; }

 private:
  void writeAll(std::string_view data);
  std::string path_;
  std::unique_ptr<GzipMember> gzip_;  ///< only for ".gz" paths
  int fd_ = -1;
  std::string pending_;
  std::size_t batch_bytes_;
  std::chrono::milliseconds max_delay_;
  std::chrono::steady_clock::time_point oldest_pending_{};
  std::size_t rows_ = 0;
};

/// Escapes a CSV field (quotes it when it holds a comma, quote or newline).
std::string csvField(std::string_view text);

}  // namespace morepucks::log
