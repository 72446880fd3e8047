// runtime/operator_view.hpp: what the operator is shown — the robot's cameras as they arrive (RTP/VP8 through
// GStreamer's jitter buffer, latency d), next to a drawing of the operator's own pose at that instant — recorded
// to a WebM file (no display needed), one output frame per decoded camera frame, and a CSV of every frame shown.
//
//   receive thread: RTP -> on_rtp -> video::RtpVp8Decoder (its keyframe wishes -> take_keyframe_request -> PKEY)
//   view thread   : pop decoded frame -> read its id -> draw the operator's current command (side and front
//                   views of hands, pelvis, CoM) -> [pose | head camera | external camera] -> VideoFileWriter
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prescient/runtime/operator_node.hpp"

namespace prescient::runtime {

struct OperatorViewConfig {
  std::string video_path;     // the WebM file
  std::string frames_csv;     // one row per frame shown: shown_ns, frame_id (-1 when its strip did not read),
                              // capture_to_shown_s (from the robot's physics stamp of the frame; empty if unknown)
  int camera_width_px = 640;  // the robot's frame (both cameras side by side)
  int camera_height_px = 240;
  int pose_width_px = 320;    // the drawing of the operator's pose
  int latency_ms = 100;       // d of the video's jitter buffer
  double fps = 30.0;
};

// one pose drawing, in the command's signal names (right/left_hand_x/y/z, waist_z, com_x/y; others ignored):
// [out] rgb (width x height x 3), side view (x forward to the right, z up) on the left half, front view (y left
// to the left) on the right half, 1 px = 5 mm
void draw_pose(const std::vector<std::string>& names, std::span<const double> values, int width_px, int height_px,
               std::span<std::uint8_t> rgb);

class OperatorView final : public VideoSink {
 public:
  // current_command: the operator's command now (OperatorNode::current_command); throws std::runtime_error when
  // GStreamer's elements are missing or the file cannot be written
  OperatorView(const OperatorViewConfig& config, std::vector<std::string> names,
               std::function<int(std::span<double>)> current_command);
  ~OperatorView() override;
  OperatorView(const OperatorView&) = delete;
  OperatorView& operator=(const OperatorView&) = delete;

  void on_rtp(std::span<const std::uint8_t> datagram, std::int64_t arrival_ns) override;
  bool take_keyframe_request() override;
  void on_frame_captured(std::uint64_t frame_id, std::int64_t captured_ns) override;
  // stops the view thread and completes the file
  void finish();
  // frames shown, ids read, decoder counters, and capture_to_shown_s: the latency of every frame from the robot's
  // physics step it shows to its display here (render, encode, RTP through the relay, jitter buffer, decode, draw)
  nlohmann::json summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prescient::runtime
