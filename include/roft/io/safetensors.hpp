// roft/io/safetensors.hpp — reading and writing the safetensors format.
//
// Format (https://github.com/huggingface/safetensors): an 8-byte little-endian unsigned header
// length N, then N bytes of UTF-8 JSON mapping each tensor name to
//   {"dtype": "F32", "shape": [d0, d1, ...], "data_offsets": [begin, end]}
// (plus an optional "__metadata__" object of string to string), then the data buffer. Offsets
// are in bytes relative to the start of the buffer; tensors are row-major, little-endian.
//
// The reader validates everything before any tensor is handed out: the header length against the
// file size, the JSON, every dtype, shape and offset pair (end - begin must equal numel times the
// dtype's size, inside the buffer), and that the tensors tile the buffer with no overlap and no
// gap (as the reference implementation requires). Every violation throws roft::Error naming the
// file, the tensor and what was expected.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::io {

static_assert(std::endian::native == std::endian::little, "roft assumes a little-endian host");

/// Element types of the safetensors format.
enum class DType { BOOL, U8, I8, I16, U16, F16, BF16, I32, U32, F32, F64, I64, U64 };

/// Bytes per element of `d`.
inline std::size_t dtype_size(DType d) {
  switch (d) {
    case DType::BOOL: case DType::U8: case DType::I8: return 1;
    case DType::I16: case DType::U16: case DType::F16: case DType::BF16: return 2;
    case DType::I32: case DType::U32: case DType::F32: return 4;
    case DType::F64: case DType::I64: case DType::U64: return 8;
  }
  return 0;
}

inline const char* dtype_name(DType d) {
  switch (d) {
    case DType::BOOL: return "BOOL"; case DType::U8: return "U8"; case DType::I8: return "I8";
    case DType::I16: return "I16"; case DType::U16: return "U16"; case DType::F16: return "F16";
    case DType::BF16: return "BF16"; case DType::I32: return "I32"; case DType::U32: return "U32";
    case DType::F32: return "F32"; case DType::F64: return "F64"; case DType::I64: return "I64";
    case DType::U64: return "U64";
  }
  return "?";
}

/// Parses a dtype name; returns false if it is not one of the format's names.
inline bool parse_dtype(const std::string& s, DType& out) {
  static const std::map<std::string, DType> names = {
      {"BOOL", DType::BOOL}, {"U8", DType::U8},   {"I8", DType::I8},   {"I16", DType::I16},
      {"U16", DType::U16},   {"F16", DType::F16}, {"BF16", DType::BF16}, {"I32", DType::I32},
      {"U32", DType::U32},   {"F32", DType::F32}, {"F64", DType::F64}, {"I64", DType::I64},
      {"U64", DType::U64}};
  auto it = names.find(s);
  if (it == names.end()) return false;
  out = it->second;
  return true;
}

/// One tensor of a safetensors file: its header entry and a pointer into the file's buffer.
struct TensorView {
  std::string name;
  DType dtype = DType::F32;
  std::vector<int64_t> shape;
  const unsigned char* bytes = nullptr;  ///< not necessarily aligned: copy with memcpy
  std::size_t nbytes = 0;

  int64_t numel() const {
    return std::accumulate(shape.begin(), shape.end(), int64_t{1}, std::multiplies<>());
  }
  std::string shape_string() const {
    std::string s = "[";
    for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
    return s + "]";
  }
  /// The elements as float; throws unless the dtype is F32.
  std::vector<float> to_floats(const std::string& where) const {
    require(dtype == DType::F32, where + ": tensor '" + name + "' has dtype " + dtype_name(dtype) +
                                     ", expected F32");
    std::vector<float> v(static_cast<std::size_t>(numel()));
    if (nbytes) std::memcpy(v.data(), bytes, nbytes);
    return v;
  }
};

/// An in-memory safetensors file. Tensors are kept in the order of their data offsets.
class SafetensorsFile {
 public:
  SafetensorsFile() = default;
  // Views point into bytes_: moving keeps them valid, copying would not.
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;
  SafetensorsFile(SafetensorsFile&&) noexcept = default;
  SafetensorsFile& operator=(SafetensorsFile&&) noexcept = default;

  /// Reads and validates `path`; throws roft::Error on any defect.
  static SafetensorsFile read(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    require(f.good(), path + ": cannot open file");
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    return parse(std::move(bytes), path);
  }

