// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/csv_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

namespace {
bool endsWithGz(const std::string& path) {
  return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}
}  // namespace

CsvWriter::CsvWriter(const std::string& path, std::string_view header, bool overwrite, std::size_t batch_bytes,
                     std::chrono::milliseconds max_delay)
    : path_(path),
      gzip_(endsWithGz(path) ? std::make_unique<GzipMember>() : nullptr),
      batch_bytes_(batch_bytes),
      max_delay_(max_delay) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (overwrite ? O_TRUNC : O_EXCL);
  fd_ = ::open(path.c_str(), flags, 0644);
  if (fd_ < 0) {
    throw IoError(fmt::format("{}: cannot create log file: {}", path, std::strerror(errno)));
  }
  pending_ = std::string(header) + '\n';
  flush();
}

CsvWriter::~CsvWriter() {
  try {
    flush();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; rows are lost only on I/O failure
  }
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

void CsvWriter::writeRow(std::string_view row) {
  if (pending_.empty()) {
    oldest_pending_ = std::chrono::steady_clock::now();
  }
  pending_.append(row);
  pending_ += '\n';
  ++rows_;
  if (pending_.size() >= batch_bytes_ ||
      ((rows_ & 63U) == 0 && std::chrono::steady_clock::now() - oldest_pending_ >= max_delay_)) {
    flush();
  }
}

void CsvWriter::writeRows(std::string_view rows, std::size_t count) {
  if (rows.empty()) {
    return;
  }
  if (pending_.empty()) {
    oldest_pending_ = std::chrono::steady_clock::now();
  }
  pending_.append(rows);
  rows_ += count;
  if (pending_.size() >= batch_bytes_ || std::chrono::steady_clock::now() - oldest_pending_ >= max_delay_) {
    flush();
  }
}

void CsvWriter::flush() {
  if (pending_.empty()) {
    return;
  }
  writeAll(gzip_ ? gzip_->compress(pending_) : std::string_view(pending_));
  pending_.clear();
}

void CsvWriter::writeCompressedRows(std::string_view member, std::size_t count) {
  if (!gzip_) {
    throw InvalidArgument(fmt::format("{}: compressed rows given to a plain log", path_));
  }
  flush();
  writeAll(member);
  rows_ += count;
}

void CsvWriter::sync() {
  flush();
  if (fd_ >= 0) {
    ::fsync(fd_);
  }
}

void CsvWriter::writeAll(std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd_, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      throw IoError(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
}

std::string csvField(std::string_view text) {
  if (text.find_first_of(",\"\n\r") == std::string_view::npos) {
    return std::string(text);
  }
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') {
      out += '"';
    }
    out += c;
  }
  out += '"';
  return out;
}

}  // namespace morepucks::log
