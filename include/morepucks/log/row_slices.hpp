// SPDX-License-Identifier: GPL-3.0-or-later
// Log rows formatted in slices, each slice on its own thread, and written to one CsvWriter in slice
// order: a large group's rows are formatted (and, for a compressed log, compressed: one gzip member
// per large slice) in parallel, and the file holds them as if one thread had written them.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/gzip_member.hpp"

namespace morepucks::log {

class RowSlices {
 public:
  /// Empties `slices` slices for the rows of one write; `compressed`: the writer's log is.
  void reset(std::size_t slices, bool compressed);
  /// Slice k's text: every row ends in '\n'. Count each row with counted(k).
  fmt::memory_buffer& text(std::size_t k) { return slices_[k].text; }
  void counted(std::size_t k) { ++slices_[k].rows; }
  /// Slice k is complete: compressed here (on the slice's thread) when the log is and the slice is
  /// long enough to compress well alone. @throws IoError
  void close(std::size_t k);
  /// Every slice's rows to `out`, in slice order. @throws IoError
  void writeTo(CsvWriter& out);

  /// A slice at least this long is compressed on its own (a member of a few tens of kilobytes
  /// compresses about as well as the writer's own batches; shorter ones go through them).
  static constexpr std::size_t kMemberBytes = std::size_t{32} * 1024;

 private:
  struct Slice {
    fmt::memory_buffer text;
    std::size_t rows = 0;
    std::string_view member;  ///< the compressed text, once closed (in the slice's GzipMember)
    std::unique_ptr<GzipMember> gzip;
  };
  std::vector<Slice> slices_;
  std::size_t used_ = 0;
  bool compressed_ = false;
};

}  // namespace morepucks::log
