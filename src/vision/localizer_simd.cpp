// SPDX-License-Identifier: GPL-3.0-or-later
#include "localizer_simd.hpp"

#include <algorithm>
#include <cstdlib>
#include <string>

#include <opencv2/core/hal/intrin.hpp>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define MOREPUCKS_HAVE_AVX2_PATH 1
#else
#define MOREPUCKS_HAVE_AVX2_PATH 0
#endif

#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_filter.hpp"

namespace morepucks::vision {

bool simdPathSupported(SimdPath path) {
  switch (path) {
    case SimdPath::baseline: return true;
    case SimdPath::avx2:
#if MOREPUCKS_HAVE_AVX2_PATH
      __builtin_cpu_init();  // harmless when already done; needed if called during static initialisation
      return __builtin_cpu_supports("avx2") != 0;
#else
      return false;
#endif
  }
  return false;
}

SimdPath defaultSimdPath() {
  const char* env = std::getenv("MOREPUCKS_VISION_SIMD");
  const std::string want = env != nullptr ? env : "";
  if (want.empty() || want == "auto") {
    return simdPathSupported(SimdPath::avx2) ? SimdPath::avx2 : SimdPath::baseline;
  }
  SimdPath path = SimdPath::baseline;
  if (want == "avx2") {
    path = SimdPath::avx2;
  } else if (want != "baseline") {
    throw InvalidArgument("MOREPUCKS_VISION_SIMD must be auto, baseline or avx2, not '" + want + "'");
  }
  if (!simdPathSupported(path)) {
    throw InvalidArgument("MOREPUCKS_VISION_SIMD=" + want + ": this CPU cannot run that path");
  }
  return path;
}

std::string_view toString(SimdPath path) {
  return path == SimdPath::avx2 ? "avx2" : "baseline";
}

namespace detail {

namespace {
/// Bit j of the result: byte j of `v` equals byte j of `want` (exact: no carry crosses bytes).
inline Word byteMatches(Word v, Word want) {
  const Word x = v ^ want;  // zero bytes where equal
  const Word low7 = 0x7f7f7f7f7f7f7f7full;
  const Word zero_high = ~(((x & low7) + low7) | x | low7);  // 0x80 in the zero bytes
  return ((zero_high >> 7) * 0x0102040810204080ull) >> 56;   // gathers bit 8j to bit j
}

/// For each 8-bit lane mask, its 8 lanes as bytes 0x00 / 0xff.
struct ByteMasks {
  std::uint8_t bytes[256][8];
  constexpr ByteMasks() : bytes{} {
    for (int m = 0; m < 256; ++m) {
      for (int j = 0; j < 8; ++j) bytes[m][j] = (m >> j) & 1 ? 0xff : 0;
    }
  }
};
constexpr ByteMasks kByteMasks{};

}  // namespace

void classifyRowBaseline(const std::uint8_t* lut, const std::uint8_t* src, int w, std::uint8_t want, Word* bits,
                         int& count, std::int64_t sum[3]) {
  int x = 0;
#if CV_SIMD128
  if (w >= 16) {
    // 16 pixels at a time: table indices in vector registers, scalar table look-ups, then the
    // comparison, the bit mask and the masked sums in vector registers. The last block may overlap the
    // previous one; its already counted lanes are masked out.
    alignas(16) std::uint32_t idx[16];
    const Word want_bytes = Word{want} * 0x0101010101010101ull;
    const cv::v_uint16x8 keep6 = cv::v_setall_u16(0xfc);
    cv::v_uint16x8 sb = cv::v_setzero_u16(), sg = cv::v_setzero_u16(), sr = cv::v_setzero_u16();
    // A short remainder is cheaper pixel by pixel than as an overlapping block.
    const int simd_end = w % 16 != 0 && w % 16 <= 8 ? w / 16 * 16 : w;
    for (int done = 0; done < simd_end;) {
      const int x0 = std::min(done, simd_end - 16);
      cv::v_uint8x16 b, g, r;
      cv::v_load_deinterleave(src + 3 * x0, b, g, r);
      cv::v_uint16x8 b0, b1, g0, g1, r0, r1;
      cv::v_expand(b, b0, b1);
      cv::v_expand(g, g0, g1);
      cv::v_expand(r, r0, r1);
      // tableIndex = (b >> 2) << 12 | (g >> 2) << 6 | r >> 2; the low 12 bits fit 16-bit lanes.
      const cv::v_uint16x8 low0 = cv::v_shl<4>(g0 & keep6) | cv::v_shr<2>(r0);
      const cv::v_uint16x8 low1 = cv::v_shl<4>(g1 & keep6) | cv::v_shr<2>(r1);
      const cv::v_uint16x8 high0 = cv::v_shr<2>(b0), high1 = cv::v_shr<2>(b1);
      cv::v_uint32x4 l[4], hh[4];
      cv::v_expand(low0, l[0], l[1]);
      cv::v_expand(low1, l[2], l[3]);
      cv::v_expand(high0, hh[0], hh[1]);
      cv::v_expand(high1, hh[2], hh[3]);
      for (int q = 0; q < 4; ++q) cv::v_store_aligned(idx + 4 * q, cv::v_shl<12>(hh[q]) | l[q]);
      // The labels are packed into two words and compared there (SWAR): assembling them into a
      // vector through memory would stall on store forwarding. The lane mask of the hits is then
      // expanded back to bytes from a table.
      Word lab_lo = 0, lab_hi = 0;
#pragma GCC unroll 8
      for (int j = 0; j < 8; ++j) {
        lab_lo |= Word{lut[idx[j]]} << (8 * j);
        lab_hi |= Word{lut[idx[8 + j]]} << (8 * j);
      }
      const Word m = (byteMatches(lab_lo, want_bytes) | byteMatches(lab_hi, want_bytes) << 8) &
                     (Word{0xffff} << (done - x0) & 0xffff);
      const cv::v_uint8x16 hit = cv::v_load_halves(kByteMasks.bytes[m & 0xff], kByteMasks.bytes[m >> 8]);
      bits[x0 / 64] |= m << (x0 % 64);
      if (x0 % 64 > 48) bits[x0 / 64 + 1] |= m >> (64 - x0 % 64);
      cv::v_uint16x8 e0, e1;
      cv::v_expand(b & hit, e0, e1);
      sb += e0 + e1;
      cv::v_expand(g & hit, e0, e1);
      sg += e0 + e1;
      cv::v_expand(r & hit, e0, e1);
      sr += e0 + e1;
      done = x0 + 16;
    }
    // At most 2 * 255 per lane and block; rows are far shorter than 128 blocks.
    sum[0] += cv::v_reduce_sum(sb);
    sum[1] += cv::v_reduce_sum(sg);
    sum[2] += cv::v_reduce_sum(sr);
    for (int k = 0; k < (w + 63) / 64; ++k) count += popcount(bits[k]);
    x = simd_end;
  }
#endif
  for (; x < w; ++x) {
    const std::uint8_t* px = src + 3 * x;
    if (lut[ColorClassifier::tableIndex(px[0], px[1], px[2])] != want) continue;
    bits[x / 64] |= Word{1} << (x % 64);
    ++count;
    sum[0] += px[0];
    sum[1] += px[1];
    sum[2] += px[2];
  }
}

#if MOREPUCKS_HAVE_AVX2_PATH
namespace {
/// B | G << 8 | R << 16 in the 32-bit lanes, for the 8 pixels at p. Pixels 0-3 come from bytes 0-11
/// of a first 16-byte load, pixels 4-7 from bytes 4-15 of a second one at p + 8: exactly the 24 bytes
/// of the 8 pixels are read.
__attribute__((target("avx2"))) inline __m256i loadPixels8(const std::uint8_t* p) {
  const __m256i spread = _mm256_setr_epi8(0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8, -1, 9, 10, 11, -1,  //
                                          4, 5, 6, -1, 7, 8, 9, -1, 10, 11, 12, -1, 13, 14, 15, -1);
  const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  const __m128i hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 8));
  return _mm256_shuffle_epi8(_mm256_inserti128_si256(_mm256_castsi128_si256(lo), hi, 1), spread);
}

/// tableIndex = (B >> 2) << 12 | (G >> 2) << 6 | R >> 2 of pixel lanes from loadPixels8.
__attribute__((target("avx2"))) inline __m256i tableIndex8(__m256i v) {
  const __m256i b_bits = _mm256_set1_epi32(0x3f << 12), g_bits = _mm256_set1_epi32(0x3f << 6);
  return _mm256_or_si256(_mm256_or_si256(_mm256_and_si256(_mm256_slli_epi32(v, 10), b_bits),
                                         _mm256_and_si256(_mm256_srli_epi32(v, 4), g_bits)),
                         _mm256_srli_epi32(v, 18));
}
struct RoiSums {
  __m256i sb, sg, sr;
  int n;
};

/// One step of classifyRoiAvx2: the 8 pixels at x0 of `row`, `fresh` the lanes not counted yet; the
/// mask bits go to `word` (bits [64 k, 64 k + 64) of the row), full words to `out`.
__attribute__((target("avx2,popcnt"))) inline void classifyStep(const int* table, const std::uint8_t* row, int x0,
                                                                __m256i fresh, __m256i vwant, RoiSums& acc, Word* out,
                                                                Word& word, int& k) {
  const __m256i byte = _mm256_set1_epi32(0xff);
  const __m256i v = loadPixels8(row + 3 * x0);
  const __m256i label = _mm256_and_si256(_mm256_i32gather_epi32(table, tableIndex8(v), 1), byte);
  const __m256i hit = _mm256_and_si256(_mm256_cmpeq_epi32(label, vwant), fresh);
  const auto m = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(hit)));
  acc.n += _mm_popcnt_u32(m);
  int shift = x0 - 64 * k;  // in [-7, 64]: negative for an overlapping last step
  if (shift == 64) {        // the step starts the next word
    out[k] |= word;
    ++k;
    word = 0;
    shift = 0;
  }
  word |= shift >= 0 ? Word{m} << shift : Word{m} >> -shift;
  if (shift > 56) {  // the step crosses into the next word
    out[k] |= word;
    ++k;
    word = Word{m} >> (64 - shift);
  }
  const __m256i hv = _mm256_and_si256(v, hit);
  acc.sb = _mm256_add_epi32(acc.sb, _mm256_and_si256(hv, byte));
  acc.sg = _mm256_add_epi32(acc.sg, _mm256_and_si256(_mm256_srli_epi32(hv, 8), byte));
  acc.sr = _mm256_add_epi32(acc.sr, _mm256_srli_epi32(hv, 16));
}