  /// Validates an in-memory file; `origin` names it in error messages.
  static SafetensorsFile parse(std::vector<unsigned char> bytes, const std::string& origin) {
    SafetensorsFile out;
    out.origin_ = origin;
    out.bytes_ = std::move(bytes);
    out.index();
    return out;
  }

  const std::string& origin() const { return origin_; }
  const std::vector<TensorView>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  bool contains(const std::string& name) const { return find(name) != nullptr; }
  const TensorView* find(const std::string& name) const {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : &tensors_[it->second];
  }
  /// The tensor `name`; throws if absent.
  const TensorView& at(const std::string& name) const {
    const TensorView* t = find(name);
    require(t != nullptr, origin_ + ": missing tensor '" + name + "'");
    return *t;
  }

 private:
  void index() {
    const std::size_t file_size = bytes_.size();
    require(file_size >= 8, origin_ + ": truncated file (" + std::to_string(file_size) +
                                " bytes; a safetensors file starts with an 8-byte header length)");
    uint64_t n = 0;
    std::memcpy(&n, bytes_.data(), 8);
    require(n <= file_size - 8, origin_ + ": header length " + std::to_string(n) +
                                    " runs past the end of the file (" + std::to_string(file_size) +
                                    " bytes)");
    require(n >= 2, origin_ + ": header length " + std::to_string(n) + " is too short for a JSON object");
    const std::string header(reinterpret_cast<const char*>(bytes_.data() + 8), static_cast<std::size_t>(n));
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(header);
    } catch (const nlohmann::json::parse_error& e) {
      throw Error(origin_ + ": header is not valid JSON (byte " + std::to_string(e.byte) + " of the header): " +
                  e.what());
    } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double's range (found by fuzzing)
      throw Error(origin_ + ": header is not valid JSON: " + e.what());
    }
    require(j.is_object(), origin_ + ": header JSON must be an object of tensor entries");
    const std::size_t data_begin = 8 + static_cast<std::size_t>(n);
    const std::size_t buffer_size = file_size - data_begin;
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& name = it.key();
      const nlohmann::json& e = it.value();
      if (name == "__metadata__") {
        require(e.is_object(), origin_ + ": '__metadata__' must be an object of strings");
        for (auto m = e.begin(); m != e.end(); ++m) {
          require(m.value().is_string(), origin_ + ": '__metadata__." + m.key() + "' must be a string");
          metadata_[m.key()] = m.value().get<std::string>();
        }
        continue;
      }
      const std::string where = origin_ + ": tensor '" + name + "'";
      require(e.is_object(), where + ": entry must be an object with dtype, shape, data_offsets");
      require(e.contains("dtype") && e["dtype"].is_string(), where + ": missing string field 'dtype'");
      require(e.contains("shape") && e["shape"].is_array(), where + ": missing array field 'shape'");
      require(e.contains("data_offsets") && e["data_offsets"].is_array() && e["data_offsets"].size() == 2,
              where + ": field 'data_offsets' must be an array [begin, end]");
      TensorView t;
      t.name = name;
      const std::string dt = e["dtype"].get<std::string>();
      require(parse_dtype(dt, t.dtype), where + ": unknown dtype '" + dt + "'");
      uint64_t numel = 1;
      for (const auto& d : e["shape"]) {
        require(d.is_number_unsigned() || (d.is_number_integer() && d.get<int64_t>() >= 0),
                where + ": shape entries must be non-negative integers");
        const uint64_t v = d.get<uint64_t>();
        require(v == 0 || numel <= (uint64_t{1} << 62) / v, where + ": shape overflows");
        numel *= v;
        t.shape.push_back(static_cast<int64_t>(v));
      }
      for (const auto& o : e["data_offsets"])
        require(o.is_number_unsigned() || (o.is_number_integer() && o.get<int64_t>() >= 0),
                where + ": data_offsets must be non-negative integers");
      const uint64_t begin = e["data_offsets"][0].get<uint64_t>();
      const uint64_t end = e["data_offsets"][1].get<uint64_t>();
      require(begin <= end, where + ": data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                                "] has begin after end");
      require(end <= buffer_size, where + ": data_offsets [" + std::to_string(begin) + ", " +
                                      std::to_string(end) + "] out of range (data buffer is " +
                                      std::to_string(buffer_size) + " bytes)");
      // numel <= 2^62 above; the byte count must not wrap either (2^61 F64 elements would be 0 bytes).
      require(numel <= (uint64_t{1} << 62) / dtype_size(t.dtype), where + ": shape overflows");
      const uint64_t expected = numel * dtype_size(t.dtype);
      require(end - begin == expected, where + ": data_offsets span " + std::to_string(end - begin) +
                                           " bytes, expected " + std::to_string(expected) + " for " + dt +
                                           " of shape " + t.shape_string());
      t.bytes = bytes_.data() + data_begin + begin;
      t.nbytes = static_cast<std::size_t>(expected);
      tensors_.push_back(std::move(t));
      offsets_.push_back({begin, end});
    }
    // Sort by offset and demand that the tensors tile the buffer exactly.
    std::vector<std::size_t> order(tensors_.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return offsets_[a] < offsets_[b];
    });
    uint64_t cursor = 0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto [b, e] = offsets_[order[k]];
      const std::string& name = tensors_[order[k]].name;
      if (b < cursor)
        throw Error(origin_ + ": tensor '" + name + "' data_offsets [" + std::to_string(b) + ", " +
                    std::to_string(e) + "] overlap tensor '" + tensors_[order[k - 1]].name + "'");
      if (b > cursor)
        throw Error(origin_ + ": gap in the data buffer before tensor '" + name + "' (bytes " +
                    std::to_string(cursor) + " to " + std::to_string(b) + " belong to no tensor)");
      cursor = e;
    }
    require(cursor == buffer_size, origin_ + ": " + std::to_string(buffer_size - cursor) +
                                       " trailing bytes after the last tensor");
    std::vector<TensorView> sorted;
    for (std::size_t k : order) sorted.push_back(std::move(tensors_[k]));
    tensors_ = std::move(sorted);
    offsets_.clear();
    for (std::size_t i = 0; i < tensors_.size(); ++i) by_name_[tensors_[i].name] = i;
  }

  std::string origin_;
  std::vector<unsigned char> bytes_;
  std::vector<TensorView> tensors_;
  std::vector<std::pair<uint64_t, uint64_t>> offsets_;
  std::map<std::string, std::size_t> by_name_;
  std::map<std::string, std::string> metadata_;
};

