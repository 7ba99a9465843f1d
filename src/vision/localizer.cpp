// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/localizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/error.hpp"

#include "localizer_simd.hpp"

namespace morepucks::vision {

namespace {
/// Triangle pixels as separate coordinate and weight arrays (padded to a multiple of 4 with pixels far
/// away and of weight 0, which add nothing to any sum, moment or cost).
struct PixelArrays {
  float* x;
  float* y;
  float* w;
  std::size_t n;  ///< multiple of 4
};

/// The ideal triangle of height h and base b in marker coordinates (s along the axis towards the
/// apex, t across), edges ramped over ~1 px (pixel size plus blur). Edges: apex (2h/3, 0), base corners
/// (-h/3, +-b/2). The two long edges have inward normals (ns, -+nt) and offset c (n . p + c = 0 on the
/// edge); the distance to the nearer of them is ns s + c - nt |t|. The base edge has inward normal +u:
/// distance s + h/3. The coverage is f = clamp(0.5 + d / 1.2, 0, 1) of the signed distance
/// d = min(edge distances); the ramp is folded into the single-precision coefficients.
struct TriangleShape {
  float ns, nt, c, k, base;

  TriangleShape(double h, double b) {
    const double ls = std::hypot(h, 0.5 * b);
    const double n_s = -0.5 * b / ls, n_t = h / ls;
    const double offset = -(n_s * (2.0 * h / 3.0));
    k = static_cast<float>(1.0 / 1.2);
    ns = static_cast<float>(n_s) * k;
    nt = static_cast<float>(n_t) * k;
    c = static_cast<float>(0.5 + offset / 1.2);
    base = static_cast<float>(0.5 + h / 3.0 / 1.2);
  }
};

/// A heading with its cosine and sine; turning it by a fixed angle needs no trigonometric call.
struct Heading {
  double theta, ux, uy;

  /// Turned by d, with cd = cos d and sd = sin d.
  Heading turned(double d, double cd, double sd) const { return {theta + d, ux * cd - uy * sd, uy * cd + ux * sd}; }
};

/// Sum of squared differences between the weights and the coverage of the ideal triangle with its
/// barycentre at (cx, cy), pointing along u. Single precision, four pixels at a time (coordinates
/// are relative to the ROI, so well within float's resolution).
double templateCost(const PixelArrays& pix, const TriangleShape& shape, double cx, double cy, const Heading& u,
                    SimdPath simd) {
  // Marker coordinates of pixel (x, y): s = x ux + y uy + s0, t = y ux - x uy + t0.
  const double s0 = -(cx * u.ux + cy * u.uy), t0 = -(cy * u.ux - cx * u.uy);
  if (simd == SimdPath::avx2) {
    const float k[9] = {static_cast<float>(u.ux),
                        static_cast<float>(u.uy),
                        static_cast<float>(s0),
                        static_cast<float>(t0),
                        shape.ns,
                        shape.nt,
                        shape.c,
                        shape.base,
                        shape.k};
    return detail::templateCostAvx2(pix.x, pix.y, pix.w, pix.n, k);
  }
  const cv::v_float32x4 vux = cv::v_setall_f32(static_cast<float>(u.ux)),
                        vuy = cv::v_setall_f32(static_cast<float>(u.uy));
  const cv::v_float32x4 vs0 = cv::v_setall_f32(static_cast<float>(s0)), vt0 = cv::v_setall_f32(static_cast<float>(t0));
  const cv::v_float32x4 vns = cv::v_setall_f32(shape.ns), vnt = cv::v_setall_f32(shape.nt);
  const cv::v_float32x4 vc = cv::v_setall_f32(shape.c), vb = cv::v_setall_f32(shape.base);
  const cv::v_float32x4 vk = cv::v_setall_f32(shape.k);
  const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f);
  cv::v_float32x4 acc = cv::v_setzero_f32();
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 x = cv::v_load(pix.x + i), y = cv::v_load(pix.y + i);
    const cv::v_float32x4 sv = cv::v_muladd(x, vux, cv::v_muladd(y, vuy, vs0));
    const cv::v_float32x4 tv = cv::v_muladd(y, vux, vt0 - x * vuy);
    const cv::v_float32x4 long_edges = cv::v_muladd(sv, vns, vc) - vnt * cv::v_abs(tv);
    const cv::v_float32x4 base = cv::v_muladd(sv, vk, vb);
    const cv::v_float32x4 f = cv::v_min(one, cv::v_max(zero, cv::v_min(long_edges, base)));
    const cv::v_float32x4 e = f - cv::v_load(pix.w + i);
    acc = cv::v_muladd(e, e, acc);
  }
  return cv::v_reduce_sum(acc);
}

