// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/csv_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

CsvWriter::CsvWriter(const std::string& path, std::string_view header, bool overwrite, std::size_t batch_bytes,
                     std::chrono::milliseconds max_delay)
    : path_(path), batch_bytes_(batch_bytes), max_delay_(max_delay) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (overwrite ? O_TRUNC : O_EXCL);
  fd_ = ::open(path.c_str(), flags, 0644);
  if (fd_ < 0) {
    throw IoError(fmt::format("{}: cannot create log file: {}", path, std::strerror(errno)));
  }
  std::string line(header);
  line += '\n';
  writeAll(line);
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

void CsvWriter::flush() {
  if (pending_.empty()) {
    return;
  }
  writeAll(pending_);
  pending_.clear();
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