/// Adds the eight lanes of each of the B, G, R sums to `sum`.
__attribute__((target("avx2"))) inline void addLanes(__m256i sb, __m256i sg, __m256i sr, std::int64_t sum[3]) {
  alignas(32) std::int32_t lanes[3][8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[0]), sb);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[1]), sg);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[2]), sr);
  for (int c = 0; c < 3; ++c) {
    for (int j = 0; j < 8; ++j) sum[c] += lanes[c][j];
  }
}
}  // namespace

// Eight pixels per step: their table indices are computed in 32-bit lanes, the labels fetched by one
// gather (the table is read as 32-bit words at byte offsets, hence its padding) and compared in the
// lanes; the hit lanes give the mask bits and the masked sums. The last step may overlap the previous
// one; its already counted lanes are masked out. The row's mask words are accumulated in registers.
__attribute__((target("avx2,popcnt"))) void classifyRoiAvx2(const std::uint8_t* lut, const std::uint8_t* src,
                                                            std::size_t stride, int w, int h, std::uint8_t want,
                                                            Word* bits, int nw, int& count, std::int64_t sum[3]) {
  if (w < 8) {
    for (int y = 0; y < h; ++y) {
      classifyRowBaseline(lut, src + y * stride, w, want, bits + static_cast<std::size_t>(y) * nw, count, sum);
    }
    return;
  }
  const __m256i vwant = _mm256_set1_epi32(want);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const int* const table = reinterpret_cast<const int*>(lut);
  // The sums stay in vector registers over the whole ROI: at most 255 per lane and step, and far
  // fewer than 2^23 steps.
  RoiSums acc{_mm256_setzero_si256(), _mm256_setzero_si256(), _mm256_setzero_si256(), 0};
  const int last = w - 8;  // start of the last step, which may overlap the one before
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* const row = src + y * stride;
    Word* const out = bits + static_cast<std::size_t>(y) * nw;
    Word word = 0;  // mask bits of pixels [64 k, 64 k + 64)
    int k = 0;
    const __m256i all = _mm256_set1_epi32(-1);
    int x0 = 0;
    for (; x0 <= last; x0 += 8) classifyStep(table, row, x0, all, vwant, acc, out, word, k);
    if (x0 < w) {
      classifyStep(table, row, last, _mm256_cmpgt_epi32(lane, _mm256_set1_epi32(x0 - last - 1)), vwant, acc, out, word,
                   k);
    }
    out[k] |= word;
  }
  count += acc.n;
  addLanes(acc.sb, acc.sg, acc.sr, sum);
}

