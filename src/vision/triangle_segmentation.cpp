// SPDX-License-Identifier: GPL-3.0-or-later
// The marker footprint and its triangle on bit rows (see triangle_segmentation.hpp).
#include "triangle_segmentation.hpp"

#include <algorithm>

namespace morepucks::vision::detail {

namespace {

/// Access to the planes of one ROI with NW words per row.
template <int NW>
struct PlaneRows {
  using Row = BitRow<NW>;
  int w, h;
  Row valid;  ///< the pixels inside the ROI width

  PlaneRows(int width, int height) : w(width), h(height) {
    for (int k = 0; k < NW; ++k) {
      const int bits = std::clamp(w - 64 * k, 0, 64);
      valid.w[k] = bits == 64 ? ~Word{0} : (Word{1} << bits) - 1;
    }
  }
  static Word* row(Word* plane, int y) { return plane + static_cast<std::size_t>(y) * NW; }
  static const Word* row(const Word* plane, int y) { return plane + static_cast<std::size_t>(y) * NW; }
  static Row get(const Word* plane, int y) { return Row::load(plane + static_cast<std::size_t>(y) * NW); }
  /// Row y OR its neighbours above and below: with horizontally dilated rows, the 3x3 dilation.
  Row vertical3(const Word* plane, int y) const {
    Row r = get(plane, y);
    if (y > 0) r = r | get(plane, y - 1);
    if (y + 1 < h) r = r | get(plane, y + 1);
    return r;
  }
  void clear(Word* plane) const { std::fill(plane, plane + static_cast<std::size_t>(h) * NW, 0); }
};

/// Footprint into `filled`, the triangle candidates (footprint and not colour) into `cand`.
/// Free = !dilate3x3(mask); reach = flood from the free border pixels. Usually the outside is simply,
/// in each row, the free pixels left of the row's first dilated colour pixel and right of its last
/// one (all of the first and last rows): those are reached from the border directly, and if no other
/// free pixel touches them from the rows above or below, nothing else is reached. That check replaces
/// the flood; when it fails (an outline open at the top or bottom, a concave footprint) the flood runs.
template <int NW>
void footprint(const PlaneRows<NW>& p, const Planes& pl, Word* cand, Word* reach, Word* tmp) {
  using Row = BitRow<NW>;
  const int h = p.h, w = p.w;
  for (int y = 0; y < h; ++y) p.get(pl.mask, y).dilated().store(p.row(cand, y));
  for (int y = 0; y < h; ++y) {
    const Row colour = p.valid & p.vertical3(cand, y);
    const Row free = p.valid.andNot(colour);
    free.store(p.row(pl.filled, y));
    (y == 0 || y == h - 1 || !colour.any() ? free : free & colour.outsideSpan()).store(p.row(reach, y));
  }
  bool closed = true;
  for (int y = 1; y + 1 < h && closed; ++y) {
    const Row inner = p.get(pl.filled, y).andNot(p.get(reach, y));
    closed = !(inner & (p.get(reach, y - 1) | p.get(reach, y + 1))).any();
  }
  if (!closed) {
    Row edges = Row::filled(0);
    edges.w[0] |= 1;
    edges.w[(w - 1) / 64] |= Word{1} << ((w - 1) % 64);
    for (int y = 1; y + 1 < h; ++y) (p.get(pl.filled, y) & edges).store(p.row(reach, y));
    int lo = 0, hi = h - 1;
    flood<NW, false>(pl.filled, reach, h, lo, hi);
  }
  // Footprint = !dilate3x3(reach); triangle candidates = footprint & !mask.
  for (int y = 0; y < h; ++y) p.get(reach, y).dilated().store(p.row(tmp, y));
  for (int y = 0; y < h; ++y) {
    const Row fp = p.valid.andNot(p.vertical3(tmp, y));
    fp.store(p.row(pl.filled, y));
    fp.andNot(p.get(pl.mask, y)).store(p.row(cand, y));
  }
}

/// Whether the candidates are one 8-connected component of one run per row on consecutive rows (the
/// usual case): then it is copied to `best` with its rows and pixel count.
template <int NW>
bool singleComponent(const PlaneRows<NW>& p, Word* cand, Word* best, int& lo_row, int& hi_row, int& pixels) {
  int first = -1, last = -1, prev_lo = 0, prev_hi = 0, n = 0;
  for (int y = 0; y < p.h; ++y) {
    const BitRow<NW> c = p.get(cand, y);
    if (!c.any()) continue;
    int lo = 0, hi = 0;
    if (!(c.oneRun(lo, hi) && (first < 0 || (last == y - 1 && lo <= prev_hi + 1 && prev_lo <= hi + 1)))) return false;
    if (first < 0) first = y;
    last = y;
    prev_lo = lo;
    prev_hi = hi;
    n += hi - lo + 1;
  }
  if (first < 0) return false;
  std::copy(p.row(cand, first), p.row(cand, last + 1), p.row(best, first));
  lo_row = first;
  hi_row = last;
  pixels = n;
  return true;
}

/// The largest 8-connected component of the candidates into `best` (rows [lo, hi]); returns its
/// pixel count (0: none). Each component is flooded and removed from the candidates in turn.
template <int NW>
int largestComponent(const PlaneRows<NW>& p, Word* cand, Word* comp, Word*& best, int& best_lo, int& best_hi) {
  using Row = BitRow<NW>;
  p.clear(comp);
  p.clear(best);
  int most = 0;
  if (singleComponent(p, cand, best, best_lo, best_hi, most)) return most;
  for (int y = 0;;) {
    while (y < p.h && !p.get(cand, y).any()) ++y;
    if (y == p.h) break;
    Row seed = Row::filled(0);
    const Row c = p.get(cand, y);
    for (int k = 0; k < NW; ++k) {
      if (c.w[k] != 0) {
        seed.w[k] = c.w[k] & (~c.w[k] + 1);  // lowest set bit
        break;
      }
    }
    seed.store(p.row(comp, y));
    int clo = y, chi = y;
    flood<NW, true>(cand, comp, p.h, clo, chi);
    int pixels = 0;
    for (int yy = clo; yy <= chi; ++yy) {
      const Row k = p.get(comp, yy);
      pixels += k.count();
      p.get(cand, yy).andNot(k).store(p.row(cand, yy));
    }
    if (pixels > most) {
      most = pixels;
      std::swap(comp, best);
      std::swap(clo, best_lo);
      std::swap(chi, best_hi);
    }
    std::fill(p.row(comp, std::max(0, clo)), p.row(comp, chi + 1), 0);  // leave the scratch plane zeroed
  }
  return most;
}

/// support = dilate3x3(triangle) & footprint; core = erode3x3(triangle), the outside of the ROI
/// counting as triangle (the triangle itself when the erosion is empty).
template <int NW>
void supportAndCore(const PlaneRows<NW>& p, const Planes& pl, const Word* best, int best_lo, int best_hi,
                    TriangleRows& t) {
  using Row = BitRow<NW>;
  const int h = p.h;
  t.support_lo = std::max(0, best_lo - 1);
  t.support_hi = std::min(h - 1, best_hi + 1);
  for (int y = t.support_lo; y <= t.support_hi; ++y) {
    (p.vertical3(best, y).dilated() & p.get(pl.filled, y)).store(p.row(pl.support, y));
  }
  const auto eroded = [&](int y) {  // horizontal erosion of row y; rows outside the ROI are all triangle
    if (y < 0 || y >= h) return Row::filled(~Word{0});
    const Row v = p.get(best, y) | ~p.valid;
    return v & v.shiftedRight(1) & v.shiftedLeft(1);
  };
  t.core_lo = best_lo;
  t.core_hi = best_hi;
  bool any_core = false;
  Row above = eroded(best_lo - 1), here = eroded(best_lo);
  for (int y = best_lo; y <= best_hi; ++y) {
    const Row below = eroded(y + 1);
    const Row e = p.get(best, y) & above & here & below;
    any_core |= e.any();
    e.store(p.row(pl.core, y));
    above = here;
    here = below;
  }
  if (!any_core) std::copy(p.row(best, best_lo), p.row(best, best_hi + 1), p.row(pl.core, best_lo));
}

template <int NW>
TriangleRows findTriangleRows(const Planes& pl, int w, int h) {
  const PlaneRows<NW> p(w, h);
  Word* const cand = pl.scratch[0];
  Word* best = pl.scratch[3];
  footprint(p, pl, cand, pl.scratch[1], pl.scratch[2]);
  TriangleRows t;
  int lo = 0, hi = -1;
  t.pixels = largestComponent(p, cand, pl.scratch[2], best, lo, hi);
  if (t.pixels > 0) supportAndCore(p, pl, best, lo, hi, t);
  return t;
}

}  // namespace

TriangleRows findTriangle(const Planes& planes, int w, int h) {
  switch (wordsPerRow(w)) {
    case 1: return findTriangleRows<1>(planes, w, h);
    case 2: return findTriangleRows<2>(planes, w, h);
    case 4: return findTriangleRows<4>(planes, w, h);
    default: return findTriangleRows<8>(planes, w, h);
  }
}

}  // namespace morepucks::vision::detail
