// The per-pixel kernel of metrics/depth_metrics.cc, included there once per instruction set
// (inside a namespace, under `#pragma GCC target` for x86-64-v3 and v4). Its always-inline
// helpers must be compiled for the target they run on: compiled for the default target and
// inlined later, GCC has already split comparisons of 16 lanes into scalar code.
//
// Uses, from the including file: DND_INLINE, kTerms, kCounts, kBlock, RowParams, RowSums,
// RowBins, kMaxFusedDepthBins and the headers <cfloat>, <cmath>, <cstdint>, <cstring>, <limits>,
// <utility>.
// NOLINT(build/header_guard): included more than once on purpose.

// N floats / int32 / uint16 as GCC vector extensions: N = 4 is one SSE2 / NEON register,
// N = 8 one AVX2 register, N = 16 one AVX-512 register (8 and 16 only where compiled for
// x86-64-v3 or v4).
template <int N>
struct Vec {
  typedef float F __attribute__((vector_size(4 * N)));
  typedef int32_t I __attribute__((vector_size(4 * N)));
  typedef uint16_t U __attribute__((vector_size(2 * N)));
};

// x in every lane, as a broadcast (x - +0 is x, -0 included; a lane-by-lane fill compiles to
// one masked broadcast per lane under AVX-512).
template <int N>
DND_INLINE typename Vec<N>::F SplatN(float x) {
  return x - typename Vec<N>::F{};
}
template <int N>
DND_INLINE typename Vec<N>::I SplatNi(int32_t x) {
  return x + typename Vec<N>::I{};
}

// ln(x) for positive normal floats: x = m * 2^e with m in [sqrt(1/2), sqrt(2)), then
// ln(1 + y), y = m - 1, by the Cephes single-precision minimax polynomial.
template <int N>
DND_INLINE typename Vec<N>::F LogN(typename Vec<N>::F x) {
  typedef typename Vec<N>::F F;
  typedef typename Vec<N>::I I;
  const I bits = (I)x;
  I exponent = ((bits >> 23) & SplatNi<N>(0xff)) - SplatNi<N>(127);
  F m = (F)((bits & SplatNi<N>(0x007fffff)) | SplatNi<N>(0x3f800000));  // [1, 2)
  const I big = m > SplatN<N>(1.41421356237f);
  m = (F)(((I)(m * SplatN<N>(0.5f)) & big) | ((I)m & ~big));
  exponent = exponent - big;  // big is -1 where true
  const F y = m - SplatN<N>(1.0f);
  const F z = y * y;
  F p = SplatN<N>(7.0376836292e-2f);
  p = p * y + SplatN<N>(-1.1514610310e-1f);
  p = p * y + SplatN<N>(1.1676998740e-1f);
  p = p * y + SplatN<N>(-1.2420140846e-1f);
  p = p * y + SplatN<N>(1.4249322787e-1f);
  p = p * y + SplatN<N>(-1.6668057665e-1f);
  p = p * y + SplatN<N>(2.0000714765e-1f);
  p = p * y + SplatN<N>(-2.4999993993e-1f);
  p = p * y + SplatN<N>(3.3333331174e-1f);
  const F e = __builtin_convertvector(exponent, F);
  F r = y * z * p - SplatN<N>(0.5f) * z;
  r = r + e * SplatN<N>(-2.12194440e-4f);
  return y + r + e * SplatN<N>(0.693359375f);
}

