// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: run-length morphology on bit rows. A binary image of an ROI is kept as bit rows: pixel x
// of row y is bit x % 64 of word x / 64 of the row's NW words; bits at and beyond the ROI width are
// 0. Dilation and erosion then cost a few word operations per row, and a flood fill a few sweeps
// over the rows (runs are filled with one addition and doubling steps).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace morepucks::vision::detail {

using Word = std::uint64_t;

/// Number of set bits (portable: the baseline x86-64 target has no popcount instruction, and the
/// builtin would call a library function).
inline int popcount(Word v) {
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((v * 0x0101010101010101ull) >> 56);
}

template <int NW>
struct BitRow {
  Word w[NW];

  static BitRow load(const Word* p) {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = p[k];
    return r;
  }
  void store(Word* p) const {
    for (int k = 0; k < NW; ++k) p[k] = w[k];
  }
  static BitRow filled(Word v) {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = v;
    return r;
  }
  BitRow operator|(const BitRow& o) const {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = w[k] | o.w[k];
    return r;
  }
  BitRow operator&(const BitRow& o) const {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = w[k] & o.w[k];
    return r;
  }
  BitRow operator~() const {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = ~w[k];
    return r;
  }
  /// *this & ~o
  BitRow andNot(const BitRow& o) const {
    BitRow r;
    for (int k = 0; k < NW; ++k) r.w[k] = w[k] & ~o.w[k];
    return r;
  }
  bool operator==(const BitRow& o) const {
    Word d = 0;
    for (int k = 0; k < NW; ++k) d |= w[k] ^ o.w[k];
    return d == 0;
  }
  bool any() const {
    Word d = 0;
    for (int k = 0; k < NW; ++k) d |= w[k];
    return d != 0;
  }
  int count() const {
    int n = 0;
    for (int k = 0; k < NW; ++k) n += popcount(w[k]);
    return n;
  }
  /// Pixel x moved to x + 1; pixel 0 becomes `in` (0 or 1).
  BitRow shiftedRight(Word in = 0) const {
    BitRow r;
    for (int k = NW - 1; k > 0; --k) r.w[k] = (w[k] << 1) | (w[k - 1] >> 63);
    r.w[0] = (w[0] << 1) | in;
    return r;
  }
  /// Pixel x moved to x - 1; the last bit becomes `in` (0 or 1).
  BitRow shiftedLeft(Word in = 0) const {
    BitRow r;
    for (int k = 0; k + 1 < NW; ++k) r.w[k] = (w[k] >> 1) | (w[k + 1] << 63);
    r.w[NW - 1] = (w[NW - 1] >> 1) | (in << 63);
    return r;
  }
  /// The pixels before the first set pixel and after the last one (all pixels when none is set).
  BitRow outsideSpan() const {
    BitRow r;
    int first = NW, last = -1;
    for (int k = 0; k < NW; ++k) {
      if (w[k] == 0) continue;
      if (first == NW) first = k;
      last = k;
    }
    for (int k = 0; k < NW; ++k) {
      if (k < first) {
        r.w[k] = ~Word{0};
      } else if (k == first) {
        r.w[k] = (w[k] & (~w[k] + 1)) - 1;  // below the lowest set bit
      } else {
        r.w[k] = 0;
      }
      if (k > last) {
        r.w[k] |= ~Word{0};
      } else if (k == last) {
        const Word high = Word{1} << (63 - __builtin_clzll(w[k]));
        r.w[k] |= ~(high | (high - 1));  // above the highest set bit
      }
    }
    return r;
  }
  /// Whether the set pixels (at least one) form one run; its first and last pixel.
  bool oneRun(int& lo, int& hi) const {
    lo = -1;
    int bits = 0;
    for (int k = 0; k < NW; ++k) {
      if (w[k] == 0) continue;
      if (lo < 0) lo = 64 * k + __builtin_ctzll(w[k]);
      hi = 64 * k + 63 - __builtin_clzll(w[k]);
      bits += popcount(w[k]);
    }
    return bits > 0 && bits == hi - lo + 1;
  }
  /// Horizontal 3-pixel dilation (pixels outside the row count as 0).
  BitRow dilated() const { return *this | shiftedRight() | shiftedLeft(); }
};

/// Spreads the bits of s (a subset of f) over their runs of consecutive set bits of f: towards
/// higher bits with one addition (the carry runs from the lowest seed of a run to its end), towards
/// lower bits by doubling steps (Kogge-Stone).
inline Word fillRunsOfWord(Word s, Word f) {
  s |= f & ~(f + s);
  for (int k = 1; k < 64; k *= 2) {
    s |= (s >> k) & f;
    f &= f >> k;
  }
  return s;
}

/// The runs of set pixels of f that contain a pixel of s (a subset of f).
template <int NW>
BitRow<NW> fillRuns(BitRow<NW> s, const BitRow<NW>& f) {
  for (int k = 0; k < NW; ++k) {  // runs crossing word boundaries: carry up, then down
    if (k > 0) s.w[k] |= (s.w[k - 1] >> 63) & f.w[k];
    s.w[k] = fillRunsOfWord(s.w[k], f.w[k]);
  }
  for (int k = NW - 2; k >= 0; --k) s.w[k] = fillRunsOfWord(s.w[k] | ((s.w[k + 1] << 63) & f.w[k]), f.w[k]);
  return s;
}

/// Grows the seeds in `r` (a subset of `f`; rows [lo, hi] may hold seeds, the others are 0) into
/// the components of `f` that contain them, 4- or 8-connected. Sweeps down and up, each sweep over
/// the rows next to those the previous one changed, until a sweep changes nothing; [lo, hi] becomes
/// the grown row range.
template <int NW, bool kEightConnected>
void flood(const Word* f, Word* r, int h, int& lo, int& hi) {
  using Row = BitRow<NW>;
  const auto grow = [&](int y) {
    const Row cur = Row::load(r + static_cast<std::size_t>(y) * NW);
    Row seeds = cur;
    if (y > 0) seeds = seeds | Row::load(r + static_cast<std::size_t>(y - 1) * NW);
    if (y + 1 < h) seeds = seeds | Row::load(r + static_cast<std::size_t>(y + 1) * NW);
    if (kEightConnected) seeds = seeds.dilated();
    const Row fy = Row::load(f + static_cast<std::size_t>(y) * NW);
    seeds = seeds & fy;
    if (!seeds.andNot(cur).any()) return false;  // no new seed: the row's runs are already filled
    const Row next = fillRuns(seeds, fy);
    if (next == cur) return false;
    next.store(r + static_cast<std::size_t>(y) * NW);
    lo = std::min(lo, y);
    hi = std::max(hi, y);
    return true;
  };
  int a = std::max(0, lo - 1), b = std::min(h - 1, hi + 1);  // rows to visit
  for (bool down = true;; down = !down) {
    int changed_lo = h, changed_hi = -1;
    const auto changed = [&](int y) {
      changed_lo = std::min(changed_lo, y);
      changed_hi = std::max(changed_hi, y);
    };
    if (down) {
      for (int y = a; y <= b; ++y) {
        if (!grow(y)) continue;
        changed(y);
        b = std::max(b, std::min(h - 1, y + 1));  // the next row sees the change in this sweep
      }
    } else {
      for (int y = b; y >= a; --y) {
        if (!grow(y)) continue;
        changed(y);
        a = std::min(a, std::max(0, y - 1));
      }
    }
    if (changed_hi < 0) return;
    a = std::max(0, changed_lo - 1);  // the rows already passed see the changes in the next sweep
    b = std::min(h - 1, changed_hi + 1);
  }
}

}  // namespace morepucks::vision::detail
