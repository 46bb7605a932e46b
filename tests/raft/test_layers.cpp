// RAFT's building blocks against direct, loop-by-loop definitions (independent of the GEMM
// formulation): convolution for every kernel shape and stride RAFT uses, instance norm, batch-norm
// folding, correlation lookup (its channel order and borders), upsampling, padding, determinism.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "../test_support.hpp"
#include "roft/raft/corr.hpp"
#include "roft/raft/corr_on_demand.hpp"
#include "roft/raft/layers/conv_norm.hpp"
#include "roft/raft/model.hpp"
#include "roft/raft/padder.hpp"
#include "roft/raft/upsample.hpp"

using namespace roft;
using namespace roft::raft;

namespace {
Tensor random_tensor(int c, int h, int w, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  Tensor t(c, h, w);
  for (std::size_t i = 0; i < t.size(); ++i) t.data()[i] = n(rng);
  return t;
}
void randomize(Conv2d& conv, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 0.2f);
  for (Eigen::Index i = 0; i < conv.weight().size(); ++i) conv.weight().data()[i] = n(rng);
  for (Eigen::Index i = 0; i < conv.bias().size(); ++i) conv.bias()[i] = n(rng);
}
/// Direct definition of torch.nn.Conv2d (zero padding), accumulated in double.
Tensor conv_direct(const Conv2d& conv, const Tensor& x) {
  const ConvSpec& s = conv.spec();
  const int Ho = s.out_h(x.height()), Wo = s.out_w(x.width());
  Tensor y(s.out, Ho, Wo);
  for (int o = 0; o < s.out; ++o)
    for (int oy = 0; oy < Ho; ++oy)
      for (int ox = 0; ox < Wo; ++ox) {
        double acc = conv.bias()[o];
        for (int c = 0; c < s.in; ++c)
          for (int ky = 0; ky < s.kh; ++ky)
            for (int kx = 0; kx < s.kw; ++kx) {
              const int iy = oy * s.stride - s.pad_h + ky, ix = ox * s.stride - s.pad_w + kx;
              if (iy < 0 || iy >= x.height() || ix < 0 || ix >= x.width()) continue;
              acc += static_cast<double>(conv.weight()(o, (c * s.kh + ky) * s.kw + kx)) * x(c, iy, ix);
            }
        y(o, oy, ox) = static_cast<float>(acc);
      }
  return y;
}
}  // namespace