// delta masks: -1 where max(d, g) < 1.25^k * min(d, g), k = 1, 2, 3, decided exactly for float
// d and g, so that a ratio of exactly 1.25^k is never counted and float rounding of a ratio
// cannot move a near-tie across the threshold. With hi = max, lo = min and 1.25^k = num / den
// (5/4, 25/16, 125/64) the sign of den * hi - num * lo is computed without rounding error:
// den * hi is exact (a power of two); lo = lo_h + lo_l with lo_h its top 12 significant bits
// (a bit mask, exact) and lo_l the rest (exact), so num * lo_h and num * lo_l (<= 19 bits) are
// exact; t = den * hi - num * lo_h is exact when the two are within a factor 2 (Sterbenz) and
// otherwise far from 0 with the right sign; and t - num * lo_l rounds to a number of the sign
// of the exact result (0 only for an exact tie). Fused multiply-adds change nothing here, as
// every product is exact.
template <int N>
DND_INLINE void DeltaMasks(typename Vec<N>::F d, typename Vec<N>::F g,
                           typename Vec<N>::I (&masks)[3]) {
  typedef typename Vec<N>::F F;
  typedef typename Vec<N>::I I;
  const I d_above = d > g;
  const F hi = (F)(((I)d & d_above) | ((I)g & ~d_above));
  const F lo = (F)(((I)g & d_above) | ((I)d & ~d_above));
  const F lo_h = (F)((I)lo & SplatNi<N>(static_cast<int32_t>(0xfffff000u)));
  const F lo_l = lo - lo_h;
  const float num[3] = {5.0f, 25.0f, 125.0f};
  const float den[3] = {4.0f, 16.0f, 64.0f};
  for (int k = 0; k < 3; ++k) {
    const F t = hi * SplatN<N>(den[k]) - lo_h * SplatN<N>(num[k]);
    masks[k] = (t - lo_l * SplatN<N>(num[k])) < SplatN<N>(0.0f);
  }
}

// Lanes [kFirst, kFirst + N) of a vector, as a vector of N lanes: a register shuffle (a copy
// through memory would stall on forwarding the upper half of a store).
template <int kFirst, typename V, int... kLane>
DND_INLINE auto LanesOf(V v, std::integer_sequence<int, kLane...>) {
  return __builtin_shufflevector(v, v, (kFirst + kLane)...);
}
template <int kFirst, int N, typename V>
DND_INLINE auto Lanes(V v) {
  return LanesOf<kFirst>(v, std::make_integer_sequence<int, N>());
}

// True when any lane of a mask is set: the halves are ORed down to two lanes (a few vector
// instructions; moving every word of 16 lanes out costs more than a term).
template <int M>
DND_INLINE bool AnyLane(typename Vec<M>::I mask) {
  if constexpr (M > 2) {
    return AnyLane<M / 2>(Lanes<0, M / 2>(mask) | Lanes<M / 2, M / 2>(mask));
  } else {
    int64_t word;
    std::memcpy(&word, &mask, sizeof(word));
    return word != 0;
  }
}

// The per-pixel values of M pixels: terms, delta masks, region masks (-1 where set) and the
// ground truth as read.
template <int M>
struct PixelTerms {
  typename Vec<M>::F terms[kTerms];
  typename Vec<M>::I delta[3];
  typename Vec<M>::I fm, bm, valid;
  typename Vec<M>::F g_read;
};

// Ground-truth validity, invalid-prediction handling (counted into `invalid`), clipping, region
// split (mask > 0: F, else B; `mrow` may be null) and every term of M pixels. Invalid pixels
// are computed as d = g = 1 and masked out.
template <int M>
DND_INLINE PixelTerms<M> ComputeTerms(const float* grow, const float* prow,
                                      const uint16_t* mrow, const RowParams& p,
                                      int64_t (&invalid)[3]) {
  typedef typename Vec<M>::F F;
  typedef typename Vec<M>::I I;
  typedef typename Vec<M>::U U;
  PixelTerms<M> t;
  const F one = SplatN<M>(1.0f);
  const I zero_i = SplatNi<M>(0);
  F g, d;
  std::memcpy(&g, grow, sizeof(F));
  std::memcpy(&d, prow, sizeof(F));
  t.g_read = g;
  I valid = (g >= SplatN<M>(p.gmin)) & (g <= SplatN<M>(p.gmax));
  const I bad = valid & ~((d > SplatN<M>(0.0f)) & (d <= SplatN<M>(FLT_MAX)));
  if (AnyLane<M>(bad)) {  // rare: count and apply the policy lane by lane
    float dl[M];
    int32_t vl[M];
    std::memcpy(dl, &d, sizeof(d));
    std::memcpy(vl, &valid, sizeof(valid));
    for (int l = 0; l < M; ++l) {
      if (vl[l] == 0 || (dl[l] > 0.0f && dl[l] <= FLT_MAX)) continue;
      if (std::isnan(dl[l])) {
        ++invalid[0];
      } else if (std::isinf(dl[l])) {
        ++invalid[1];
      } else {
        ++invalid[2];
      }
      if (p.exclude) {
        vl[l] = 0;
      } else {
        dl[l] = dl[l] > 0.0f ? p.cmax : p.cmin;  // +inf -> max; NaN, <= 0, -inf -> min
      }
    }
    std::memcpy(&d, dl, sizeof(d));
    std::memcpy(&valid, vl, sizeof(valid));
  }
  if (p.clip) {
    const I below = d<SplatN<M>(p.lo), above = d> SplatN<M>(p.hi);
    d = (F)(((I)SplatN<M>(p.lo) & below) | ((I)d & ~below));
    d = (F)(((I)SplatN<M>(p.hi) & above) | ((I)d & ~above));
  }
  g = (F)(((I)g & valid) | ((I)one & ~valid));
  d = (F)(((I)d & valid) | ((I)one & ~valid));
  t.valid = valid;
  t.fm = zero_i;
  if (mrow != nullptr) {
    U mu;
    std::memcpy(&mu, mrow, sizeof(U));
    t.fm = valid & (__builtin_convertvector(mu, I) != zero_i);
  }
  t.bm = valid & ~t.fm;
  const F diff = d - g;
  const F rel = diff * (one / g);  // (d - g) / g
  const F ratio = one + rel;       // d / g
  const F inv = rel / d;           // 1/g - 1/d (sign irrelevant: |.| and ^2)
  const F e = LogN<M>(ratio);
  const I abs_mask = SplatNi<M>(0x7fffffff);
  t.terms[0] = (F)((I)rel & abs_mask);
  t.terms[1] = rel * diff;
  t.terms[2] = rel * rel;
  t.terms[3] = diff * diff;
  t.terms[4] = e * e;
  t.terms[5] = e;
  t.terms[6] = (F)((I)e & abs_mask);
  t.terms[7] = (F)((I)diff & abs_mask);
  t.terms[8] = (F)((I)inv & abs_mask);
  t.terms[9] = inv * inv;
  DeltaMasks<M>(d, g, t.delta);
  return t;
}