namespace {
/// The pixels of bit row `row` (nw words): false when there are none; otherwise `first` and, when they
/// form one run, its length (else 0).
__attribute__((target("avx2,popcnt,bmi,lzcnt"))) inline bool runOf(const Word* row, int nw, int& first, int& len) {
  int lo = -1, hi = -1, bits = 0;
  for (int k = 0; k < nw; ++k) {
    const Word b = row[k];
    if (b == 0) continue;
    if (lo < 0) lo = 64 * k + static_cast<int>(_tzcnt_u64(b));
    hi = 64 * k + 63 - static_cast<int>(_lzcnt_u64(b));
    bits += static_cast<int>(_mm_popcnt_u64(b));
  }
  if (bits == 0) return false;
  first = lo;
  len = bits == hi - lo + 1 ? bits : 0;
  return true;
}

}  // namespace

__attribute__((target("avx2,popcnt,bmi,lzcnt"))) void gatherSupportAvx2(const std::uint8_t* roi0, std::size_t stride,
                                                                        int readable_px, int nw, const Word* support,
                                                                        const Word* colour, int lo, int hi, float* ax,
                                                                        float* ay, float* aw, std::size_t& na,
                                                                        int& colour_pixels, std::int64_t sum[3]) {
  const __m256 kb = _mm256_set1_ps(0.114f), kg = _mm256_set1_ps(0.587f), kr = _mm256_set1_ps(0.299f);
  const __m256i byte = _mm256_set1_epi32(0xff);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  // At most 255 per lane and step: far from overflowing 32 bits.
  __m256i sb = _mm256_setzero_si256(), sg = sb, sr = sb;
  for (int y = lo; y <= hi; ++y) {
    const std::uint8_t* const src = roi0 + static_cast<std::size_t>(y) * stride;
    const Word* const srow = support + static_cast<std::size_t>(y) * nw;
    const Word* const crow = colour + static_cast<std::size_t>(y) * nw;
    const auto fy = static_cast<float>(y);
    int first = 0, len = 0;
    if (!runOf(srow, nw, first, len)) continue;
    if (len == 0 || first + (len + 7) / 8 * 8 > readable_px) {
      gatherSupportRow(src, srow, crow, nw, fy, ax, ay, aw, na, colour_pixels, sum);
      continue;
    }
    const __m256 vy = _mm256_set1_ps(fy);
    for (int i = 0; i < len; i += 8) {
      const int x0 = first + i;
      const __m256i v = loadPixels8(src + 3 * x0);
      const __m256 b = _mm256_cvtepi32_ps(_mm256_and_si256(v, byte));
      const __m256 g = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(v, 8), byte));
      const __m256 r = _mm256_cvtepi32_ps(_mm256_srli_epi32(v, 16));
      // No FMA (not in this function's target): the same roundings as the scalar expression.
      _mm256_storeu_ps(aw + na + i,
                       _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(kb, b), _mm256_mul_ps(kg, g)), _mm256_mul_ps(kr, r)));
      _mm256_storeu_ps(ax + na + i, _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(x0), lane)));
      _mm256_storeu_ps(ay + na + i, vy);
      const int k = x0 / 64, s = x0 % 64;
      Word c = crow[k] >> s;
      if (s > 56 && k + 1 < nw) c |= crow[k + 1] << (64 - s);
      const auto c8 = static_cast<unsigned>(c & (len - i >= 8 ? 0xffu : (1u << (len - i)) - 1u));
      colour_pixels += static_cast<int>(_mm_popcnt_u32(c8));
      const __m256i cm =
          _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(c8)), lane_bit), lane_bit);
      const __m256i hv = _mm256_and_si256(v, cm);
      sb = _mm256_add_epi32(sb, _mm256_and_si256(hv, byte));
      sg = _mm256_add_epi32(sg, _mm256_and_si256(_mm256_srli_epi32(hv, 8), byte));
      sr = _mm256_add_epi32(sr, _mm256_srli_epi32(hv, 16));
    }
    na += static_cast<std::size_t>(len);
  }
  addLanes(sb, sg, sr, sum);
}

