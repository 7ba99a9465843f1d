// SPDX-License-Identifier: GPL-3.0-or-later
// A text compressed into one whole gzip member. A gzip file is one or more members one after the
// other (RFC 1952, 2.2), and zlib's gzread, gzip(1) and Python's gzip module read them all, so
// compressed logs are written as members: each complete on its own (a writer killed between two
// leaves a file that reads to its last member), and made on any thread, for one writer to append
// in order. Keeps its zlib state from one member to the next; one object per thread.
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace morepucks::log {

class GzipMember {
 public:
  /// @throws IoError when zlib cannot start (out of memory)
  GzipMember();
  ~GzipMember();
  GzipMember(const GzipMember&) = delete;
  GzipMember& operator=(const GzipMember&) = delete;

  /// `text` as one gzip member (zlib's fastest level); the view holds until the next call.
  /// @throws IoError when zlib fails
  std::string_view compress(std::string_view text);

 private:
  struct Stream;
  std::unique_ptr<Stream> stream_;
  std::string out_;
};

}  // namespace morepucks::log