// sums[k] += ((0 + v[k][0]) + v[k][1]) + ... + v[k][7] in double for k = 0..7, the additions
// of the scalar loop in the same order, eight terms at a time: the 8x8 floats are transposed
// so that vector c[l] holds lane l of every term.
DND_INLINE void AddLanesInOrder8(const typename Vec<8>::F* v, double* sums) {
  typedef typename Vec<8>::F F;
  typedef double D __attribute__((vector_size(64)));
  F t[8], u[8], c[8];
  for (int i = 0; i < 8; i += 2) {  // t[i] = v[i][0] v[i+1][0] v[i][1] v[i+1][1] (and 4..5)
    t[i] = __builtin_shufflevector(v[i], v[i + 1], 0, 8, 1, 9, 4, 12, 5, 13);
    t[i + 1] = __builtin_shufflevector(v[i], v[i + 1], 2, 10, 3, 11, 6, 14, 7, 15);
  }
  for (int i = 0; i < 8; i += 4) {  // u[i + j] = lanes j and 4 + j of v[i..i+3]
    u[i] = __builtin_shufflevector(t[i], t[i + 2], 0, 1, 8, 9, 4, 5, 12, 13);
    u[i + 1] = __builtin_shufflevector(t[i], t[i + 2], 2, 3, 10, 11, 6, 7, 14, 15);
    u[i + 2] = __builtin_shufflevector(t[i + 1], t[i + 3], 0, 1, 8, 9, 4, 5, 12, 13);
    u[i + 3] = __builtin_shufflevector(t[i + 1], t[i + 3], 2, 3, 10, 11, 6, 7, 14, 15);
  }
  for (int j = 0; j < 4; ++j) {
    c[j] = __builtin_shufflevector(u[j], u[4 + j], 0, 1, 2, 3, 8, 9, 10, 11);
    c[4 + j] = __builtin_shufflevector(u[j], u[4 + j], 4, 5, 6, 7, 12, 13, 14, 15);
  }
  D total = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int l = 0; l < 8; ++l) total += __builtin_convertvector(c[l], D);
  D s;
  std::memcpy(&s, sums, sizeof(s));
  s += total;
  std::memcpy(sums, &s, sizeof(s));
}

// The lane partial sums of one set of regions (the image, or one depth bin): float partials of
// N lanes, added to double sums every kBlock vectors, and exact counts in M lanes. A region
// without a pixel in a vector is not touched: that only leaves out additions of +0 (a partial
// that starts at +0 never becomes -0), so the sums are bit for bit those of adding every lane.
template <int N, int M>
struct Partials {
  typename Vec<N>::F part[2][kTerms];
  typename Vec<M>::I count[2][kCounts];  // masks are -1, so they are subtracted
  bool touched[2];