__attribute__((target("avx2,popcnt,bmi,lzcnt"))) void sumCoreAvx2(const std::uint8_t* roi0, std::size_t stride,
                                                                  int readable_px, int nw, const Word* core, int lo,
                                                                  int hi, int& pixels, std::int64_t sum[3]) {
  const __m256i byte = _mm256_set1_epi32(0xff);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256i sb = _mm256_setzero_si256(), sg = sb, sr = sb;
  for (int y = lo; y <= hi; ++y) {
    const std::uint8_t* const src = roi0 + static_cast<std::size_t>(y) * stride;
    const Word* const crow = core + static_cast<std::size_t>(y) * nw;
    int first = 0, len = 0;
    if (!runOf(crow, nw, first, len)) continue;
    if (len == 0 || first + (len + 7) / 8 * 8 > readable_px) {
      sumCoreRow(src, crow, nw, pixels, sum);
      continue;
    }
    for (int i = 0; i < len; i += 8) {
      const __m256i keep = _mm256_cmpgt_epi32(_mm256_set1_epi32(len - i), lane);
      const __m256i v = _mm256_and_si256(loadPixels8(src + 3 * (first + i)), keep);
      sb = _mm256_add_epi32(sb, _mm256_and_si256(v, byte));
      sg = _mm256_add_epi32(sg, _mm256_and_si256(_mm256_srli_epi32(v, 8), byte));
      sr = _mm256_add_epi32(sr, _mm256_srli_epi32(v, 16));
    }
    pixels += len;
  }
  addLanes(sb, sg, sr, sum);
}

