// tests/raft/raft_battery.hpp — the checks every RAFT architecture goes through against its
// PyTorch reference (weights_tools/make_reference.py, torchvision's RAFT). Tolerances:
//  * stages (encoders, correlation lookup, one update step, upsampling): max|ours - torch| <=
//    1e-4 * max|torch| per tensor, fed the reference's own inputs so errors do not compound.
//    float32 GEMMs summed in another order differ by ~1e-6 relative; 1e-4 leaves room for the
//    ~1e3-term dot products of the GRU while still catching any wrong index or weight (>1e-2).
//  * end to end over 12 iterations: mean|d| <= 1e-3 px and max|d| <= 1e-2 px on the full flow.
#pragma once

#include "../test_support.hpp"
#include <random>

#include "roft/raft/model.hpp"
#include "roft/raft/sparse_query.hpp"

namespace roft::test {

inline constexpr double kStageRel = 1e-4;

template <class Config, class Corr>
void check_stages(raft::Raft<Config, Corr>& model, const io::SafetensorsFile& ref) {
  using Model = raft::Raft<Config, Corr>;
  Tensor img, fmap, net, inp, cnet;
  Model::normalize(load_tensor(ref, "image1"), img);
  model.encode_features(img, fmap);
  Diff d = diff(fmap, load_tensor(ref, "fmap1"));
  report(std::string(Config::name) + " feature encoder (image 1)", d);
  CHECK(d.relative() <= kStageRel);
  Model::normalize(load_tensor(ref, "image2"), img);
  model.encode_features(img, fmap);
  d = diff(fmap, load_tensor(ref, "fmap2"));
  report(std::string(Config::name) + " feature encoder (image 2)", d);
  CHECK(d.relative() <= kStageRel);

  Model::normalize(load_tensor(ref, "image1"), img);
  model.encode_context(img, net, inp, &cnet);
  d = diff(cnet, load_tensor(ref, "cnet"));
  report(std::string(Config::name) + " context encoder", d);
  CHECK(d.relative() <= kStageRel);

  // Correlation: pyramid from the reference feature maps, lookup at probe coordinates that
  // include far-outside and last-pixel points.
  model.corr().build(load_tensor(ref, "fmap1"), load_tensor(ref, "fmap2"));
  Tensor corr;
  model.corr().lookup(load_tensor(ref, "corr_coords"), corr);
  d = diff(corr, load_tensor(ref, "corr_out"));
  report(std::string(Config::name) + " correlation lookup", d);
  CHECK(d.relative() <= kStageRel);

  // One update step (the second iteration of the reference run).
  Tensor h = load_tensor(ref, "step_net_in"), delta, mask;
  model.update_block().step(h, load_tensor(ref, "step_inp"), load_tensor(ref, "step_corr"),
                            load_tensor(ref, "step_flow"), delta, Config::convex_upsampling ? &mask : nullptr);
  d = diff(h, load_tensor(ref, "step_net_out"));
  report(std::string(Config::name) + " update step: hidden state", d);
  CHECK(d.relative() <= kStageRel);
  d = diff(delta, load_tensor(ref, "step_delta"));
  report(std::string(Config::name) + " update step: delta flow", d);
  CHECK(d.relative() <= kStageRel);
  if constexpr (Config::convex_upsampling) {
    d = diff(mask, load_tensor(ref, "step_mask"));
    report(std::string(Config::name) + " update step: upsampling mask", d);
    CHECK(d.relative() <= kStageRel);
  }

  Tensor up;
  if constexpr (Config::convex_upsampling) {
    const Tensor m = load_tensor(ref, "up_mask");
    Model::upsample(load_tensor(ref, "flow_low"), &m, up);
  } else {
    Model::upsample(load_tensor(ref, "flow_low"), nullptr, up);
  }
  d = diff(up, load_tensor(ref, "upsample_out"));
  report(std::string(Config::name) + " upsampling", d);
  CHECK(d.relative() <= kStageRel);
}

/// End to end, 12 iterations, against the reference's flow_up; returns our flow.
template <class Config, class Corr>
Tensor check_end_to_end(raft::Raft<Config, Corr>& model, const Tensor& image1, const Tensor& image2,
                        const io::SafetensorsFile& ref, const std::string& what) {
  raft::FlowResult r = model.compute(image1, image2, 12);
  const Diff d = diff(r.flow, load_tensor(ref, "flow_up"));
  report(std::string(Config::name) + " " + what + ", 12 iterations", d);
  CHECK(d.mean_abs <= 1e-3);
  CHECK(d.max_abs <= 1e-2);
  const Diff dl = diff(r.flow_low, load_tensor(ref, "flow_low"));
  report(std::string(Config::name) + " " + what + ", low-res flow", dl);
  return r.flow;
}

/// Padding (odd size) and warm start: 4 cold iterations, then 4 warm-started from the
/// reference's cold low-resolution flow.
template <class Config, class Corr>
void check_pad_and_warm_start(raft::Raft<Config, Corr>& model, const io::SafetensorsFile& ref) {
  const Tensor i1 = load_tensor(ref, "image1"), i2 = load_tensor(ref, "image2");
  raft::FlowResult cold = model.compute(i1, i2, 4);
  Diff d = diff(cold.flow, load_tensor(ref, "cold_flow_up"));
  report(std::string(Config::name) + " padded " + i1.shape_string() + ", 4 iterations", d);
  CHECK(d.mean_abs <= 1e-3);
  CHECK(d.max_abs <= 1e-2);
  const Tensor init = load_tensor(ref, "cold_flow_low");
  raft::FlowResult warm = model.compute(i1, i2, 4, &init);
  d = diff(warm.flow, load_tensor(ref, "warm_flow_up"));
  report(std::string(Config::name) + " warm start, 4 more iterations", d);
  CHECK(d.mean_abs <= 1e-3);
  CHECK(d.max_abs <= 1e-2);
  d = diff(warm.flow_low, load_tensor(ref, "warm_flow_low"));
  CHECK(d.max_abs <= 1e-2 / 8);
}

/// Sparse queries equal dense upsampling followed by bilinear sampling (1e-5 px), at 150 points
/// (random sub-pixel ones, the four corners, and points outside the image that clamp to it), with
/// and without the dense field having been computed.
template <class Config, class Corr>
void check_sparse_queries(raft::Raft<Config, Corr>& model, const Tensor& image1, const Tensor& image2, int iters) {
  const raft::FlowResult dense = model.compute(image1, image2, iters);
  raft::RaftOptions o;
  o.iters = iters;
  o.dense = false;
  const raft::FlowResult sparse = model.compute(image1, image2, o);
  CHECK(sparse.flow.size() == 0);
  const float W = static_cast<float>(image1.width()), H = static_cast<float>(image1.height());
  std::vector<Eigen::Vector2f> pts{{0, 0}, {W - 1, 0}, {0, H - 1}, {W - 1, H - 1}, {-3.5f, 10.25f}, {W + 2, H * 0.5f}};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> ux(0, W - 1), uy(0, H - 1);
  while (pts.size() < 150) pts.emplace_back(ux(rng), uy(rng));
  std::vector<Eigen::Vector2f> a(pts.size()), b(pts.size()), c(pts.size());
  raft::bilinear_sample(dense.flow, pts, a);
  raft::sample_flow(dense, pts, b);
  raft::sample_flow(sparse, pts, c);
  double e = 0, e2 = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    e = std::max(e, static_cast<double>((a[i] - b[i]).cwiseAbs().maxCoeff()));
    e2 = std::max(e2, static_cast<double>((b[i] - c[i]).cwiseAbs().maxCoeff()));
  }
  std::printf("  %-44s max|d| %.3g px (dense-less run: %.3g px)\n",
              (std::string(Config::name) + " sparse query vs dense + bilinear").c_str(), e, e2);
  CHECK(e <= 1e-5);
  CHECK(e2 == 0.0);
  std::vector<Eigen::Vector2f> bad{{std::nanf(""), 1.0f}};
  CHECK_THROWS_WITH_AS(raft::sample_flow(dense, bad, std::span(a).first(1)), doctest::Contains("not finite"), Error);
}

}  // namespace roft::test
