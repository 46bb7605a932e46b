// Outlier rejectors on planted outliers: KD-tree motion consistency, fundamental-matrix RANSAC, Both.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "roft/frontend/fundamental_ransac_rejector.hpp"
#include "roft/frontend/kdtree_motion_rejector.hpp"
#include "roft/frontend/rejector.hpp"

using namespace roft::frontend;

namespace {

constexpr double kFx = 458.654, kFy = 457.296, kCx = 367.215, kCy = 248.375;  // EuRoC cam0, 752x480

/// A camera motion seen at 150 features: 3-D points on a slanted wall (4-6 m) with a box in front
/// of it (2.5 m, a depth edge inside the image; `box`); the camera rotates by
/// `rot_deg` and moves by `trans_m` between frames; pixel noise `noise_px`; a fraction `outlier_frac`
/// of the features gets an extra displacement of 5-25 px in a random direction.
struct Scene {
  std::vector<Eigen::Vector2f> prev_px, cur_px;
  std::vector<Eigen::Vector2d> prev_xy, cur_xy;
  std::vector<std::uint8_t> is_outlier;
  MotionPairs pairs() const { return {prev_px, cur_px, prev_xy, cur_xy}; }
};

Scene make_scene(unsigned seed, double rot_deg, double trans_m, double noise_px, double outlier_frac, bool box = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  const Eigen::Matrix3d R_c1_c0 = Eigen::AngleAxisd(rot_deg * M_PI / 180.0, axis).toRotationMatrix();
  const Eigen::Vector3d t_c1_c0 = trans_m * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  Scene s;
  while (s.prev_px.size() < 150) {
    const Eigen::Vector2d px0(u(rng) * 751, u(rng) * 479);
    const Eigen::Vector3d ray((px0.x() - kCx) / kFx, (px0.y() - kCy) / kFy, 1.0);
    const bool on_box = box && px0.x() > 250 && px0.x() < 450 && px0.y() > 150 && px0.y() < 350;
    const Eigen::Vector3d n_wall = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
    const double depth = on_box ? 2.5 : 5.0 / n_wall.dot(ray);
    const Eigen::Vector3d p0((px0.x() - kCx) / kFx * depth, (px0.y() - kCy) / kFy * depth, depth);
    const Eigen::Vector3d p1 = R_c1_c0 * p0 + t_c1_c0;
    if (p1.z() < 0.5) continue;
    Eigen::Vector2d px1(kFx * p1.x() / p1.z() + kCx, kFy * p1.y() / p1.z() + kCy);
    px1 += noise_px * Eigen::Vector2d(g(rng), g(rng));
    const bool out = u(rng) < outlier_frac;
    if (out) {
      const double a = 2 * M_PI * u(rng), r = 5 + 20 * u(rng);
      px1 += r * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    s.prev_px.push_back(px0.cast<float>());
    s.cur_px.push_back(px1.cast<float>());
    s.prev_xy.emplace_back((px0.x() - kCx) / kFx, (px0.y() - kCy) / kFy);
    s.cur_xy.emplace_back((px1.x() - kCx) / kFx, (px1.y() - kCy) / kFy);
    s.is_outlier.push_back(out);
  }
  return s;
}

struct Score {
  int tp = 0, fp = 0, fn = 0;
  double precision() const { return tp + fp ? double(tp) / (tp + fp) : 1.0; }
  double recall() const { return tp + fn ? double(tp) / (tp + fn) : 1.0; }
};

template <class R>
Score score(R& rejector, const Scene& s, Score acc = {}) {
  std::vector<std::uint8_t> inlier(s.prev_px.size(), 1);
  rejector.reject(s.pairs(), inlier);
  for (std::size_t i = 0; i < inlier.size(); ++i) {
    const bool flagged = !inlier[i];
    acc.tp += flagged && s.is_outlier[i];
    acc.fp += flagged && !s.is_outlier[i];
    acc.fn += !flagged && s.is_outlier[i];
  }
  return acc;
}

}  // namespace

TEST_SUITE("frontend") {
TEST_CASE("KdTreeMotionRejector finds planted outliers (precision and recall over 50 random scenes)") {
  // Motion per frame as in EuRoC at 20 Hz (1-3 deg, 5 cm at 1 m/s) and an aggressive 8 deg.
  // Features next to the box's depth edge really move unlike their neighbours (4.6 px apart at
  // 5 cm): they are the false rejections a neighbourhood test cannot avoid, hence precision >= 0.8
  // with the box and >= 0.88 on the wall alone.
  for (bool box : {false, true})
    for (double rot : {1.0, 3.0, 8.0}) {
      KdTreeMotionRejector rej;
      Score sc;
      for (unsigned seed = 0; seed < 50; ++seed) sc = score(rej, make_scene(seed, rot, 0.05, 0.3, 0.1, box), sc);
      MESSAGE("KD-tree rejector, " << std::string(box ? "wall + box" : "wall") << ", rotation " << rot
                                   << " deg/frame, 10% outliers of 5-25 px: precision " << sc.precision()
                                   << ", recall " << sc.recall() << " (" << sc.tp << " TP, " << sc.fp << " FP, "
                                   << sc.fn << " FN)");
      CHECK(sc.recall() >= 0.93);
      CHECK(sc.precision() >= (box ? 0.8 : 0.88));
    }
}

TEST_CASE("the local affine model beats the neighbours' median under camera rotation") {
  // Why the rejector fits an affine motion: with the median alone (affine_min_neighbours above
  // num_neighbours) the flow's linear variation across a neighbourhood raises the spread term and
  // hides outliers, or, without it, rejects good features.
  KdTreeMotionParams median_only;
  median_only.affine_min_neighbours = 100;
  KdTreeMotionRejector affine, median(median_only);
  Score sa, sm;
  for (unsigned seed = 0; seed < 50; ++seed) {
    const Scene s = make_scene(seed, 8.0, 0.05, 0.3, 0.1);
    sa = score(affine, s, sa);
    sm = score(median, s, sm);
  }
  MESSAGE("8 deg/frame: affine recall " << sa.recall() << " precision " << sa.precision() << "; median recall "
                                        << sm.recall() << " precision " << sm.precision());
  // Measured: recall 0.95 vs 0.46; precision 0.82 vs 0.88 (the affine fit's smaller spread makes
  // the box's depth edge a little more visible).
  CHECK(sa.recall() > sm.recall() + 0.3);
  CHECK(sa.precision() >= sm.precision() - 0.1);
}

TEST_CASE("KdTreeMotionRejector keeps a clean field and judges only current inliers") {
  KdTreeMotionRejector rej;
  for (bool box : {false, true}) {
    Score sc;
    for (unsigned seed = 100; seed < 120; ++seed) sc = score(rej, make_scene(seed, 3.0, 0.05, 0.3, 0.0, box), sc);
    MESSAGE("clean fields, " << std::string(box ? "wall + box" : "wall") << ": " << sc.fp << " false rejections of 3000");
    CHECK(sc.fp <= (box ? 90 : 30));  // <= 3 % at the depth edge, <= 1 % without
  }

  // A feature already dropped stays dropped and is no evidence: a cluster of identical wrong
  // motions among dropped features cannot make a good feature look like an outlier.
  Scene s = make_scene(7, 1.0, 0.02, 0.0, 0.0);
  std::vector<std::uint8_t> inlier(s.prev_px.size(), 1);
  for (std::size_t i = 1; i < s.prev_px.size(); ++i)
    if ((s.prev_px[i] - s.prev_px[0]).norm() < 150) {
      s.cur_px[i] = s.prev_px[i] + Eigen::Vector2f(40, 40);
      inlier[i] = 0;
    }
  const auto dropped = inlier;
  rej.reject(s.pairs(), inlier);
  CHECK(inlier[0] == 1);
  for (std::size_t i = 0; i < inlier.size(); ++i)
    if (!dropped[i]) CHECK(inlier[i] == 0);
}

TEST_CASE("KdTreeMotionRejector keeps isolated features it cannot judge") {
  // Three features, far apart: none has min_neighbours (3) within radius_px.
  std::vector<Eigen::Vector2f> a{{10, 10}, {400, 10}, {10, 400}}, b{{12, 10}, {430, 40}, {10, 402}};
  std::vector<Eigen::Vector2d> xa(3, Eigen::Vector2d::Zero()), xb(3, Eigen::Vector2d::Zero());
  std::vector<std::uint8_t> inlier(3, 1);
  KdTreeMotionRejector().reject({a, b, xa, xb}, inlier);
  CHECK(inlier == std::vector<std::uint8_t>{1, 1, 1});
  // With a tight cluster of agreeing neighbours the odd one is rejected.
  std::vector<Eigen::Vector2f> c{{100, 100}, {110, 100}, {100, 110}, {110, 110}, {105, 105}};
  std::vector<Eigen::Vector2f> d;
  for (auto p : c) d.push_back(p + Eigen::Vector2f(3, 1));
  d[4] += Eigen::Vector2f(6, 0);
  std::vector<Eigen::Vector2d> xc(5, Eigen::Vector2d::Zero());
  std::vector<std::uint8_t> in5(5, 1);
  KdTreeMotionRejector().reject({c, d, xc, xc}, in5);
  CHECK(in5 == std::vector<std::uint8_t>{1, 1, 1, 1, 0});
}

TEST_CASE("FundamentalRansacRejector finds planted outliers") {
  // On the wall alone F-RANSAC is accurate. With the box, most 8-point samples lie on the wall
  // plane, where F is not unique (planar degeneracy): RANSAC then often settles on an F that fits
  // the wall but not the box and rejects good box features -- a known weakness of VINS-Mono's
  // rejector that the KD-tree test does not share. Bounds: recall >= 0.85 (an outlier displaced
  // along its epipolar line is invisible to F), precision >= 0.88 / 0.5.
  FundamentalRansacRejector rej;
  for (bool box : {false, true}) {
    Score sc;
    for (unsigned seed = 0; seed < 50; ++seed) sc = score(rej, make_scene(seed, 2.0, 0.2, 0.3, 0.1, box), sc);
    MESSAGE("F-RANSAC rejector, " << std::string(box ? "wall + box" : "wall") << ", 10% outliers of 5-25 px: precision "
                                  << sc.precision() << ", recall " << sc.recall());
    CHECK(sc.recall() >= 0.85);
    CHECK(sc.precision() >= (box ? 0.5 : 0.88));
  }
  // Fewer than 8 candidates: no model, nothing rejected.
  Scene s = make_scene(3, 2.0, 0.2, 0.3, 0.5);
  std::vector<std::uint8_t> inlier(s.prev_px.size(), 0);
  std::fill(inlier.begin(), inlier.begin() + 7, 1);
  rej.reject(s.pairs(), inlier);
  CHECK(std::count(inlier.begin(), inlier.end(), 1) == 7);
}

TEST_CASE("Both<A, B> applies B to what A kept, and is at least as strict as either") {
  Both<KdTreeMotionRejector, FundamentalRansacRejector> both;
  KdTreeMotionRejector kd;
  FundamentalRansacRejector f;
  Score sb, sk, sf;
  for (unsigned seed = 0; seed < 30; ++seed) {
    const Scene s = make_scene(seed, 2.0, 0.2, 0.3, 0.1, /*box=*/false);  // F's planar weakness aside
    sb = score(both, s, sb);
    sk = score(kd, s, sk);
    sf = score(f, s, sf);
  }
  MESSAGE("recall: KD-tree " << sk.recall() << ", F-RANSAC " << sf.recall() << ", both " << sb.recall()
                             << "; precision of both " << sb.precision());
  CHECK(sb.recall() >= std::max(sk.recall(), sf.recall()));
  CHECK(sb.precision() >= 0.8);  // the union of both rejectors' false rejections
  static_assert(RejectorPolicy<decltype(both)>);
}

TEST_CASE("Rejectors reject mismatched spans and bad parameters") {
  std::vector<Eigen::Vector2f> a(3), b(2);
  std::vector<Eigen::Vector2d> xa(3), xb(3);
  std::vector<std::uint8_t> inlier(3, 1);
  CHECK_THROWS_WITH_AS(KdTreeMotionRejector().reject({a, b, xa, xb}, inlier),
                       doctest::Contains("must have the same length"), roft::Error);
  CHECK_THROWS_WITH_AS(FundamentalRansacRejector().reject({a, b, xa, xb}, inlier),
                       doctest::Contains("must have the same length"), roft::Error);
  KdTreeMotionParams p;
  p.min_neighbours = 9;
  CHECK_THROWS_AS(KdTreeMotionRejector{p}, roft::Error);
  FundamentalRansacParams q;
  q.confidence = 1.5;
  CHECK_THROWS_AS(FundamentalRansacRejector{q}, roft::Error);
}
}