namespace {
/// Sum of the eight lanes.
__attribute__((target("avx2"))) inline double sum8(__m256 v) {
  const __m128 s4 = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));
  return _mm_cvtss_f32(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)));
}

/// Eight floats from p, or four and four zeros when only four are left.
__attribute__((target("avx2"))) inline __m256 load8(const float* p, bool four) {
  return four ? _mm256_insertf128_ps(_mm256_setzero_ps(), _mm_loadu_ps(p), 0) : _mm256_loadu_ps(p);
}

struct CostCoefficients {
  __m256 ux, uy, s0, t0, ns, nt, c, base, k;
};

/// Squared error of eight pixels against the ideal triangle (the terms of templateCostAvx2).
__attribute__((target("avx2,fma"))) inline __m256 costTerms(const CostCoefficients& q, __m256 x, __m256 y, __m256 w) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 sv = _mm256_fmadd_ps(x, q.ux, _mm256_fmadd_ps(y, q.uy, q.s0));
  const __m256 tv = _mm256_fmadd_ps(y, q.ux, _mm256_fnmadd_ps(x, q.uy, q.t0));
  const __m256 long_edges = _mm256_fnmadd_ps(q.nt, _mm256_and_ps(tv, abs_mask), _mm256_fmadd_ps(sv, q.ns, q.c));
  const __m256 f = _mm256_min_ps(one, _mm256_max_ps(zero, _mm256_min_ps(long_edges, _mm256_fmadd_ps(sv, q.k, q.base))));
  const __m256 e = _mm256_sub_ps(f, w);
  return _mm256_mul_ps(e, e);
}
}  // namespace

