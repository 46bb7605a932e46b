// Runs RAFT-small from the installed package on a synthetic texture shifted by (3, -2) pixels.
#include <cmath>
#include <cstdio>

#include <roft/raft.hpp>

int main() {
  roft::raft::RaftSmall model(ROFT_WEIGHTS);
  const int H = 128, W = 160;
  roft::Tensor a(1, H, W), b(1, H, W);
  // Value noise: a hashed random lattice every 6 px, interpolated bilinearly (no periodicity).
  auto lattice = [](int i, int j) {
    unsigned h = static_cast<unsigned>(i) * 73856093u ^ static_cast<unsigned>(j) * 19349663u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return static_cast<double>(h >> 24);  // 0..255
  };
  auto pattern = [&](double x, double y) {
    const double gx = (x + 100) / 6.0, gy = (y + 100) / 6.0;
    const int i = static_cast<int>(std::floor(gx)), j = static_cast<int>(std::floor(gy));
    const double fx = gx - i, fy = gy - j;
    return (1 - fx) * (1 - fy) * lattice(i, j) + fx * (1 - fy) * lattice(i + 1, j) + (1 - fx) * fy * lattice(i, j + 1) +
           fx * fy * lattice(i + 1, j + 1);
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      a(0, y, x) = static_cast<float>(pattern(x, y));
      b(0, y, x) = static_cast<float>(pattern(x - 3, y + 2));
    }
  const auto r = model.compute(a, b, 12);
  const float u = r.flow(0, H / 2, W / 2), v = r.flow(1, H / 2, W / 2);
  std::printf("flow at the centre: (%.3f, %.3f), expected (3, -2)\n", u, v);
  return std::abs(u - 3) < 0.2 && std::abs(v + 2) < 0.2 ? 0 : 1;
}
