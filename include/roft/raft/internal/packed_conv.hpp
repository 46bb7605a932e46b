// roft/raft/internal/packed_conv.hpp — convolution as a register-blocked AVX-512 GEMM with the
// im2col step fused into the packing of the right-hand side. Not part of the public API.
//
// y[M, N] = W[M, K] * cols[K, N] + b, N = Ho*Wo, K = Cin*kh*kw. The weights are packed once into
// panels of kMR rows, k-major ([panel][k][kMR], zero rows past M). The output is computed in
// column panels of kNR = 32 pixels (two zmm registers): each thread packs the [K, kNR] block of
// cols for its panel straight from the input tensor (im2col never exists as a whole), then runs a
// kMR x kNR micro-kernel over all K for every weight panel, with bias and activation applied on
// the way out. Every output element is one thread's sequential sum over k, so results do not
// depend on the thread count.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>
#endif
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <vector>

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
  for (int k = 0; k < K; ++k) {
    const int ci = k / (g.kh * g.kw), ky = (k / g.kw) % g.kh, kx = k % g.kw;
    const float* src = x.channel(ci);
    float* d = dst + static_cast<std::ptrdiff_t>(k) * kNR;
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
      if (g.stride == 1) {
        const int ix0 = run.ox - g.pad_w + kx;  // input column of the run's first output
        const int lo = std::clamp(-ix0, 0, run.len), hi = std::clamp(W - ix0, lo, run.len);
        std::fill(o, o + lo, 0.0f);
        std::memcpy(o + lo, row + ix0 + lo, sizeof(float) * (hi - lo));
        std::fill(o + hi, o + run.len, 0.0f);
      } else {
        for (int i = 0; i < run.len; ++i) {
          const int ix = (run.ox + i) * g.stride - g.pad_w + kx;
          o[i] = (ix >= 0 && ix < W) ? row[ix] : 0.0f;
        }
      }
    }
  }
}

#if defined(__AVX512F__)
/// acc[r] += A[k][r] * B[k][0:32] over k, for kMR rows; then y rows = act(acc + bias).
inline void micro_kernel(int K, const float* A, const float* B, const float* bias, int rows, int ncols, float* y,
                         std::ptrdiff_t ldy, Activation act) {
  __m512 c0[kMR], c1[kMR];
  for (int r = 0; r < kMR; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
  for (int k = 0; k < K; ++k) {
    const __m512 b0 = _mm512_load_ps(B + static_cast<std::ptrdiff_t>(k) * kNR);
    const __m512 b1 = _mm512_load_ps(B + static_cast<std::ptrdiff_t>(k) * kNR + 16);
    const float* a = A + static_cast<std::ptrdiff_t>(k) * kMR;
#pragma GCC unroll 12
    for (int r = 0; r < kMR; ++r) {
      const __m512 av = _mm512_set1_ps(a[r]);
      c0[r] = _mm512_fmadd_ps(av, b0, c0[r]);
      c1[r] = _mm512_fmadd_ps(av, b1, c1[r]);
    }
  }
  const __mmask16 m0 = ncols >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << ncols) - 1);
  const __mmask16 m1 = ncols >= 32 ? __mmask16(0xFFFF) : ncols <= 16 ? __mmask16(0) : __mmask16((1u << (ncols - 16)) - 1);
  const __m512 zero = _mm512_setzero_ps();
  for (int r = 0; r < rows; ++r) {
    const __m512 bv = _mm512_set1_ps(bias[r]);
    __m512 v0 = _mm512_add_ps(c0[r], bv), v1 = _mm512_add_ps(c1[r], bv);
    if (act == Activation::ReLU) {
      v0 = _mm512_max_ps(v0, zero);
      v1 = _mm512_max_ps(v1, zero);
    }
    float* out = y + r * ldy;
    _mm512_mask_storeu_ps(out, m0, v0);
    _mm512_mask_storeu_ps(out + 16, m1, v1);
    if (act == Activation::Tanh || act == Activation::Sigmoid) apply_activation(act, out, ncols);
  }
}
#endif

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
#pragma omp parallel for schedule(static)
  for (int p = 0; p < npanels; ++p) {
    float* B = scratch.data() + block * omp_get_thread_num();
    const int n0 = p * kNR;
    pack_cols(g, x, Ho, Wo, n0, B);
    const int ncols = std::min(kNR, N - n0);
    for (int mp = 0; mp * kMR < M; ++mp) {
      const int rows = std::min(kMR, M - mp * kMR);
      micro_kernel(K, w.data.data() + static_cast<std::ptrdiff_t>(mp) * K * kMR, B, bias + mp * kMR, rows, ncols,
                   y.data() + static_cast<std::ptrdiff_t>(mp) * kMR * ldy + n0, ldy, act);
    }
  }
#else
  (void)g, (void)w, (void)bias, (void)x, (void)y, (void)act, (void)scratch;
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
          micro_kernel(K, w.data.data() + static_cast<std::ptrdiff_t>(mp) * K * kMR, scratch.data() + block * p,
                       bias + mp * kMR, rows, std::min(kNR, N - p * kNR),
                       y.data() + static_cast<std::ptrdiff_t>(mp) * kMR * N + p * kNR, N, act);
      }
    }
  }
#else
  (void)w, (void)bias, (void)x, (void)y, (void)act, (void)scratch;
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