__attribute__((target("avx2,fma"))) double templateCostAvx2(const float* x, const float* y, const float* w,
                                                            std::size_t n, const float k[9]) {
  const CostCoefficients q{_mm256_set1_ps(k[0]), _mm256_set1_ps(k[1]), _mm256_set1_ps(k[2]),
                           _mm256_set1_ps(k[3]), _mm256_set1_ps(k[4]), _mm256_set1_ps(k[5]),
                           _mm256_set1_ps(k[6]), _mm256_set1_ps(k[7]), _mm256_set1_ps(k[8])};
  __m256 acc = _mm256_setzero_ps();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    acc = _mm256_add_ps(acc, costTerms(q, _mm256_loadu_ps(x + i), _mm256_loadu_ps(y + i), _mm256_loadu_ps(w + i)));
  }
  if (i < n) {  // four left (n is a multiple of 4): the upper lanes' terms are dropped
    const __m256 keep = _mm256_castsi256_ps(_mm256_setr_epi32(-1, -1, -1, -1, 0, 0, 0, 0));
    const __m256 terms =
        costTerms(q, _mm256_castps128_ps256(_mm_loadu_ps(x + i)), _mm256_castps128_ps256(_mm_loadu_ps(y + i)),
                  _mm256_castps128_ps256(_mm_loadu_ps(w + i)));
    acc = _mm256_add_ps(acc, _mm256_and_ps(terms, keep));
  }
  return sum8(acc);
}

__attribute__((target("avx2,fma"))) bool weightSumsAvx2(const float* x, const float* y, const float* w, std::size_t n,
                                                        float cx, float cy, float r2, double out[3]) {
  const __m256 vcx = _mm256_set1_ps(cx), vcy = _mm256_set1_ps(cy), vr2 = _mm256_set1_ps(r2);
  const __m256 zero = _mm256_setzero_ps();
  __m256 s0 = zero, sx = zero, sy = zero, outside = zero;
  for (std::size_t i = 0; i < n; i += 8) {
    const bool four = i + 8 > n;  // zero weights in the upper lanes add nothing
    const __m256 vx = load8(x + i, four), vy = load8(y + i, four), vw = load8(w + i, four);
    const __m256 dx = _mm256_sub_ps(vx, vcx), dy = _mm256_sub_ps(vy, vcy);
    const __m256 inside = _mm256_cmp_ps(_mm256_fmadd_ps(dx, dx, _mm256_mul_ps(dy, dy)), vr2, _CMP_LE_OQ);
    const __m256 wi = _mm256_and_ps(vw, inside);
    s0 = _mm256_add_ps(s0, wi);
    sx = _mm256_fmadd_ps(wi, vx, sx);
    sy = _mm256_fmadd_ps(wi, vy, sy);
    outside = _mm256_or_ps(outside, _mm256_andnot_ps(inside, _mm256_cmp_ps(vw, zero, _CMP_NEQ_UQ)));
  }
  out[0] = sum8(s0);
  out[1] = sum8(sx);
  out[2] = sum8(sy);
  return _mm256_movemask_ps(outside) != 0;
}