/// The refined unit heading, from the unit axis (ux, uy) of the moments. Angles are kept as turns of
/// that vector (no trigonometric call but the final sub-bracket turn).
Vec2 refineHeading(const PixelArrays& pix, double cx, double cy, double ux, double uy, double h, double b,
                   SimdPath simd) {
  const double pi = 3.14159265358979323846;
  const TriangleShape shape(h, b);
  Heading u{0.0, ux, uy};  // theta: the turn from (ux, uy)
  double c0 = templateCost(pix, shape, cx, cy, u, simd);
  const Heading flipped{pi, -u.ux, -u.uy};
  const double cf = templateCost(pix, shape, cx, cy, flipped, simd);
  if (cf < c0) {
    u = flipped;
    c0 = cf;
  }
  // One parabolic interpolation on a 3 deg bracket, walking the bracket (at most a few steps) when
  // the minimum lies outside it. (A second round on a 0.75 deg bracket cost three more evaluations and
  // made the replay heading RMSE worse, not better: so close to the minimum the cost is dominated by
  // the pixel quantisation of the weights, and the narrow parabola fits that noise.)
  const double d = 3.0 * pi / 180.0, cd = std::cos(d), sd = std::sin(d);
  double cm = templateCost(pix, shape, cx, cy, u.turned(-d, cd, -sd), simd);
  double cp = templateCost(pix, shape, cx, cy, u.turned(d, cd, sd), simd);
  for (int walk = 0; walk < 4 && (cm < c0 || cp < c0); ++walk) {
    if (cm < cp) {
      u = u.turned(-d, cd, -sd);
      cp = c0;
      c0 = cm;
      cm = templateCost(pix, shape, cx, cy, u.turned(-d, cd, -sd), simd);
    } else {
      u = u.turned(d, cd, sd);
      cm = c0;
      c0 = cp;
      cp = templateCost(pix, shape, cx, cy, u.turned(d, cd, sd), simd);
    }
  }
  const double denom = cm - 2.0 * c0 + cp;
  if (!(denom > 1e-12)) return {u.ux, u.uy};
  const double delta = std::clamp(0.5 * d * (cm - cp) / denom, -d, d);
  const Heading refined = u.turned(delta, std::cos(delta), std::sin(delta));
  return {refined.ux, refined.uy};
}

// Binary images of the ROI are kept as bit rows: pixel x of row y is bit x % 64 of word x / 64 of the
// row's NW words; bits at and beyond the ROI width are 0. Morphology then costs a few word
// operations per row, and a flood fill a few sweeps over the rows.
using detail::popcount;
using detail::Word;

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

/// Bit planes of one ROI (h rows of NW words each) used by findTriangle.
struct Planes {
  Word* mask;     ///< in: the robot's colour
  Word* filled;   ///< out: the marker footprint
  Word* support;  ///< out: the triangle dilated by one pixel, within the footprint
  Word* core;     ///< out: the triangle eroded by one pixel (the triangle itself if that is empty)
  Word* scratch[4];
};

/// Pixels and row ranges of the triangle found by findTriangle.
struct TriangleRows {
  int pixels = 0;                       ///< 0: no enclosed region
  int support_lo = 0, support_hi = -1;  ///< rows of `support` written
  int core_lo = 0, core_hi = -1;        ///< rows of `core` written
};

