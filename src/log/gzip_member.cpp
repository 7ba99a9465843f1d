// SPDX-License-Identifier: GPL-3.0-or-later
// One text, one gzip member (see gzip_member.hpp).
#include "morepucks/log/gzip_member.hpp"

#include <zlib.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

struct GzipMember::Stream {
  z_stream z{};
};

GzipMember::GzipMember() : stream_(std::make_unique<Stream>()) {
  // windowBits 15 + 16: a gzip header and trailer around the deflate data
  if (deflateInit2(&stream_->z, Z_BEST_SPEED, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw IoError("cannot start a gzip stream: out of memory");
  }
}

GzipMember::~GzipMember() {
  deflateEnd(&stream_->z);
}

std::string_view GzipMember::compress(std::string_view text) {
  z_stream& z = stream_->z;
  if (deflateReset(&z) != Z_OK) {
    throw IoError("gzip compression failed: the stream could not be reset");
  }
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));  // zlib does not write it
  z.avail_in = static_cast<uInt>(text.size());
  // deflateBound counts the gzip header and trailer: one call ends the member.
  out_.resize(deflateBound(&z, static_cast<uLong>(text.size())));
  z.next_out = reinterpret_cast<Bytef*>(out_.data());
  z.avail_out = static_cast<uInt>(out_.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) {
    throw IoError("gzip compression failed");
  }
  return {out_.data(), out_.size() - z.avail_out};
}

}  // namespace morepucks::log