__attribute__((target("avx2,fma"))) void centralMomentsAvx2(const float* x, const float* y, const float* w,
                                                            std::size_t n, float cx, float cy, double out[7]) {
  const __m256 vcx = _mm256_set1_ps(cx), vcy = _mm256_set1_ps(cy);
  __m256 m20 = _mm256_setzero_ps(), m02 = m20, m11 = m20, m30 = m20, m21 = m20, m12 = m20, m03 = m20;
  for (std::size_t i = 0; i < n; i += 8) {
    const bool four = i + 8 > n;  // zero weights in the upper lanes add nothing
    const __m256 vw = load8(w + i, four);
    const __m256 dx = _mm256_sub_ps(load8(x + i, four), vcx), dy = _mm256_sub_ps(load8(y + i, four), vcy);
    const __m256 wx = _mm256_mul_ps(vw, dx), wy = _mm256_mul_ps(vw, dy);
    const __m256 wxx = _mm256_mul_ps(wx, dx), wyy = _mm256_mul_ps(wy, dy);
    m20 = _mm256_add_ps(m20, wxx);
    m02 = _mm256_add_ps(m02, wyy);
    m11 = _mm256_fmadd_ps(wx, dy, m11);
    m30 = _mm256_fmadd_ps(wxx, dx, m30);
    m21 = _mm256_fmadd_ps(wxx, dy, m21);
    m12 = _mm256_fmadd_ps(wyy, dx, m12);
    m03 = _mm256_fmadd_ps(wyy, dy, m03);
  }
  const __m256 m[7] = {m20, m02, m11, m30, m21, m12, m03};
  for (int k = 0; k < 7; ++k) out[k] = sum8(m[k]);
}
#else
void sumCoreAvx2(const std::uint8_t*, std::size_t, int, int, const Word*, int, int, int&, std::int64_t*) {
  MOREPUCKS_THROW_UNLESS(false, "the AVX2 path is not built for this target");
}

bool weightSumsAvx2(const float*, const float*, const float*, std::size_t, float, float, float, double*) {
  MOREPUCKS_THROW_UNLESS(false, "the AVX2 path is not built for this target");
  return false;
}

void centralMomentsAvx2(const float*, const float*, const float*, std::size_t, float, float, double*) {
  MOREPUCKS_THROW_UNLESS(false, "the AVX2 path is not built for this target");
}

double templateCostAvx2(const float*, const float*, const float*, std::size_t, const float*) {
  MOREPUCKS_THROW_UNLESS(false, "the AVX2 path is not built for this target");
  return 0;
}

void gatherSupportAvx2(const std::uint8_t*, std::size_t, int, int, const Word*, const Word*, int, int, float*, float*,
                       float*, std::size_t&, int&, std::int64_t*) {
  MOREPUCKS_THROW_UNLESS(false, "the AVX2 path is not built for this target");
}

void classifyRoiAvx2(const std::uint8_t* lut, const std::uint8_t* src, std::size_t stride, int w, int h,
                     std::uint8_t want, Word* bits, int nw, int& count, std::int64_t sum[3]) {
  classifyRoiBaseline(lut, src, stride, w, h, want, bits, nw, count, sum);
}
#endif

void classifyRoiBaseline(const std::uint8_t* lut, const std::uint8_t* src, std::size_t stride, int w, int h,
                         std::uint8_t want, Word* bits, int nw, int& count, std::int64_t sum[3]) {
  for (int y = 0; y < h; ++y) {
    classifyRowBaseline(lut, src + y * stride, w, want, bits + static_cast<std::size_t>(y) * nw, count, sum);
  }
}

ClassifyRoiFn classifyRoiFor(SimdPath path) {
  return path == SimdPath::avx2 ? &classifyRoiAvx2 : &classifyRoiBaseline;
}

}  // namespace detail

}  // namespace morepucks::vision