/// Step 2 of Localizer::measure on bit rows: the footprint is everything not reachable from the ROI
/// border (4-connected) without crossing the 3x3-dilated colour, eroded by 3x3 with the outside of
/// the ROI neutral; the triangle is its largest 8-connected non-colour component (the first in
/// raster order of its first pixel among equals). The same sets as OpenCV's dilate, floodFill,
/// erode and connectedComponents on the ROI.
template <int NW>
TriangleRows findTriangle(const Planes& pl, int w, int h) {
  using Row = BitRow<NW>;
  const auto row = [](Word* plane, int y) { return plane + static_cast<std::size_t>(y) * NW; };
  const auto get = [](const Word* plane, int y) { return Row::load(plane + static_cast<std::size_t>(y) * NW); };
  // Row y OR its neighbours above and below: with horizontally dilated rows, the 3x3 dilation.
  const auto vertical3 = [&get, h](const Word* plane, int y) {
    Row r = get(plane, y);
    if (y > 0) r = r | get(plane, y - 1);
    if (y + 1 < h) r = r | get(plane, y + 1);
    return r;
  };
  Row valid;
  for (int k = 0; k < NW; ++k) {
    const int bits = std::clamp(w - 64 * k, 0, 64);
    valid.w[k] = bits == 64 ? ~Word{0} : (Word{1} << bits) - 1;
  }
  Word* const hdil = pl.scratch[0];
  Word* const reach = pl.scratch[1];
  Word* comp = pl.scratch[2];
  Word* best = pl.scratch[3];
  // Free = !dilate3x3(mask) (kept in `filled` for now); reach = flood from the free border pixels.
  // Usually the outside is simply, in each row, the free pixels left of the row's first dilated colour
  // pixel and right of its last one (all of the first and last rows): those are reached from the
  // border directly, and if no other free pixel touches them from the rows above or below, nothing
  // else is reached. That check replaces the flood; when it fails (an outline open at the top or
  // bottom, a concave footprint) the flood runs as before.
  for (int y = 0; y < h; ++y) get(pl.mask, y).dilated().store(row(hdil, y));
  for (int y = 0; y < h; ++y) {
    const Row colour = valid & vertical3(hdil, y);
    const Row free = valid.andNot(colour);
    free.store(row(pl.filled, y));
    (y == 0 || y == h - 1 || !colour.any() ? free : free & colour.outsideSpan()).store(row(reach, y));
  }
  bool closed = true;
  for (int y = 1; y + 1 < h && closed; ++y) {
    const Row inner = get(pl.filled, y).andNot(get(reach, y));
    closed = !(inner & (get(reach, y - 1) | get(reach, y + 1))).any();
  }
  if (!closed) {
    Row edges = Row::filled(0);
    edges.w[0] |= 1;
    edges.w[(w - 1) / 64] |= Word{1} << ((w - 1) % 64);
    for (int y = 1; y + 1 < h; ++y) (get(pl.filled, y) & edges).store(row(reach, y));
    int lo = 0, hi = h - 1;
    flood<NW, false>(pl.filled, reach, h, lo, hi);
  }
  // Footprint = !dilate3x3(reach); triangle candidates = footprint & !mask (into hdil).
  Word* const cand = hdil;
  for (int y = 0; y < h; ++y) get(reach, y).dilated().store(row(comp, y));
  for (int y = 0; y < h; ++y) {
    const Row footprint = valid.andNot(vertical3(comp, y));
    footprint.store(row(pl.filled, y));
    footprint.andNot(get(pl.mask, y)).store(row(cand, y));
  }
  std::fill(comp, comp + static_cast<std::size_t>(h) * NW, 0);
  std::fill(best, best + static_cast<std::size_t>(h) * NW, 0);
  // Largest 8-connected candidate component. Usually the candidates are a single one: one run per row
  // on consecutive rows, each touching (diagonally counts) the run above; then that is the triangle.
  // Otherwise each component is flooded and removed from the candidates in turn.
  TriangleRows t;
  int best_lo = 0, best_hi = -1;
  {
    int first = -1, last = -1, prev_lo = 0, prev_hi = 0, pixels = 0;
    bool single = true;
    for (int y = 0; y < h && single; ++y) {
      const Row c = get(cand, y);
      if (!c.any()) continue;
      int lo = 0, hi = 0;
      single = c.oneRun(lo, hi) && (first < 0 || (last == y - 1 && lo <= prev_hi + 1 && prev_lo <= hi + 1));
      if (first < 0) first = y;
      last = y;
      prev_lo = lo;
      prev_hi = hi;
      pixels += hi - lo + 1;
    }
    if (single && first >= 0) {
      std::copy(row(cand, first), row(cand, last + 1), row(best, first));
      t.pixels = pixels;
      best_lo = first;
      best_hi = last;
    }
  }
  for (int y = t.pixels > 0 ? h : 0;;) {
    while (y < h && !get(cand, y).any()) ++y;
    if (y == h) break;
    Row seed = Row::filled(0);
    const Row c = get(cand, y);
    for (int k = 0; k < NW; ++k) {
      if (c.w[k] != 0) {
        seed.w[k] = c.w[k] & (~c.w[k] + 1);  // lowest set bit
        break;
      }
    }
    seed.store(row(comp, y));
    int clo = y, chi = y;
    flood<NW, true>(cand, comp, h, clo, chi);
    int pixels = 0;
    for (int yy = clo; yy <= chi; ++yy) {
      const Row k = get(comp, yy);
      pixels += k.count();
      get(cand, yy).andNot(k).store(row(cand, yy));
    }
    if (pixels > t.pixels) {
      t.pixels = pixels;
      std::swap(comp, best);
      std::swap(clo, best_lo);
      std::swap(chi, best_hi);
    }
    std::fill(row(comp, std::max(0, clo)), row(comp, chi + 1), 0);  // leave the scratch plane zeroed
  }
  if (t.pixels == 0) return t;
  // support = dilate3x3(triangle) & footprint; core = erode3x3(triangle), the outside of the ROI
  // counting as triangle.
  t.support_lo = std::max(0, best_lo - 1);
  t.support_hi = std::min(h - 1, best_hi + 1);
  for (int y = t.support_lo; y <= t.support_hi; ++y) {
    Row v = get(best, y);
    if (y > 0) v = v | get(best, y - 1);
    if (y + 1 < h) v = v | get(best, y + 1);
    (v.dilated() & get(pl.filled, y)).store(row(pl.support, y));
  }
  const auto eroded = [&](int y) {  // horizontal erosion of row y; rows outside the ROI are all triangle
    if (y < 0 || y >= h) return Row::filled(~Word{0});
    const Row v = get(best, y) | ~valid;
    return v & v.shiftedRight(1) & v.shiftedLeft(1);
  };
  t.core_lo = best_lo;
  t.core_hi = best_hi;
  bool any_core = false;
  Row above = eroded(best_lo - 1), here = eroded(best_lo);
  for (int y = best_lo; y <= best_hi; ++y) {
    const Row below = eroded(y + 1);
    const Row e = get(best, y) & above & here & below;
    any_core |= e.any();
    e.store(row(pl.core, y));
    above = here;
    here = below;
  }
  if (!any_core) std::copy(row(best, best_lo), row(best, best_hi + 1), row(pl.core, best_lo));
  return t;
}

