// roft/flow/raft_flow.hpp — roft's CPU RAFT as a Flow policy.
//
// RaftFlow<Model> owns a RAFT model (RaftSmall, RaftLarge, or their on-demand-correlation
// variants) and runs it on the sequence with raft::VideoFlow: each frame is encoded once, the
// previous pair's flow warm-starts the next, and the flow is read only at the query points (the
// sparse evaluator; the full-resolution field is never formed). RAFT gives an estimate everywhere,
// so ok[i] is 1 for every finite result; leaving the image and outliers are the tracker's business.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "roft/flow/flow_policy.hpp"
#include "roft/io/image.hpp"
#include "roft/io/safetensors.hpp"
#include "roft/raft/model.hpp"
#include "roft/raft/video.hpp"

namespace roft::flow {

template <class Model>
class RaftFlow {
 public:
  /// Loads the model from roft's safetensors weights (see weights_tools/convert_checkpoint.py).
  explicit RaftFlow(const std::string& weights_path, const raft::VideoOptions& options = {})
      : model_(std::make_unique<Model>(weights_path)), video_(std::make_unique<raft::VideoFlow<Model>>(*model_, options)),
        options_(options) {}
  /// From weights already read (e.g. to look at their metadata first).
  explicit RaftFlow(const io::SafetensorsFile& weights, const raft::VideoOptions& options = {})
      : model_(std::make_unique<Model>(weights)), video_(std::make_unique<raft::VideoFlow<Model>>(*model_, options)),
        options_(options) {}

  void reset(const cv::Mat& first) {
    check_image(first);
    video_->reset(io::mat_to_tensor(first));
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    check_image(next);
    require(flow.size() == queries.size() && ok.size() == queries.size(),
            "RaftFlow: queries, flow and ok must have the same length");
    video_->track(io::mat_to_tensor(next), queries, flow);
    for (std::size_t i = 0; i < flow.size(); ++i) ok[i] = std::isfinite(flow[i].x()) && std::isfinite(flow[i].y());
  }

  const raft::VideoOptions& options() const { return options_; }
  /// The last pair's RAFT result at the working resolution (for dense visualisation).
  const raft::FlowResult& last() const { return video_->last(); }

 private:
  static void check_image(const cv::Mat& img) {
    require(!img.empty() && img.type() == CV_8UC1,
            "RaftFlow: expected a non-empty 8-bit single-channel image, got type " + std::to_string(img.type()));
  }

  std::unique_ptr<Model> model_;
  std::unique_ptr<raft::VideoFlow<Model>> video_;
  raft::VideoOptions options_;
};

}  // namespace roft::flow