  DND_INLINE void Reset() {
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < kTerms; ++k) part[r][k] = SplatN<N>(0.0f);
      for (int k = 0; k < kCounts; ++k) count[r][k] = SplatNi<M>(0);
      touched[r] = false;
    }
  }

  // Counts the pixels of masks `fm` (F) and `bm` (B) and their delta hits.
  DND_INLINE void AddCounts(const PixelTerms<M>& t, typename Vec<M>::I fm,
                            typename Vec<M>::I bm) {
    count[0][0] -= fm;
    count[1][0] -= bm;
    for (int k = 0; k < 3; ++k) {
      count[0][1 + k] -= t.delta[k] & fm;
      count[1][1 + k] -= t.delta[k] & bm;
    }
  }

  // Adds lanes [kFirst, kFirst + N) of the terms under masks `fm` and `bm` (`any_f`, `any_b`:
  // whether the M-lane masks have a lane set).
  template <int kFirst>
  DND_INLINE void AddLanes(const PixelTerms<M>& t, typename Vec<M>::I fm, typename Vec<M>::I bm,
                           bool any_f, bool any_b) {
    typedef typename Vec<N>::F F;
    typedef typename Vec<N>::I I;
    const bool any[2] = {any_f, any_b};
    const I masks[2] = {Lanes<kFirst, N>(fm), Lanes<kFirst, N>(bm)};
    for (int r = 0; r < 2; ++r) {
      if (!any[r]) continue;
      touched[r] = true;
      for (int k = 0; k < kTerms; ++k) {
        const F term = Lanes<kFirst, N>(t.terms[k]);
        if constexpr (M == 16) {  // one masked addition under AVX-512
          part[r][k] = masks[r] != 0 ? part[r][k] + term : part[r][k];
        } else {
          part[r][k] += (F)((I)term & masks[r]);
        }
      }
    }
  }

  // Adds the lane partials of the touched regions to `out` (lanes in order) and resets them.
  DND_INLINE void Flush(RowSums* out) {
    for (int r = 0; r < 2; ++r) {
      if (!touched[r]) continue;
      int k = 0;
      if constexpr (N == 8) {
        AddLanesInOrder8(part[r], out->sums[r]);
        k = 8;
      }
      for (; k < kTerms; ++k) {
        double total = 0;
        for (int l = 0; l < N; ++l) total += static_cast<double>(part[r][k][l]);
        out->sums[r][k] += total;
      }
      for (k = 0; k < kTerms; ++k) part[r][k] = SplatN<N>(0.0f);
      touched[r] = false;
    }
  }

  // Flushes, and adds the counts to `out`.
  DND_INLINE void Finish(RowSums* out) {
    Flush(out);
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < kCounts; ++k) {
        int64_t total = 0;
        for (int l = 0; l < M; ++l) total += count[r][k][l];
        out->counts[r][k] += total;
      }
    }
  }
};

// One fused pass over pixels [x0, x1) of a row (x1 - x0 a multiple of N), computed M pixels at
// a time (M = N or 2N) and summed N lanes at a time, in pixel order, so that M changes no bit.
//
// With bins (kBins), each bin's sums are those this pass gives on ground truth that is NaN
// outside the bin, bit for bit: the same terms in the same lanes and blocks; vectors without
// a pixel of the bin only leave out additions of +0.
template <int N, int M, bool kBins>
class RowPass {
 public:
  DND_INLINE RowPass(const RowParams& p, RowSums* sums, int64_t (&invalid)[3],
                     const RowBins& bins)
      : p_(p), sums_(sums), invalid_(invalid), bins_(bins) {
    whole_.Reset();
    if constexpr (kBins) {
      for (int b = 0; b < bins_.num; ++b) bin_[b].Reset();
    }
  }

