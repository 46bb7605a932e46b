// roft/io/flo.hpp — the Middlebury .flo optical-flow format.
//
// Layout (little-endian): float32 magic 202021.25 ("PIEH"), int32 width, int32 height, then
// width*height (u, v) float32 pairs, row-major. Units: pixels; u right, v down. Middlebury marks
// unknown flow with |value| > 1e9.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::io {

inline constexpr float kFloMagic = 202021.25f;

/// Reads a .flo file into a [2, H, W] tensor (u, v); throws roft::Error naming the file.
inline Tensor read_flo(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  require(f.good(), path + ": cannot open .flo file");
  char head[12];
  f.read(head, 12);
  require(f.gcount() == 12, path + ": truncated .flo header (need 12 bytes: magic, width, height)");
  float magic;
  int32_t w, h;
  std::memcpy(&magic, head, 4);
  std::memcpy(&w, head + 4, 4);
  std::memcpy(&h, head + 8, 4);
  require(magic == kFloMagic, path + ": bad .flo magic (expected 202021.25, 'PIEH')");
  require(w > 0 && h > 0 && w < (1 << 16) && h < (1 << 16),
          path + ": implausible .flo size " + std::to_string(w) + "x" + std::to_string(h));
  // The file's size is checked against the header before the data are allocated: a corrupt header
  // may claim up to 64K x 64K (32 GiB) of flow in a 20-byte file.
  const std::streamoff data_begin = f.tellg();
  f.seekg(0, std::ios::end);
  const std::streamoff available = f.tellg() - data_begin;
  f.seekg(data_begin);
  const std::uint64_t needed = static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) * 2 * sizeof(float);
  require(available >= 0 && static_cast<std::uint64_t>(available) >= needed,
          path + ": truncated .flo data (" + std::to_string(available) + " of " + std::to_string(needed) +
              " bytes for " + std::to_string(w) + "x" + std::to_string(h) + ")");
  require(static_cast<std::uint64_t>(available) == needed, path + ": trailing bytes after the .flo data");
  std::vector<float> uv(static_cast<std::size_t>(w) * h * 2);
  f.read(reinterpret_cast<char*>(uv.data()), static_cast<std::streamsize>(needed));
  require(static_cast<std::uint64_t>(f.gcount()) == needed, path + ": read error in the .flo data");
  Tensor t(2, h, w);
  for (std::size_t i = 0; i < static_cast<std::size_t>(w) * h; ++i) {
    t.channel(0)[i] = uv[2 * i];
    t.channel(1)[i] = uv[2 * i + 1];
  }
  return t;
}

/// Writes a [2, H, W] flow tensor as .flo; throws roft::Error on failure.
inline void write_flo(const std::string& path, const Tensor& flow) {
  require(flow.channels() == 2, "write_flo: flow " + flow.shape_string() + ", expected [2, H, W]");
  std::ofstream f(path, std::ios::binary);
  require(f.good(), path + ": cannot open for writing");
  const int32_t w = flow.width(), h = flow.height();
  f.write(reinterpret_cast<const char*>(&kFloMagic), 4);
  f.write(reinterpret_cast<const char*>(&w), 4);
  f.write(reinterpret_cast<const char*>(&h), 4);
  std::vector<float> uv(static_cast<std::size_t>(w) * h * 2);
  for (std::size_t i = 0; i < static_cast<std::size_t>(w) * h; ++i) {
    uv[2 * i] = flow.channel(0)[i];
    uv[2 * i + 1] = flow.channel(1)[i];
  }
  f.write(reinterpret_cast<const char*>(uv.data()), static_cast<std::streamsize>(uv.size() * sizeof(float)));
  require(f.good(), path + ": write failed");
}

}  // namespace roft::io
