// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/csv_writer.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

struct CsvWriter::Deflater {
  z_stream z{};
  std::string out;
  Deflater() {
    // windowBits 15 + 16: a gzip header and trailer around the deflate stream
    if (deflateInit2(&z, Z_BEST_SPEED, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
      throw IoError("cannot start a gzip stream: out of memory");
    }
  }
  ~Deflater() { deflateEnd(&z); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
};

namespace {
bool endsWithGz(const std::string& path) {
  return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}
}  // namespace

CsvWriter::CsvWriter(const std::string& path, std::string_view header, bool overwrite, std::size_t batch_bytes,
                     std::chrono::milliseconds max_delay)
    : path_(path),
      deflater_(endsWithGz(path) ? std::make_unique<Deflater>() : nullptr),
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
    if (deflater_ && fd_ >= 0) {
      writeCompressed({}, true);
    }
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
  if (deflater_) {
    writeCompressed(pending_, false);
  } else {
    writeAll(pending_);
  }
  pending_.clear();
}

void CsvWriter::writeCompressed(std::string_view data, bool finish) {
  z_stream& z = deflater_->z;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));  // zlib does not write it
  z.avail_in = static_cast<uInt>(data.size());
  std::string& out = deflater_->out;
  const int flush = finish ? Z_FINISH : Z_SYNC_FLUSH;
  int rc = Z_OK;
  do {
    out.resize(deflateBound(&z, z.avail_in) + 64);
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    rc = deflate(&z, flush);
    if (rc == Z_STREAM_ERROR) {
      throw IoError(fmt::format("{}: gzip compression failed", path_));
    }
    writeAll(std::string_view(out.data(), out.size() - z.avail_out));
  } while (z.avail_out == 0 || (finish && rc != Z_STREAM_END));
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