/// Coordinate of the padding pixels of PixelArrays: far from any marker.
constexpr float kFarAway = 1e4f;

/// Sums of w, w x and w y of the pixels within `radius` of (cx, cy) (all pixels when radius < 0),
/// and whether a pixel of non-zero weight lay outside. Single precision, four pixels at a time.
struct WeightSums {
  double s0, sx, sy;
  bool dropped;
};
WeightSums weightSums(const PixelArrays& pix, double cx, double cy, double radius, SimdPath simd) {
  if (simd == SimdPath::avx2) {
    double sums[3];
    const bool dropped =
        detail::weightSumsAvx2(pix.x, pix.y, pix.w, pix.n, static_cast<float>(cx), static_cast<float>(cy),
                               radius < 0 ? 3e38f : static_cast<float>(radius * radius), sums);
    return {sums[0], sums[1], sums[2], dropped};
  }
  const cv::v_float32x4 vcx = cv::v_setall_f32(static_cast<float>(cx)), vcy = cv::v_setall_f32(static_cast<float>(cy));
  const cv::v_float32x4 r2 = cv::v_setall_f32(radius < 0 ? 3e38f : static_cast<float>(radius * radius));
  const cv::v_float32x4 zero = cv::v_setzero_f32();
  cv::v_float32x4 s0 = cv::v_setzero_f32(), sx = s0, sy = s0, out = s0;
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 x = cv::v_load(pix.x + i), y = cv::v_load(pix.y + i), w = cv::v_load(pix.w + i);
    const cv::v_float32x4 dx = x - vcx, dy = y - vcy;
    const cv::v_float32x4 inside = cv::v_muladd(dx, dx, dy * dy) <= r2;
    const cv::v_float32x4 wi = w & inside;
    s0 += wi;
    sx = cv::v_muladd(wi, x, sx);
    sy = cv::v_muladd(wi, y, sy);
    out = out | ((w != zero) & ~inside);
  }
  return {cv::v_reduce_sum(s0), cv::v_reduce_sum(sx), cv::v_reduce_sum(sy), cv::v_signmask(out) != 0};
}