  DND_INLINE void Run(const float* grow, const float* prow, const uint16_t* mrow, int x0,
                      int x1) {
    int x = x0;
    for (; x + M <= x1; x += M) {
      Step<M / N>(grow + x, prow + x, mrow != nullptr ? mrow + x : nullptr);
    }
    if constexpr (M != N) {
      if (x < x1) {  // one vector of N pixels left, padded to M with "no ground truth"
        float g[M], d[M];
        uint16_t m[M] = {};
        for (int l = 0; l < M; ++l) {
          g[l] = std::numeric_limits<float>::quiet_NaN();
          d[l] = 1.0f;
        }
        std::memcpy(g, grow + x, N * sizeof(float));
        std::memcpy(d, prow + x, N * sizeof(float));
        if (mrow != nullptr) std::memcpy(m, mrow + x, N * sizeof(uint16_t));
        Step<1>(g, d, mrow != nullptr ? m : nullptr);
      }
    }
    whole_.Finish(sums_);
    if constexpr (kBins) {
      for (int b = 0; b < bins_.num; ++b) bin_[b].Finish(&bins_.sums[b]);
    }
  }

 private:
  typedef typename Vec<M>::I IM;

  // M pixels, of which the first kVectors * N are summed.
  template <int kVectors>
  DND_INLINE void Step(const float* grow, const float* prow, const uint16_t* mrow) {
    const PixelTerms<M> t = ComputeTerms<M>(grow, prow, mrow, p_, invalid_);
    whole_.AddCounts(t, t.fm, t.bm);
    any_f_ = AnyLane<M>(t.fm);
    any_b_ = AnyLane<M>(t.bm);
    if constexpr (kBins) {
      for (int b = 0; b < bins_.num; ++b) {
        const IM in_bin = t.valid & (t.g_read >= SplatN<M>(bins_.lo[b])) &
                          (t.g_read < SplatN<M>(bins_.hi[b]));
        bin_any_f_[b] = bin_any_b_[b] = false;
        if (!AnyLane<M>(in_bin)) continue;
        bin_fm_[b] = t.fm & in_bin;
        bin_bm_[b] = t.bm & in_bin;
        bin_any_f_[b] = AnyLane<M>(bin_fm_[b]);
        bin_any_b_[b] = AnyLane<M>(bin_bm_[b]);
        bin_[b].AddCounts(t, bin_fm_[b], bin_bm_[b]);
      }
    }
    SumLanes<0>(t);
    if constexpr (kVectors == 2) SumLanes<N>(t);
  }

  // Adds lanes [kFirst, kFirst + N) of the step's terms to the partials, and every kBlock
  // vectors the partials to the double sums.
  template <int kFirst>
  DND_INLINE void SumLanes(const PixelTerms<M>& t) {
    whole_.template AddLanes<kFirst>(t, t.fm, t.bm, any_f_, any_b_);
    if constexpr (kBins) {
      for (int b = 0; b < bins_.num; ++b) {
        if (bin_any_f_[b] || bin_any_b_[b]) {
          bin_[b].template AddLanes<kFirst>(t, bin_fm_[b], bin_bm_[b], bin_any_f_[b],
                                            bin_any_b_[b]);
        }
      }
    }
    if (++in_block_ == kBlock) {
      whole_.Flush(sums_);
      if constexpr (kBins) {
        for (int b = 0; b < bins_.num; ++b) bin_[b].Flush(&bins_.sums[b]);
      }
      in_block_ = 0;
    }
  }

  const RowParams& p_;
  RowSums* sums_;
  int64_t (&invalid_)[3];
  const RowBins& bins_;
  Partials<N, M> whole_;
  Partials<N, M> bin_[kBins ? kMaxFusedDepthBins : 1];
  int in_block_ = 0;
  // The step's regions: whether F and B have a pixel; per bin, its masks and the same.
  bool any_f_ = false, any_b_ = false;
  IM bin_fm_[kBins ? kMaxFusedDepthBins : 1], bin_bm_[kBins ? kMaxFusedDepthBins : 1];
  bool bin_any_f_[kBins ? kMaxFusedDepthBins : 1] = {};
  bool bin_any_b_[kBins ? kMaxFusedDepthBins : 1] = {};
};

// One row of the fused pass: sums of N lanes computed M pixels at a time; `bins` null: no bins.
template <int N, int M>
void ProcessRow(const float* grow, const float* prow, const uint16_t* mrow, int x0, int x1,
                const RowParams& p, RowSums* sums, int64_t (&invalid)[3], const RowBins* bins) {
  if (bins == nullptr) {
    const RowBins none{};
    RowPass<N, M, false>(p, sums, invalid, none).Run(grow, prow, mrow, x0, x1);
  } else {
    RowPass<N, M, true>(p, sums, invalid, *bins).Run(grow, prow, mrow, x0, x1);
  }
}
