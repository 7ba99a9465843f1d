// SPDX-License-Identifier: GPL-3.0-or-later
// Line by line through zlib's gz reader, which passes plain files through (see line_reader.hpp).
#include "morepucks/log/line_reader.hpp"

#include <zlib.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

namespace {
constexpr unsigned kChunkBytes = 256U * 1024U;
}  // namespace

struct LineReader::File {
  gzFile gz = nullptr;
};

LineReader::LineReader(const std::string& path) : path_(path), file_(std::make_unique<File>()) {
  file_->gz = ::gzopen(path.c_str(), "rb");
  if (file_->gz == nullptr) {
    throw IoError(fmt::format("{}: cannot open log file: {}", path, errno != 0 ? std::strerror(errno) : "no memory"));
  }
  ::gzbuffer(file_->gz, kChunkBytes);
}

LineReader::~LineReader() {
  if (file_ && file_->gz != nullptr) {
    ::gzclose(file_->gz);
  }
}

bool LineReader::fill() {
  if (eof_) {
    return false;
  }
  buffer_.erase(0, pos_);
  pos_ = 0;
  const std::size_t old = buffer_.size();
  buffer_.resize(old + kChunkBytes);
  const int n = ::gzread(file_->gz, buffer_.data() + old, kChunkBytes);
  if (n < 0) {
    int code = 0;
    const char* what = ::gzerror(file_->gz, &code);
    buffer_.resize(old);
    if (code == Z_BUF_ERROR) {  // the compressed stream stops before its end: a writer cut short
      eof_ = true;
      cut_short_ = true;
      return false;
    }
    throw IoError(fmt::format("{}: cannot read after line {}: {}", path_, line_number_, what));
  }
  buffer_.resize(old + static_cast<std::size_t>(n));
  if (n == 0) {
    eof_ = true;
    int code = 0;
    ::gzerror(file_->gz, &code);
    if (code == Z_BUF_ERROR) {
      cut_short_ = true;
    }
    return false;
  }
  return true;
}

bool LineReader::next(std::string& line) {
  for (;;) {
    const std::size_t nl = buffer_.find('\n', pos_);
    if (nl != std::string::npos) {
      std::size_t end = nl;
      if (end > pos_ && buffer_[end - 1] == '\r') {
        --end;
      }
      line.assign(buffer_, pos_, end - pos_);
      pos_ = nl + 1;
      ++line_number_;
      return true;
    }
    if (!fill()) {
      if (pos_ < buffer_.size()) {
        cut_short_ = true;  // an unfinished last line: dropped
        pos_ = buffer_.size();
      }
      return false;
    }
  }
}

std::string readCompleteLines(const std::string& path) {
  LineReader in(path);
  std::string text;
  std::string line;
  while (in.next(line)) {
    text += line;
    text += '\n';
  }
  return text;
}

}  // namespace morepucks::log
