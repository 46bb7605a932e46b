// roft/raft/internal/packed_conv.hpp — convolution as a register-blocked AVX-512 GEMM with the
// im2col step fused into the packing of the right-hand side. Not part of the public API.
//
// y[M, N] = W[M, K] * cols[K, N] + b, N = Ho*Wo, K = Cin*kh*kw. The weights are packed once into
// panels of kMR rows, k-major ([panel][k][kMR], zero rows past M). The output is computed in
// column panels of kNR = 32 pixels (two zmm registers): each thread packs the [K, kNR] block of
// cols for its panel straight from the input tensor (im2col never exists as a whole), then runs a
// kMR x kNR micro-kernel over all K for every weight panel, with bias and activation applied on
// the way out. A 1x1 stride-1 convolution skips the packing and reads its input rows directly.
// Every output element is one thread's sequential sum over k, so results do not
// depend on the thread count.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>
#endif
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/internal/aligned_allocator.hpp"
#include "roft/core/tensor.hpp"
#include "roft/raft/layers/activation.hpp"

namespace roft::raft::internal {

inline constexpr int kMR = 12;  ///< weight rows per micro-kernel (12 x 2 accumulators)
inline constexpr int kNR = 32;  ///< output pixels per micro-kernel (2 x 16 floats)

using FloatBuffer = std::vector<float, roft::internal::AlignedAllocator<float>>;

/// W [M, K] (row-major) packed into ceil(M / kMR) panels of [K][kMR].
struct PackedWeights {
  int M = 0, K = 0;
  FloatBuffer data;
  void pack(const float* w, int m, int k) {
    M = m;
    K = k;
    const int panels = (M + kMR - 1) / kMR;
    data.assign(static_cast<std::size_t>(panels) * K * kMR, 0.0f);
    for (int p = 0; p < panels; ++p)
      for (int r = 0; r < kMR && p * kMR + r < M; ++r) {
        const float* src = w + static_cast<std::ptrdiff_t>(p * kMR + r) * K;
        float* dst = data.data() + static_cast<std::ptrdiff_t>(p) * K * kMR + r;
        for (int kk = 0; kk < K; ++kk) dst[static_cast<std::ptrdiff_t>(kk) * kMR] = src[kk];
      }
  }
};

/// Convolution geometry needed by the packer.
struct ConvGeometry {
  int in, kh, kw, stride, pad_h, pad_w;
};

/// o[i] = row[ix0 + i*stride] (0 outside [0, W)) for i < len. Stride 2 on AVX-512: two masked loads
/// (out-of-row lanes read as zero and are never touched) and one even-lane permute per 16 outputs.
inline void pack_strided(const float* row, int W, int ix0, int stride, int len, float* o) {
#if defined(__AVX512F__)
  if (stride == 2) {
    const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    for (int i = 0; i < len; i += 16) {
      const int n = std::min(16, len - i), ix = ix0 + 2 * i;
      const int lo = std::clamp(-ix, 0, 32), hi = std::clamp(std::min(W - ix, 2 * n - 1), lo, 32);
      const uint32_t bits = static_cast<uint32_t>((uint64_t{1} << hi) - (uint64_t{1} << lo));
      const __m512 a = _mm512_maskz_loadu_ps(static_cast<__mmask16>(bits & 0xFFFF), row + ix);
      const __m512 b = _mm512_maskz_loadu_ps(static_cast<__mmask16>(bits >> 16), row + ix + 16);
      _mm512_mask_storeu_ps(o + i, static_cast<__mmask16>((1u << n) - 1), _mm512_permutex2var_ps(a, even, b));
    }
    return;
  }
#endif
  for (int i = 0; i < len; ++i) {
    const int ix = ix0 + i * stride;
    o[i] = (ix >= 0 && ix < W) ? row[ix] : 0.0f;
  }
}

/// Packs columns [n0, n0 + kNR) of the im2col matrix of `x` into `dst` ([K][kNR], zeros past N).
inline void pack_cols(const ConvGeometry& g, const Tensor& x, int Ho, int Wo, int n0, float* dst) {
  const int H = x.height(), W = x.width();
  const int N = Ho * Wo;
  const int ncols = std::min(kNR, N - n0);
  const int K = g.in * g.kh * g.kw;
  if (g.kh == 1 && g.kw == 1 && g.stride == 1 && g.pad_h == 0 && g.pad_w == 0) {
    for (int k = 0; k < K; ++k) {
      float* d = dst + static_cast<std::ptrdiff_t>(k) * kNR;
      std::memcpy(d, x.channel(k) + n0, sizeof(float) * ncols);
      std::fill(d + ncols, d + kNR, 0.0f);
    }
    return;
  }
  // Runs of panel columns that share an output row: (oy, first ox, first column, length).
  struct Run {
    int oy, ox, col, len;
  };
  Run runs[kNR];
  int nruns = 0;
  for (int c = 0; c < ncols;) {
    const int n = n0 + c, oy = n / Wo, ox = n % Wo;
    const int len = std::min(ncols - c, Wo - ox);
    runs[nruns++] = {oy, ox, c, len};
    c += len;
  }
  float* d = dst;
  for (int ci = 0; ci < g.in; ++ci) {
    const float* src = x.channel(ci);
    for (int ky = 0; ky < g.kh; ++ky)
      for (int kx = 0; kx < g.kw; ++kx, d += kNR) {
        std::fill(d + ncols, d + kNR, 0.0f);
        for (int r = 0; r < nruns; ++r) {
          const Run& run = runs[r];
          float* o = d + run.col;
          const int iy = run.oy * g.stride - g.pad_h + ky;
          if (iy < 0 || iy >= H) {
            std::fill(o, o + run.len, 0.0f);
            continue;
          }
          const float* row = src + static_cast<std::ptrdiff_t>(iy) * W;
          const int ix0 = run.ox * g.stride - g.pad_w + kx;
          // (Stride-1 kxk convolutions take direct_conv, not this packer; pack_strided covers any stride.)
          pack_strided(row, W, ix0, g.stride, run.len, o);
        }
      }
  }
}

#if defined(__AVX512F__)
/// Where the micro-kernel finds row k of its right-hand block B.
enum class BRows {
  Packed,   ///< B + k * kNR: a packed block (aligned, zero past ncols)
  Strided,  ///< B + k * ldb: the caller's matrix rows (unaligned; prefetched, as K separate streams)
  Offsets,  ///< B + off[k]: rows of a padded input (unaligned)
};

/// acc[r] += A[k][r] * B_k[0 : 16 kNV] over k, for kMR rows of A; then rows [0, rows) of y =
/// act(acc + bias), columns [0, ncols). kNV = 2: 32 columns (24 accumulators); kNV = 1: up to 16
/// columns (narrow tail panels: half the work instead of masked-off lanes). Lanes past ncols of
/// unpacked B are never read.
template <int kNV, BRows kRows>
inline void micro_kernel(int K, const float* A, const float* B, std::ptrdiff_t ldb, const int* off, const float* bias,
                         int rows, int ncols, float* y, std::ptrdiff_t ldy, Activation act) {
  __m512 c[kNV][kMR];
#pragma GCC unroll 12
  for (int r = 0; r < kMR; ++r)
    for (int v = 0; v < kNV; ++v) c[v][r] = _mm512_setzero_ps();
  __mmask16 m[kNV];
  for (int v = 0; v < kNV; ++v) m[v] = static_cast<__mmask16>((1u << std::clamp(ncols - 16 * v, 0, 16)) - 1);
  for (int k = 0; k < K; ++k) {
    __m512 bv[kNV];
    if constexpr (kRows == BRows::Packed) {
      const float* b = B + static_cast<std::ptrdiff_t>(k) * kNR;
      for (int v = 0; v < kNV; ++v) bv[v] = _mm512_load_ps(b + 16 * v);
    } else {
      const float* b = kRows == BRows::Strided ? B + static_cast<std::ptrdiff_t>(k) * ldb : B + off[k];
      if constexpr (kRows == BRows::Strided) {
        _mm_prefetch(reinterpret_cast<const char*>(b + 4 * kNR), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char*>(b + 4 * kNR + 16), _MM_HINT_T0);
      }
      for (int v = 0; v < kNV; ++v) bv[v] = _mm512_maskz_loadu_ps(m[v], b + 16 * v);
    }
    const float* a = A + static_cast<std::ptrdiff_t>(k) * kMR;
#pragma GCC unroll 12
    for (int r = 0; r < kMR; ++r) {
      const __m512 av = _mm512_set1_ps(a[r]);
      for (int v = 0; v < kNV; ++v) c[v][r] = _mm512_fmadd_ps(av, bv[v], c[v][r]);
    }
  }
  const __m512 zero = _mm512_setzero_ps();
  // Unrolled over all kMR rows (constant indices keep the accumulators in registers).
#pragma GCC unroll 12
  for (int r = 0; r < kMR; ++r) {
    if (r >= rows) break;
    const __m512 bias_r = _mm512_set1_ps(bias[r]);
    float* out = y + r * ldy;
    for (int v = 0; v < kNV; ++v) {
      __m512 x = _mm512_add_ps(c[v][r], bias_r);
      if (act == Activation::ReLU) x = _mm512_max_ps(x, zero);
      _mm512_mask_storeu_ps(out + 16 * v, m[v], x);
    }
    if (act == Activation::Tanh || act == Activation::Sigmoid) apply_activation(act, out, ncols);
  }
}

/// micro_kernel with the column count chosen at run time (the 16-column kernel for narrow panels).
template <BRows kRows>
inline void micro_kernel_any(int K, const float* A, const float* B, std::ptrdiff_t ldb, const int* off,
                             const float* bias, int rows, int ncols, float* y, std::ptrdiff_t ldy, Activation act) {
  if (ncols > 16)
    micro_kernel<2, kRows>(K, A, B, ldb, off, bias, rows, ncols, y, ldy, act);
  else
    micro_kernel<1, kRows>(K, A, B, ldb, off, bias, rows, ncols, y, ldy, act);
}
#endif

/// A zero-bordered copy of a convolution input, kept between calls (the border is written once per
/// shape), so that a stride-1 convolution can read its im2col rows in place. Layout [Hp][C][Wp]
/// (row-interleaved): the rows one output row needs, across all channels, are a few contiguous
/// blocks rather than C * kh scattered pages.
struct PaddedInput {
  int c = 0, h = 0, w = 0, ph = 0, pw = 0;
  FloatBuffer data;
  int hp() const { return h + 2 * ph; }
  int wp() const { return w + 2 * pw; }
  float* at(int yp, int ci) { return data.data() + (static_cast<std::ptrdiff_t>(yp) * c + ci) * wp(); }
  void assign(const Tensor& x, int pad_h, int pad_w) {
    if (x.channels() != c || x.height() != h || x.width() != w || pad_h != ph || pad_w != pw) {
      c = x.channels(), h = x.height(), w = x.width(), ph = pad_h, pw = pad_w;
      data.assign(static_cast<std::size_t>(c) * hp() * wp() + 2 * kNR, 0.0f);  // slack: loads past the end
    }
#pragma omp parallel for schedule(static)
    for (int y = 0; y < h; ++y)
      for (int ci = 0; ci < c; ++ci)
        std::memcpy(at(y + ph, ci) + pw, x.channel(ci) + static_cast<std::ptrdiff_t>(y) * w, sizeof(float) * w);
  }
};

/// Stride-1 convolution reading a PaddedInput in place (no packing): output row oy, columns
/// [ox, ox + kNR) of channel m accumulate W[m, k] * xp[ci, oy + ky, ox + kx : ...] over k = (ci, ky, kx).
/// Panels follow the output rows (ceil(Wo / kNR) per row). `offsets` caches the per-k offsets.
inline void direct_conv(const ConvGeometry& g, const PackedWeights& w, const float* bias, const PaddedInput& xp,
                        Tensor& y, Activation act, std::vector<int>& offsets) {
#if defined(__AVX512F__)
  const int Ho = y.height(), Wo = y.width(), M = w.M, K = w.K, Wp = xp.wp();
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(xp.c) * Wp;  // one padded row of all channels
  offsets.resize(K);
  for (int ci = 0, k = 0; ci < g.in; ++ci)
    for (int ky = 0; ky < g.kh; ++ky)
      for (int kx = 0; kx < g.kw; ++kx, ++k)
        offsets[k] = static_cast<int>((ky + xp.ph - g.pad_h) * row + ci * Wp + (kx + xp.pw - g.pad_w));
  const int per_row = (Wo + kNR - 1) / kNR;
  const std::ptrdiff_t ldy = static_cast<std::ptrdiff_t>(Ho) * Wo;
#pragma omp parallel for schedule(static)
  for (int p = 0; p < Ho * per_row; ++p) {
    const int oy = p / per_row, ox = (p % per_row) * kNR;
    const int ncols = std::min(kNR, Wo - ox);
    const float* base = xp.data.data() + static_cast<std::ptrdiff_t>(oy) * row + ox;
    for (int mp = 0; mp * kMR < M; ++mp) {
      const int rows = std::min(kMR, M - mp * kMR);
      const float* A = w.data.data() + static_cast<std::ptrdiff_t>(mp) * K * kMR;
      float* out = y.data() + static_cast<std::ptrdiff_t>(mp) * kMR * ldy + static_cast<std::ptrdiff_t>(oy) * Wo + ox;
      micro_kernel_any<BRows::Offsets>(K, A, base, 0, offsets.data(), bias + mp * kMR, rows, ncols, out, ldy, act);
    }
  }
#else
  (void)g, (void)w, (void)bias, (void)xp, (void)y, (void)act, (void)offsets;
  throw Error("roft: this AVX-512 kernel was called in a build without AVX-512");
#endif
}

/// y = act(W * im2col(x) + bias), y already shaped [M, Ho, Wo]. `scratch` grows to hold one
/// [K][kNR] column block per thread.
inline void packed_conv(const ConvGeometry& g, const PackedWeights& w, const float* bias, const Tensor& x, Tensor& y,
                        Activation act, FloatBuffer& scratch) {
#if defined(__AVX512F__)
  const int Ho = y.height(), Wo = y.width(), N = Ho * Wo, M = w.M, K = w.K;
  const int npanels = (N + kNR - 1) / kNR;
  const int threads = omp_get_max_threads();
  const std::size_t block = static_cast<std::size_t>(K) * kNR;
  if (scratch.size() < block * threads) scratch.resize(block * threads);
  const std::ptrdiff_t ldy = N;
  const bool pointwise = g.kh == 1 && g.kw == 1 && g.stride == 1 && g.pad_h == 0 && g.pad_w == 0;
#pragma omp parallel for schedule(static)
  for (int p = 0; p < npanels; ++p) {
    const int n0 = p * kNR;
    const int ncols = std::min(kNR, N - n0);
    float* B = scratch.data() + block * omp_get_thread_num();
    if (!pointwise) pack_cols(g, x, Ho, Wo, n0, B);  // a 1x1 conv reads its input rows directly
    for (int mp = 0; mp * kMR < M; ++mp) {
      const int rows = std::min(kMR, M - mp * kMR);
      const float* A = w.data.data() + static_cast<std::ptrdiff_t>(mp) * K * kMR;
      float* out = y.data() + static_cast<std::ptrdiff_t>(mp) * kMR * ldy + n0;
      if (pointwise)
        micro_kernel_any<BRows::Strided>(K, A, x.data() + n0, N, nullptr, bias + mp * kMR, rows, ncols, out, ldy, act);
      else
        micro_kernel<2, BRows::Packed>(K, A, B, kNR, nullptr, bias + mp * kMR, rows, ncols, out, ldy, act);
    }
  }
#else
  (void)g, (void)w, (void)bias, (void)x, (void)y, (void)act, (void)scratch;
  throw Error("roft: this AVX-512 kernel was called in a build without AVX-512");
#endif
}

/// y[M, N] = act(W * x + bias) for a [K, H, W] input used as a [K, N] matrix (a 1x1 convolution),
/// with the loops the other way round from packed_conv: all of x is packed first, then, per chunk of
/// columns that fits L2, the threads split the rows of y. For M >> K (the correlation volume:
/// M = N = H*W, K = D) this writes y in long row runs instead of scattered 32-column strips. `scratch` grows to K * N (rounded up).
inline void packed_gemm_rows(const PackedWeights& w, const float* bias, const Tensor& x, Tensor& y, Activation act,
                             FloatBuffer& scratch) {
#if defined(__AVX512F__)
  const int N = y.height() * y.width(), M = w.M, K = w.K;
  const int npanels = (N + kNR - 1) / kNR, mpanels = (M + kMR - 1) / kMR;
  const std::size_t block = static_cast<std::size_t>(K) * kNR;
  if (scratch.size() < block * npanels) scratch.resize(block * npanels);
  const ConvGeometry g{K, 1, 1, 1, 0, 0};
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (int p = 0; p < npanels; ++p) pack_cols(g, x, y.height(), y.width(), p * kNR, scratch.data() + block * p);
    // Column chunks whose packed block (chunk * K * kNR floats) stays in L2 while every row panel
    // of W streams past it; each row of y is written in contiguous chunk * kNR runs.
    const int chunk = std::max(1, static_cast<int>((256 * 1024 / sizeof(float)) / block));
    for (int p0 = 0; p0 < npanels; p0 += chunk) {
      const int p1 = std::min(npanels, p0 + chunk);
#pragma omp for schedule(static)
      for (int mp = 0; mp < mpanels; ++mp) {
        const int rows = std::min(kMR, M - mp * kMR);
        for (int p = p0; p < p1; ++p)
          micro_kernel<2, BRows::Packed>(K, w.data.data() + static_cast<std::ptrdiff_t>(mp) * K * kMR,
                                         scratch.data() + block * p, kNR, nullptr, bias + mp * kMR, rows, std::min(kNR, N - p * kNR),
                       y.data() + static_cast<std::ptrdiff_t>(mp) * kMR * N + p * kNR, N, act);
      }
    }
  }
#else
  (void)w, (void)bias, (void)x, (void)y, (void)act, (void)scratch;
  throw Error("roft: this AVX-512 kernel was called in a build without AVX-512");
#endif
}

/// Whether packed_conv is compiled in (AVX-512 builds).
inline constexpr bool kHavePackedConv =
#if defined(__AVX512F__)
    true;
#else
    false;
#endif

}  // namespace roft::raft::internal
