// SPDX-License-Identifier: GPL-3.0-or-later
// Rows formatted in slices and written in order (see row_slices.hpp).
#include "morepucks/log/row_slices.hpp"

namespace morepucks::log {

void RowSlices::reset(std::size_t slices, bool compressed) {
  if (slices_.size() < slices) {
    slices_.resize(slices);
  }
  used_ = slices;
  compressed_ = compressed;
  for (std::size_t k = 0; k < used_; ++k) {
    slices_[k].text.clear();
    slices_[k].rows = 0;
    slices_[k].member = {};
  }
}

void RowSlices::close(std::size_t k) {
  Slice& s = slices_[k];
  if (!compressed_ || s.text.size() < kMemberBytes) {
    return;
  }
  if (!s.gzip) {
    s.gzip = std::make_unique<GzipMember>();
  }
  s.member = s.gzip->compress(std::string_view(s.text.data(), s.text.size()));
}

void RowSlices::writeTo(CsvWriter& out) {
  for (std::size_t k = 0; k < used_; ++k) {
    const Slice& s = slices_[k];
    if (!s.member.empty()) {
      out.writeCompressedRows(s.member, s.rows);
    } else {
      out.writeRows(std::string_view(s.text.data(), s.text.size()), s.rows);
    }
  }
}

}  // namespace morepucks::log
