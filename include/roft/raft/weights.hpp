// roft/raft/weights.hpp — loading a model's parameters from a safetensors file, checked against
// the architecture.
//
// A model reports each of its parameters to a visitor as `tensor(name, shape, dst)` (canonical
// names, see weights_tools/roft_weights.py). `WeightLoader` copies the file's tensor of that name
// into `dst` after checking its dtype (F32) and shape, and `finish()` then rejects tensors the
// architecture does not have. The first mismatch is reported with the file, the tensor name, what
// was found and what was expected. If the file's metadata names an architecture
// (`__metadata__.architecture`, written by the converter) it must be the model's.
#pragma once

#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/io/safetensors.hpp"

namespace roft::raft {

namespace internal {
inline std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}
}  // namespace internal

class WeightLoader {
 public:
  WeightLoader(const io::SafetensorsFile& file, std::string architecture)
      : file_(file), arch_(std::move(architecture)) {
    auto it = file.metadata().find("architecture");
    if (it != file.metadata().end())
      require(it->second == arch_, file.origin() + ": holds " + it->second + " weights, the model is " + arch_);
  }

  void tensor(const std::string& name, const std::vector<int64_t>& shape, float* dst) {
    const io::TensorView* t = file_.find(name);
    require(t != nullptr, file_.origin() + ": missing tensor '" + name + "' (expected F32 " +
                              internal::shape_str(shape) + " for " + arch_ + ")");
    require(t->dtype == io::DType::F32, file_.origin() + ": tensor '" + name + "' has dtype " +
                                            io::dtype_name(t->dtype) + ", expected F32");
    require(t->shape == shape, file_.origin() + ": tensor '" + name + "' has shape " + t->shape_string() +
                                   ", expected " + internal::shape_str(shape) + " for " + arch_);
    require(used_.insert(name).second, file_.origin() + ": tensor '" + name + "' requested twice");
    if (t->nbytes) std::memcpy(dst, t->bytes, t->nbytes);
  }

  /// Throws if the file holds a tensor that no parameter asked for.
  void finish() const {
    for (const auto& t : file_.tensors())
      require(used_.count(t.name) == 1,
              file_.origin() + ": unknown tensor '" + t.name + "' " + t.shape_string() + " (not part of " + arch_ + ")");
  }

 private:
  const io::SafetensorsFile& file_;
  std::string arch_;
  std::set<std::string> used_;
};

/// Records the parameter list of a model (names and shapes, in visiting order).
struct ParameterList {
  struct Entry {
    std::string name;
    std::vector<int64_t> shape;
  };
  std::vector<Entry> entries;
  void tensor(const std::string& name, const std::vector<int64_t>& shape, float*) { entries.push_back({name, shape}); }
  int64_t count() const {
    int64_t n = 0;
    for (const auto& e : entries) {
      int64_t k = 1;
      for (auto d : e.shape) k *= d;
      n += k;
    }
    return n;
  }
};

}  // namespace roft::raft