/// Drops (weight 0, moved far away) the pixels farther than `radius` from (cx, cy).
void dropOutside(const PixelArrays& pix, double cx, double cy, double radius) {
  for (std::size_t i = 0; i < pix.n; ++i) {
    const float dx = pix.x[i] - static_cast<float>(cx), dy = pix.y[i] - static_cast<float>(cy);
    if (dx * dx + dy * dy <= static_cast<float>(radius * radius)) continue;
    pix.x[i] = pix.y[i] = kFarAway;
    pix.w[i] = 0.0f;
  }
}

/// Weighted central moments of order 2 and 3 about (cx, cy).
struct CentralMoments {
  double mu20, mu02, mu11, mu30, mu21, mu12, mu03;
};
CentralMoments centralMoments(const PixelArrays& pix, double cx, double cy, SimdPath simd) {
  if (simd == SimdPath::avx2) {
    double m[7];
    detail::centralMomentsAvx2(pix.x, pix.y, pix.w, pix.n, static_cast<float>(cx), static_cast<float>(cy), m);
    return {m[0], m[1], m[2], m[3], m[4], m[5], m[6]};
  }
  const cv::v_float32x4 vcx = cv::v_setall_f32(static_cast<float>(cx)), vcy = cv::v_setall_f32(static_cast<float>(cy));
  cv::v_float32x4 m20 = cv::v_setzero_f32(), m02 = m20, m11 = m20, m30 = m20, m21 = m20, m12 = m20, m03 = m20;
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 w = cv::v_load(pix.w + i);
    const cv::v_float32x4 dx = cv::v_load(pix.x + i) - vcx, dy = cv::v_load(pix.y + i) - vcy;
    const cv::v_float32x4 wx = w * dx, wy = w * dy;
    const cv::v_float32x4 wxx = wx * dx, wyy = wy * dy, wxy = wx * dy;
    m20 += wxx;
    m02 += wyy;
    m11 += wxy;
    m30 = cv::v_muladd(wxx, dx, m30);
    m21 = cv::v_muladd(wxx, dy, m21);
    m12 = cv::v_muladd(wyy, dx, m12);
    m03 = cv::v_muladd(wyy, dy, m03);
  }
  return {cv::v_reduce_sum(m20), cv::v_reduce_sum(m02), cv::v_reduce_sum(m11), cv::v_reduce_sum(m30),
          cv::v_reduce_sum(m21), cv::v_reduce_sum(m12), cv::v_reduce_sum(m03)};
}

/// Largest ROI side (pixels) the bit rows support.
constexpr int kMaxRoiSide = 64 * 8;
}  // namespace

Localizer::Localizer(const VisionConfig& config, const ColorClassifier& classifier, double pixels_per_m)
    : config_(config), classifier_(classifier), pixels_per_m_(pixels_per_m), simd_(defaultSimdPath()) {
  const double side_px = config.marker.side_m * pixels_per_m;
  roi_half_px_ = static_cast<int>(std::ceil(side_px * (0.5 * std::sqrt(2.0) + 0.15) + 2.0));
  MOREPUCKS_THROW_UNLESS(2 * roi_half_px_ + 1 <= kMaxRoiSide,
                         "the marker is too large in the image for the localizer (at most ~290 px)");
  const double b = config.marker.triangle_base_m * pixels_per_m, h = config.marker.triangle_height_m * pixels_per_m;
  expected_triangle_px_ = 0.5 * b * h;
  expected_color_px_ = side_px * side_px - expected_triangle_px_;
}

void Localizer::setSimdPath(SimdPath path) {
  MOREPUCKS_THROW_UNLESS(simdPathSupported(path), "this CPU cannot run the requested SIMD path");
  simd_ = path;
}