/// One tensor to write: name, shape and float32 data (row-major).
struct TensorToWrite {
  std::string name;
  std::vector<int64_t> shape;
  std::vector<float> values;
};

/// Serialises float32 tensors (in the given order) and string metadata to safetensors bytes.
inline std::vector<unsigned char> serialize_safetensors(const std::vector<TensorToWrite>& tensors,
                                                        const std::map<std::string, std::string>& metadata = {}) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  for (const auto& t : tensors) {
    const int64_t numel = std::accumulate(t.shape.begin(), t.shape.end(), int64_t{1}, std::multiplies<>());
    require(numel == static_cast<int64_t>(t.values.size()),
            "serialize_safetensors: tensor '" + t.name + "' has " + std::to_string(t.values.size()) +
                " values for " + std::to_string(numel) + " elements");
    const uint64_t nbytes = t.values.size() * sizeof(float);
    header[t.name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + nbytes}}};
    offset += nbytes;
  }
  std::string h = header.dump();
  while ((8 + h.size()) % 8 != 0) h.push_back(' ');  // keep the buffer 8-byte aligned, as the spec allows
  std::vector<unsigned char> out(8 + h.size() + offset);
  const uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  std::memcpy(out.data() + 8, h.data(), h.size());
  unsigned char* p = out.data() + 8 + h.size();
  for (const auto& t : tensors) {
    if (!t.values.empty()) std::memcpy(p, t.values.data(), t.values.size() * sizeof(float));  // data() may be null
    p += t.values.size() * sizeof(float);
  }
  return out;
}

/// Writes float32 tensors to `path`; throws roft::Error if the file cannot be written.
inline void write_safetensors(const std::string& path, const std::vector<TensorToWrite>& tensors,
                              const std::map<std::string, std::string>& metadata = {}) {
  const auto bytes = serialize_safetensors(tensors, metadata);
  std::ofstream f(path, std::ios::binary);
  require(f.good(), path + ": cannot open for writing");
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  require(f.good(), path + ": write failed");
}

}  // namespace roft::io
