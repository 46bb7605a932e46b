// pipeline::with_tracker: each choice composes the tracker type it names, once, with the config's
// parameters, and tracks exactly as the same tracker composed by hand (the composition roft_vio had
// before the helper: the replay of its runs must not change) on real EuRoC frames.
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>

#include <string>
#include <type_traits>
#include <vector>

#include "../test_support.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/vins_config.hpp"
#include "roft/pipeline/tracker_choice.hpp"

using namespace roft;
using Camera = camera::PinholeRadtan<double>;

namespace {

const std::string kWeights = ROFT_WEIGHTS_DIR "/raft-small.safetensors";

io::VinsConfig config() { return io::read_vins_config(ROFT_EXAMPLES_CONFIG_DIR "/euroc_mono_imu.yaml"); }

/// The first `n` images of the bundled V1_01 excerpt, grey.
std::vector<std::pair<std::int64_t, cv::Mat>> frames(int n) {
  const io::EurocDataset ds = io::read_euroc(ROFT_TEST_DATA_DIR "/euroc/V1_01_mini");
  std::vector<std::pair<std::int64_t, cv::Mat>> out;
  for (int i = 0; i < n; ++i) {
    const auto& e = ds.cameras.at(0).images.at(static_cast<std::size_t>(i));
    out.emplace_back(e.t_ns, cv::imread(e.path, cv::IMREAD_GRAYSCALE));
    REQUIRE(!out.back().second.empty());
  }
  return out;
}

template <class Tracker>
std::vector<frontend::FeatureFrame> track_all(Tracker& t, const std::vector<std::pair<std::int64_t, cv::Mat>>& fs) {
  std::vector<frontend::FeatureFrame> out;
  for (const auto& [t_ns, img] : fs) out.push_back(t.track(t_ns, img));
  return out;
}

void check_same(const std::vector<frontend::FeatureFrame>& a, const std::vector<frontend::FeatureFrame>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    REQUIRE(a[k].features.size() == b[k].features.size());
    for (std::size_t i = 0; i < a[k].features.size(); ++i) {
      const auto &x = a[k].features[i], &y = b[k].features[i];
      CHECK(x.id == y.id);
      CHECK(x.uv == y.uv);  // bit for bit: the same composition
      CHECK(x.xyz1 == y.xyz1);
      CHECK(x.velocity == y.velocity);
      CHECK(x.track_count == y.track_count);
    }
  }
}

}  // namespace