TEST_SUITE("raft_layers") {
  TEST_CASE("conv2d: every kernel, stride and padding of RAFT, against the direct definition") {
    struct Case {
      int kh, kw, stride;
    };
    const Case cases[] = {{1, 1, 1}, {3, 3, 1}, {7, 7, 1}, {1, 5, 1}, {5, 1, 1}, {7, 7, 2}, {3, 3, 2}, {1, 1, 2}};
    for (const Case& c : cases) {
      for (const auto& hw : {std::pair{9, 13}, std::pair{16, 6}}) {
        const int h = hw.first, w = hw.second;  // not a structured binding: clang 14 cannot capture one (CAPTURE)
        CAPTURE(c.kh);
        CAPTURE(c.kw);
        CAPTURE(c.stride);
        CAPTURE(h);
        const ConvSpec spec = c.kh == 1 && c.kw == 1 && c.stride == 2 ? ConvSpec{5, 7, 1, 1, 2, 0, 0}
                                                                      : ConvSpec::same(5, 7, c.kh, c.kw, c.stride);
        Conv2d conv(spec);
        randomize(conv, 11 + c.kh * 7 + c.kw);
        const Tensor x = random_tensor(5, h, w, 3);
        Tensor y;
        Scratch s;
        conv.forward(x, y, s);
        const test::Diff d = test::diff(y, conv_direct(conv, x));
        CHECK(d.max_abs <= 1e-5 * std::max(1.0, d.ref_max));
      }
    }
  }

  TEST_CASE("conv2d: activations are fused after the bias") {
    Conv2d conv(ConvSpec::same(2, 3, 3, 3));
    randomize(conv, 5);
    const Tensor x = random_tensor(2, 6, 7, 9);
    const Tensor ref = conv_direct(conv, x);
    Scratch s;
    for (Activation a : {Activation::ReLU, Activation::Tanh, Activation::Sigmoid}) {
      Tensor y;
      conv.forward(x, y, s, a);
      for (std::size_t i = 0; i < y.size(); ++i) {
        const double r = ref.data()[i];
        const double e = a == Activation::ReLU ? std::max(r, 0.0) : a == Activation::Tanh ? std::tanh(r) : 1 / (1 + std::exp(-r));
        REQUIRE(std::abs(y.data()[i] - e) <= 1e-5);
      }
    }
  }

  TEST_CASE("conv2d: wrong input channels are an error") {
    Conv2d conv(ConvSpec::same(4, 2, 3, 3));
    Tensor y;
    Scratch s;
    CHECK_THROWS_WITH_AS(conv.forward(Tensor(3, 5, 5), y, s), doctest::Contains("input has 3 channels, expected 4"), Error);
  }

  TEST_CASE("instance norm: zero mean, unit (biased) variance per channel") {
    Tensor x = random_tensor(3, 7, 5, 21);
    for (std::size_t i = 0; i < x.size(); ++i) x.data()[i] = 4.0f * x.data()[i] + 10.0f;
    instance_norm(x);
    for (int c = 0; c < 3; ++c) {
      double m = 0, v = 0;
      for (std::ptrdiff_t i = 0; i < x.plane(); ++i) m += x.channel(c)[i];
      m /= x.plane();
      for (std::ptrdiff_t i = 0; i < x.plane(); ++i) v += (x.channel(c)[i] - m) * (x.channel(c)[i] - m);
      v /= x.plane();
      CHECK(std::abs(m) < 1e-6);
      CHECK(v == doctest::Approx(1.0).epsilon(1e-4));  // var/(var+eps) with var ~ 16
    }
  }

  TEST_CASE("batch norm folded into the conv equals conv followed by batch norm") {
    const ConvSpec spec = ConvSpec::same(3, 4, 3, 3);
    ConvNorm cn(spec, Norm::Batch);
    Conv2d plain(spec);
    randomize(plain, 8);
    std::vector<float> g{1.1f, 0.9f, 1.3f, 0.7f}, b{0.1f, -0.2f, 0.3f, 0.0f}, m{0.5f, -0.5f, 0.2f, 0.0f},
        v{0.8f, 1.2f, 2.0f, 0.5f};
    struct Sink {
      Conv2d& plain;
      std::vector<float>*g, *b, *m, *v;
      void tensor(const std::string& name, const std::vector<int64_t>&, float* dst) {
        auto put = [&](const float* src, std::size_t n) { std::copy(src, src + n, dst); };
        if (name == "c.weight") put(plain.weight().data(), plain.weight().size());
        if (name == "c.bias") put(plain.bias().data(), plain.bias().size());
        if (name == "n.weight") put(g->data(), 4);
        if (name == "n.bias") put(b->data(), 4);
        if (name == "n.running_mean") put(m->data(), 4);
        if (name == "n.running_var") put(v->data(), 4);
      }
    } sink{plain, &g, &b, &m, &v};
    cn.visit(sink, "c", "n");
    cn.finalize();
    const Tensor x = random_tensor(3, 5, 6, 4);
    Tensor y;
    Scratch s;
    cn.forward(x, y, s, Activation::None);
    Tensor ref = conv_direct(plain, x);
    for (int c = 0; c < 4; ++c)
      for (std::ptrdiff_t i = 0; i < ref.plane(); ++i) {
        float& r = ref.channel(c)[i];
        r = (r - m[c]) / std::sqrt(v[c] + 1e-5f) * g[c] + b[c];
      }
    CHECK(test::diff(y, ref).max_abs <= 1e-5);
  }

  TEST_CASE("correlation: pyramid and lookup against the definition, RAFT's channel order") {
    const int D = 6, H = 9, W = 11, r = 2, L = 3;
    const Tensor f1 = random_tensor(D, H, W, 1), f2 = random_tensor(D, H, W, 2);
    AllPairsCorr corr(L, r);
    corr.build(f1, f2);
    // Level maps by definition: dot products / sqrt(D), then 2x2 average pooling (floor).
    auto level_value = [&](int p, int l, int y, int x) {
      const int s = 1 << l;
      double acc = 0;
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx)
          for (int c = 0; c < D; ++c)
            acc += double(f1.channel(c)[p]) * f2(c, y * s + dy, x * s + dx);
      return acc / std::sqrt(double(D)) / (s * s);
    };
    Tensor coords(2, H, W);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-4.0f, 14.0f);
    for (std::size_t i = 0; i < coords.size(); ++i) coords.data()[i] = u(rng);
    coords(0, 0, 0) = std::nanf("");  // non-finite: zeros
    coords(0, 0, 1) = 1e30f;          // far outside: zeros, no overflow
    Tensor out;
    corr.lookup(coords, out);
    const int k = 2 * r + 1;
    REQUIRE(out.channels() == L * k * k);
    int hl[L] = {H, H / 2, H / 4}, wl[L] = {W, W / 2, W / 4};
    double max_err = 0;
    for (int p = 0; p < H * W; ++p) {
      for (int l = 0; l < L; ++l)
        for (int a = 0; a < k; ++a)
          for (int b = 0; b < k; ++b) {
            const double x = coords.channel(0)[p] / double(1 << l) + (a - r);  // first index moves x
            const double y = coords.channel(1)[p] / double(1 << l) + (b - r);
            double e = 0;
            if (std::isfinite(x) && std::abs(x) < 1e6) {
              const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
              for (int cy = 0; cy < 2; ++cy)
                for (int cx = 0; cx < 2; ++cx) {
                  const int xi = x0 + cx, yi = y0 + cy;
                  if (xi < 0 || xi >= wl[l] || yi < 0 || yi >= hl[l]) continue;
                  e += (cx ? x - x0 : 1 - (x - x0)) * (cy ? y - y0 : 1 - (y - y0)) * level_value(p, l, yi, xi);
                }
            }
            max_err = std::max(max_err, std::abs(e - out.channel((l * k + a) * k + b)[p]));
          }
    }
    CHECK(max_err < 2e-5);
    for (int c = 0; c < out.channels(); ++c) {
      CHECK(out.channel(c)[0] == 0.0f);
      CHECK(out.channel(c)[1] == 0.0f);
    }
  }

  TEST_CASE("correlation: OnDemand equals AllPairs to 1e-5 relative, radius 3 and 4, every level") {
    for (const int r : {3, 4}) {
      const Tensor f1 = random_tensor(64, 30, 47, 3), f2 = random_tensor(64, 30, 47, 4);
      AllPairsCorr all(4, r);
      OnDemandCorr od(4, r);
      all.build(f1, f2);
      od.build(f1, f2);
      Tensor coords(2, 30, 47);
      std::mt19937 rng(9);
      std::uniform_real_distribution<float> u(-12.0f, 58.0f);
      for (std::size_t i = 0; i < coords.size(); ++i) coords.data()[i] = u(rng);
      coords(0, 0, 0) = std::nanf("");
      Tensor a, b;
      all.lookup(coords, a);
      od.lookup(coords, b);
      const test::Diff d = test::diff(b, a);
      CAPTURE(r);
      CHECK(d.relative() <= 1e-5);
    }
    // Memory at RAFT-small's 480x752 feature size (60x94, D = 128): at most 1/20 of AllPairs.
    const Tensor f = random_tensor(128, 60, 94, 5);
    AllPairsCorr all(4, 3);
    OnDemandCorr od(4, 3);
    all.build(f, f);
    od.build(f, f);
    std::printf("  correlation memory at 60x94x128: AllPairs %.1f MB, OnDemand %.2f MB\n", all.bytes() / 1e6, od.bytes() / 1e6);
    CHECK(od.bytes() * 20 <= all.bytes());
  }

  TEST_CASE("correlation: errors for mismatched maps and coordinates") {
    AllPairsCorr corr(4, 3);
    Tensor out;
    CHECK_THROWS_WITH_AS(corr.lookup(Tensor(2, 4, 4), out), doctest::Contains("lookup before build"), Error);
    CHECK_THROWS_AS(corr.build(Tensor(8, 16, 16), Tensor(8, 16, 17)), Error);
    CHECK_THROWS_WITH_AS(corr.build(Tensor(8, 4, 4), Tensor(8, 4, 4)), doctest::Contains("too small for 4 pyramid levels"),
                         Error);
    corr.build(Tensor(8, 16, 16), Tensor(8, 16, 16));
    CHECK_THROWS_AS(corr.lookup(Tensor(2, 16, 15), out), Error);
  }

  TEST_CASE("upsampling: bilinear x8 reproduces a linear field exactly; convex with equal weights averages") {
    Tensor f(2, 4, 5);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 5; ++x) {
        f(0, y, x) = 0.5f * x;
        f(1, y, x) = -0.25f * y + 1.0f;
      }
    Tensor up;
    upsample_bilinear8(f, up);
    REQUIRE(up.height() == 32);
    REQUIRE(up.width() == 40);
    for (int Y = 0; Y < 32; ++Y)
      for (int X = 0; X < 40; ++X) {
        const double sx = X * 4.0 / 39.0, sy = Y * 3.0 / 31.0;  // align_corners source position
        REQUIRE(up(0, Y, X) == doctest::Approx(8 * 0.5 * sx).epsilon(1e-5));
        REQUIRE(up(1, Y, X) == doctest::Approx(8 * (-0.25 * sy + 1.0)).epsilon(1e-5));
      }
    Tensor mask(576, 4, 5), cu;
    upsample_convex8(f, mask, cu);  // all logits 0: each output is the mean of the 3x3 (zero-padded)
    double e = 0;
    for (int c = 0; c < 2; ++c)
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) {
          double mean = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              if (y + dy >= 0 && y + dy < 4 && x + dx >= 0 && x + dx < 5) mean += 8.0 * f(c, y + dy, x + dx) / 9.0;
          for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j) e = std::max(e, std::abs(cu(c, 8 * y + i, 8 * x + j) - mean));
        }
    CHECK(e < 1e-5);
  }

  TEST_CASE("padder: sizes of both modes, replicated borders, unpad inverts pad") {
    const InputPadder s(130, 170), k(130, 170, PadMode::Kitti), none(480, 752);
    CHECK(s.top == 3);
    CHECK(s.bottom == 3);
    CHECK(s.left == 3);
    CHECK(s.right == 3);
    CHECK(k.top == 0);
    CHECK(k.bottom == 6);
    CHECK(none.top + none.bottom + none.left + none.right == 0);
    const InputPadder odd(5, 7);  // pads 3 rows (1 + 2) and 1 column (0 + 1)
    const Tensor x = random_tensor(2, 5, 7, 3);
    Tensor p, back;
    odd.pad(x, p);
    CHECK(p.height() == 8);
    CHECK(p.width() == 8);
    CHECK(p(1, 0, 0) == x(1, 0, 0));
    CHECK(p(1, 7, 7) == x(1, 4, 6));
    odd.unpad(p, back);
    CHECK(test::diff(back, x).max_abs == 0.0);
  }

  TEST_CASE("RAFT-small: bad inputs are errors; results are deterministic") {
    RaftSmall model(test::weights_dir() + "/raft-small.safetensors");
    CHECK_THROWS_WITH_AS(model.compute(Tensor(3, 128, 128), Tensor(3, 128, 136)), doctest::Contains("different shapes"), Error);
    CHECK_THROWS_WITH_AS(model.compute(Tensor(2, 128, 128), Tensor(2, 128, 128)), doctest::Contains("expected 1 or 3"), Error);
    CHECK_THROWS_WITH_AS(model.compute(Tensor(1, 128, 128), Tensor(1, 128, 128), 0), doctest::Contains(">= 1"), Error);
    const Tensor bad_init(2, 3, 3);
    CHECK_THROWS_WITH_AS(model.compute(Tensor(1, 128, 128), Tensor(1, 128, 128), 2, &bad_init),
                         doctest::Contains("flow_init [2, 3, 3], expected [2, 16, 16]"), Error);
    Tensor a = random_tensor(1, 136, 150, 1), b = random_tensor(1, 136, 150, 2);
    for (std::size_t i = 0; i < a.size(); ++i) {
      a.data()[i] = 128 + 40 * a.data()[i];
      b.data()[i] = 128 + 40 * b.data()[i];
    }
    const FlowResult r1 = model.compute(a, b, 3), r2 = model.compute(a, b, 3);
    CHECK(test::diff(r1.flow, r2.flow).max_abs == 0.0);
    RaftSmall other(test::weights_dir() + "/raft-small.safetensors");
    CHECK(test::diff(other.compute(a, b, 3).flow, r1.flow).max_abs == 0.0);
  }
}