MarkerMeasurement Localizer::measure(const cv::Mat& bgr, std::size_t index, cv::Point2d center_px,
                                     LocalizerMethod method, cv::Rect bounds) const {
  MarkerMeasurement out;
  out.expected_area_px = expected_triangle_px_;
  const int half = roi_half_px_;
  cv::Rect roi(static_cast<int>(std::lround(center_px.x)) - half, static_cast<int>(std::lround(center_px.y)) - half,
               2 * half + 1, 2 * half + 1);
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.width < half || roi.height < half) {
    out.roi = roi;
    out.reject_reason = "region of interest leaves the frame";
    return out;
  }
  if (!bounds.empty()) roi &= bounds;
  out.roi = roi;
  if (roi.empty()) {
    out.reject_reason = "too few marker-colour pixels";
    return out;
  }
  // Binary images of the ROI are bit planes (see BitRow): h rows of nw words.
  const int w = roi.width, h = roi.height;
  const int nw = w <= 64 ? 1 : w <= 128 ? 2 : w <= 256 ? 4 : 8;  // words per row: a findTriangle instance
  const std::size_t plane = static_cast<std::size_t>(h) * nw;
  constexpr int kPlanes = 8;
  if (bits_.size() < kPlanes * plane) bits_.resize(kPlanes * plane);
  const Planes pl{
      bits_.data(),
      bits_.data() + plane,
      bits_.data() + 2 * plane,
      bits_.data() + 3 * plane,
      {bits_.data() + 4 * plane, bits_.data() + 5 * plane, bits_.data() + 6 * plane, bits_.data() + 7 * plane}};
  const auto pixel = [&](int x, int y) { return bgr.ptr<std::uint8_t>(roi.y + y) + 3 * (roi.x + x); };

  // 1. Robot colour mask at full resolution, with the colour sum of its pixels. The frame rows of the
  //    ROI are requested first, all at once: half of them (the odd rows) were not read by the
  //    full-frame scan and may not be in the cache.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < 3 * w; x += 64) __builtin_prefetch(pixel(0, y) + x);
    __builtin_prefetch(pixel(w - 1, y));
  }
  std::fill(pl.mask, pl.mask + plane, 0);
  int count = 0;
  std::int64_t msum[3] = {0, 0, 0};
  const auto want = static_cast<std::uint8_t>(index + 1);
  detail::classifyRoiFor(simd_)(classifier_.table(), pixel(0, 0), bgr.step[0], w, h, want, pl.mask, nw, count,
                                msum);  // simd_ was checked when set
  out.color_pixels = count;
  if (count < 0.4 * expected_color_px_) {
    out.reject_reason = "too few marker-colour pixels";
    return out;
  }

  // 2. Marker footprint and triangle (findTriangle): everything not reachable from the ROI border
  //    without crossing the (slightly dilated) colour; the triangle is the largest enclosed non-colour
  //    region; its support (1-px dilation within the footprint) and core (1-px erosion).
  TriangleRows tri;
  if (nw == 1) {
    tri = findTriangle<1>(pl, w, h);
  } else if (nw == 2) {
    tri = findTriangle<2>(pl, w, h);
  } else if (nw == 4) {
    tri = findTriangle<4>(pl, w, h);
  } else {
    tri = findTriangle<8>(pl, w, h);
  }
  if (tri.pixels == 0 || tri.pixels < 0.3 * expected_triangle_px_) {
    out.reject_reason = "no triangle inside the marker";
    return out;
  }

  // 3. Local marker and triangle colours (illumination differs across the arena and in time): the
  //    marker colour over mask & !support, the triangle colour over the core.
  //    The same pass over the support collects its coordinates and luma for step 4, in separate
  //    arrays padded to a multiple of 4 (see PixelArrays).
  int support_pixels = 0;
  for (std::size_t i = static_cast<std::size_t>(tri.support_lo) * nw;
       i < static_cast<std::size_t>(tri.support_hi + 1) * nw; ++i) {
    support_pixels += popcount(pl.support[i]);
  }
  const std::size_t n4 = (static_cast<std::size_t>(support_pixels) + 3) / 4 * 4;
  for (auto* v : {&fx_, &fy_, &fw_}) {
    if (v->size() < n4 + 8) v->resize(n4 + 8);  // + the AVX2 run gather's overshoot
  }
  float *const ax = fx_.data(), *const ay = fy_.data(), *const aw = fw_.data();
  std::size_t na = 0;
  std::int64_t tsum[3] = {0, 0, 0}, ssum[3] = {0, 0, 0};
  int support_colour = 0, core = 0;
  const std::uint8_t* const roi0 = pixel(0, 0);
  if (simd_ == SimdPath::avx2) {
    const int readable = bgr.cols - roi.x;
    detail::gatherSupportAvx2(roi0, bgr.step[0], readable, nw, pl.support, pl.mask, tri.support_lo, tri.support_hi, ax,
                              ay, aw, na, support_colour, ssum);
    detail::sumCoreAvx2(roi0, bgr.step[0], readable, nw, pl.core, tri.core_lo, tri.core_hi, core, tsum);
  } else {
    // Row pointers and mask words are taken once per row, not per pixel.
    for (int y = tri.support_lo; y <= tri.support_hi; ++y) {
      detail::gatherSupportRow(pixel(0, y), pl.support + static_cast<std::size_t>(y) * nw,
                               pl.mask + static_cast<std::size_t>(y) * nw, nw, static_cast<float>(y), ax, ay, aw, na,
                               support_colour, ssum);
    }
    for (int y = tri.core_lo; y <= tri.core_hi; ++y) {
      detail::sumCoreRow(pixel(0, y), pl.core + static_cast<std::size_t>(y) * nw, nw, core, tsum);
    }
  }
  const int nm = count - support_colour, nt = core;
  if (nm == 0 || nt == 0) {
    out.reject_reason = "marker too small to separate colour and triangle";
    return out;
  }
  const cv::Vec3d m(static_cast<double>(msum[0] - ssum[0]) / nm, static_cast<double>(msum[1] - ssum[1]) / nm,
                    static_cast<double>(msum[2] - ssum[2]) / nm);
  const cv::Vec3d t(static_cast<double>(tsum[0]) / nt, static_cast<double>(tsum[1]) / nt,
                    static_cast<double>(tsum[2]) / nt);
  // Weights use luma only: video codecs keep luma at full resolution but subsample and blur chroma,
  // which would smear the triangle's outline.
  const cv::Vec3d luma(0.114, 0.587, 0.299);  // B, G, R (BT.601)
  const double ym = m.dot(luma), yt = t.dot(luma);
  const double contrast = yt - ym;
  const bool white = config_.robots[index].triangle == TriangleShade::white;
  if (white ? contrast < 20.0 : contrast > -20.0) {
    out.reject_reason = "triangle contrast too low or of the wrong shade";
    return out;
  }

  // 4. Soft triangle weights: position of each pixel colour on the segment marker -> triangle, which is
  //    the fraction of the pixel covered by the triangle (anti-aliasing gives sub-pixel precision).
  const float ym_f = static_cast<float>(ym), inv_contrast = static_cast<float>(1.0 / contrast);
  {
    const cv::v_float32x4 vym = cv::v_setall_f32(ym_f), vinv = cv::v_setall_f32(inv_contrast);
    const cv::v_float32x4 lo = cv::v_setall_f32(-0.25f), hi = cv::v_setall_f32(1.25f);
    for (std::size_t k = 0; k < n4; k += 4) {  // the padding is overwritten below
      cv::v_store(aw + k, cv::v_min(hi, cv::v_max(lo, (cv::v_load(aw + k) - vym) * vinv)));
    }
  }
  cv::Mat weight_image;
  std::fill(ax + na, ax + n4, kFarAway);
  std::fill(ay + na, ay + n4, kFarAway);
  std::fill(aw + na, aw + n4, 0.0f);
  const PixelArrays pix{ax, ay, aw, n4};
  if (method == LocalizerMethod::corners) {
    weight_image = cv::Mat::zeros(h, w, CV_32F);
    for (std::size_t k = 0; k < na; ++k) {
      weight_image.at<float>(static_cast<int>(ay[k]), static_cast<int>(ax[k])) = std::clamp(aw[k], 0.0f, 1.0f);
    }
  }
  WeightSums sums = weightSums(pix, 0, 0, -1, simd_);
  if (!(sums.s0 > 0.3 * expected_triangle_px_)) {
    out.reject_reason = "triangle area does not match the marker geometry";
    return out;
  }
  // Pixels farther from the barycentre than the apex (plus blur) cannot belong to the triangle:
  // restrict the support to that disc (twice, as the barycentre moves; the pixels outside the second
  // disc are then dropped).
  const double tri_h_px = config_.marker.triangle_height_m * pixels_per_m_;
  const double tri_b_px = config_.marker.triangle_base_m * pixels_per_m_;
  const double reach = 2.0 / 3.0 * tri_h_px + 2.0;
  double cx = sums.sx / sums.s0, cy = sums.sy / sums.s0;
  for (int pass = 0; pass < 2; ++pass) {
    sums = weightSums(pix, cx, cy, reach, simd_);
    if (!(sums.s0 > 0.3 * expected_triangle_px_)) {
      out.reject_reason = "triangle area does not match the marker geometry";
      return out;
    }
    if (pass == 1 && sums.dropped) dropOutside(pix, cx, cy, reach);
    cx = sums.sx / sums.s0;
    cy = sums.sy / sums.s0;
  }
  const double s0 = sums.s0;
  out.triangle_area_px = s0;
  if (!(s0 > 0.5 * expected_triangle_px_ && s0 < 1.8 * expected_triangle_px_)) {
    out.reject_reason = "triangle area does not match the marker geometry";
    return out;
  }
  const CentralMoments mo = centralMoments(pix, cx, cy, simd_);
  const double mu20 = mo.mu20, mu02 = mo.mu02, mu11 = mo.mu11;
  const double tr = mu20 + mu02, det = mu20 * mu02 - mu11 * mu11;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  out.elongation = l2 > 0 ? l1 / l2 : 1e9;
  // Expected ratio (h^2/18) / (b^2/24) for the configured triangle.
  const double hb = config_.marker.triangle_height_m / config_.marker.triangle_base_m;
  const double expected_elongation = std::max(hb * hb * 24.0 / 18.0, 18.0 / (24.0 * hb * hb));
  if (out.elongation < 1.0 + 0.35 * (expected_elongation - 1.0) || out.elongation > 2.5 * expected_elongation) {
    out.reject_reason = "triangle shape does not match the marker geometry";
    return out;
  }

  if (method != LocalizerMethod::corners) {
    const double phi = 0.5 * std::atan2(2.0 * mu11, mu20 - mu02);
    double ux = std::cos(phi), uy = std::sin(phi);
    if (hb * hb * 24.0 / 18.0 < 1.0) {  // a squat triangle: height is the minor axis
      std::swap(ux, uy);
      ux = -ux;
    }
    // Third moment along the axis: sum of w ((x - cx) ux + (y - cy) uy)^3.
    const double m3 =
        ux * ux * ux * mo.mu30 + 3.0 * ux * ux * uy * mo.mu21 + 3.0 * ux * uy * uy * mo.mu12 + uy * uy * uy * mo.mu03;
    if (m3 < 0) {  // the thin apex is the long tail of the distribution
      ux = -ux;
      uy = -uy;
    }
    Vec2 heading{ux, uy};
    if (method == LocalizerMethod::model_fit) {
      // Model check and refinement: the axis sign and angle that best explain the weights with an
      // ideal triangle of the configured size (the third moment alone is fragile on small markers).
      heading = refineHeading(pix, cx, cy, ux, uy, tri_h_px, tri_b_px, simd_);
    }
    out.barycentre_px = {roi.x + cx, roi.y + cy};
    out.heading_px = heading;
    out.ok = true;
    return out;
  }

  // Corner detector (the thesis's method): three strongest Shi-Tomasi corners of the weight image,
  // refined to sub-pixel; barycentre = mean of the corners; apex = the vertex opposite the shortest side.
  std::vector<cv::Point2f> corners;
  const double base_px = config_.marker.triangle_base_m * pixels_per_m_;
  cv::goodFeaturesToTrack(weight_image, corners, 3, 0.05, std::max(2.0, 0.5 * base_px), cv::noArray(), 3, false);
  if (corners.size() != 3) {
    out.reject_reason = "corner detector did not find three corners";
    return out;
  }
  const int win = std::max(2, static_cast<int>(std::lround(0.15 * base_px)));
  cv::cornerSubPix(weight_image, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  double side[3];
  for (int i = 0; i < 3; ++i) {
    const cv::Point2f e = corners[(i + 1) % 3] - corners[(i + 2) % 3];  // side opposite vertex i
    side[i] = std::hypot(e.x, e.y);
  }
  const int apex = static_cast<int>(std::min_element(side, side + 3) - side);
  const cv::Point2f bc = (corners[0] + corners[1] + corners[2]) * (1.0f / 3.0f);
  const cv::Point2f dir = corners[apex] - bc;
  const double len = std::hypot(dir.x, dir.y);
  if (!(len > 0.3 * config_.marker.triangle_height_m * pixels_per_m_)) {
    out.reject_reason = "corner triangle is degenerate";
    return out;
  }
  out.barycentre_px = {roi.x + bc.x, roi.y + bc.y};
  out.heading_px = {dir.x / len, dir.y / len};
  out.ok = true;
  return out;
}

}  // namespace morepucks::vision