TEST_SUITE("pipeline") {
  TEST_CASE("tracker choice: the tracker parameters from the config") {
    const io::VinsConfig cfg = config();
    pipeline::TrackerChoice raft;
    const auto tr = pipeline::tracker_params(cfg, raft);
    CHECK(tr.max_cnt == cfg.max_cnt);
    CHECK(tr.min_dist == cfg.min_dist);
    CHECK_FALSE(tr.equalize);            // RAFT: raw images
    CHECK(tr.hold_contrast_dn == 2.0);   // RAFT's default hold
    const auto tk = pipeline::tracker_params(cfg, pipeline::TrackerChoice::klt());
    CHECK(tk.equalize == cfg.equalize);  // VINS-Mono's CLAHE
    CHECK(tk.hold_contrast_dn == 0.0);   // every frame tracked
    raft.hold_contrast_dn = 5.0;
    CHECK(pipeline::tracker_params(cfg, raft).hold_contrast_dn == 5.0);
    CHECK(pipeline::tracker_params(cfg, pipeline::TrackerChoice::paper_raft(kWeights)).hold_contrast_dn == 0.0);
  }

  TEST_CASE("tracker choice: each choice composes the type it names, once") {
    const io::VinsConfig cfg = config();
    const Camera cam = cfg.camera<Camera>();
    using Raft = flow::RaftFlow<raft::RaftSmall>;
    using Both = frontend::Both<frontend::KdTreeMotionRejector, frontend::FundamentalRansacRejector>;
    int calls = 0;
    pipeline::TrackerChoice c;
    c.weights = kWeights;
    pipeline::with_tracker(cfg, cam, c, [&](auto& t) {
      ++calls;
      using T = std::remove_cvref_t<decltype(t)>;
      CHECK(std::is_same_v<T, frontend::FeatureTracker<flow::AnchoredFlow<Raft>, Both, frontend::GfttDetector, Camera>>);
      CHECK(t.params().hold_contrast_dn == 2.0);
    });
    c.refine = pipeline::Refinement::on;
    c.rejector = pipeline::TrackerChoice::Rejector::fransac;
    pipeline::with_tracker(cfg, cam, c, [&](auto& t) {
      ++calls;
      using T = std::remove_cvref_t<decltype(t)>;
      using Expected = frontend::FeatureTracker<flow::RefinedFlow<Raft>, frontend::FundamentalRansacRejector,
                                                frontend::GfttDetector, Camera>;
      CHECK(std::is_same_v<T, Expected>);  // with_tracker instantiates every composition; this one is called
      if constexpr (std::is_same_v<T, Expected>) CHECK_FALSE(t.flow().params().drop_untrusted);
    });
    pipeline::with_tracker(cfg, cam, pipeline::TrackerChoice::paper_raft(kWeights), [&](auto& t) {
      ++calls;
      using T = std::remove_cvref_t<decltype(t)>;
      CHECK(std::is_same_v<T, frontend::FeatureTracker<Raft, frontend::KdTreeMotionRejector, frontend::GfttDetector, Camera>>);
    });
    pipeline::with_tracker(cfg, cam, pipeline::TrackerChoice::klt(), [&](auto& t) {
      ++calls;
      using T = std::remove_cvref_t<decltype(t)>;
      CHECK(std::is_same_v<T, frontend::FeatureTracker<flow::KltFlow, frontend::FundamentalRansacRejector,
                                                       frontend::GfttDetector, Camera>>);
      CHECK(t.params().equalize == cfg.equalize);
    });
    CHECK(calls == 4);
  }

  TEST_CASE("tracker choice: tracks exactly as the same tracker composed by hand") {
    const io::VinsConfig cfg = config();
    const Camera cam = cfg.camera<Camera>();
    const auto fs = frames(4);
    frontend::FundamentalRansacParams fp;
    fp.threshold_px = cfg.F_threshold;
    SUBCASE("KLT: VINS-Mono's front end") {
      frontend::TrackerParams tp;
      tp.max_cnt = cfg.max_cnt;
      tp.min_dist = cfg.min_dist;
      tp.equalize = cfg.equalize;
      frontend::FeatureTracker<flow::KltFlow, frontend::FundamentalRansacRejector, frontend::GfttDetector, Camera> hand(
          flow::KltFlow{}, frontend::FundamentalRansacRejector(fp), {}, cam, tp);
      const auto expected = track_all(hand, fs);
      CHECK(expected.back().features.size() > 50);
      pipeline::with_tracker(cfg, cam, pipeline::TrackerChoice::klt(), [&](auto& t) { check_same(track_all(t, fs), expected); });
    }
    SUBCASE("RAFT: the default tracker") {
      frontend::TrackerParams tp;
      tp.max_cnt = cfg.max_cnt;
      tp.min_dist = cfg.min_dist;
      tp.equalize = false;
      tp.hold_contrast_dn = 2.0;
      raft::VideoOptions vo;
      vo.scale = 0.5f;
      vo.iters = 6;
      flow::RefineParams rp;
      rp.drop_untrusted = true;
      using Raft = flow::RaftFlow<raft::RaftSmall>;
      using Both = frontend::Both<frontend::KdTreeMotionRejector, frontend::FundamentalRansacRejector>;
      frontend::FeatureTracker<flow::AnchoredFlow<Raft>, Both, frontend::GfttDetector, Camera> hand(
          flow::AnchoredFlow<Raft>(Raft(kWeights, vo), rp, flow::AnchorParams{}), Both{{}, frontend::FundamentalRansacRejector(fp)},
          {}, cam, tp);
      const auto expected = track_all(hand, fs);
      CHECK(expected.back().features.size() > 50);
      pipeline::TrackerChoice c;
      c.weights = kWeights;
      pipeline::with_tracker(cfg, cam, c, [&](auto& t) { check_same(track_all(t, fs), expected); });
    }
  }
}
