// video/file_writer.hpp: RGB frames to a WebM (VP8) file that browsers play offline (an HTML <video> tag):
// appsrc ! videoconvert ! vp8enc ! webmmux ! filesink.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace prescient::video {

// one WebM file, written as frames arrive. Not thread-safe (one writer thread). The destructor finishes the file
// if finish() was not called, swallowing errors: call finish() to see them.
class VideoFileWriter {
 public:
  // opens path for writing (frames of width_px x height_px at fps); std::runtime_error naming the missing element
  // or the failure, std::invalid_argument on bad sizes
  VideoFileWriter(const std::string& path, int width_px, int height_px, double fps, int bitrate_kbps = 2000);
  ~VideoFileWriter();
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // appends one frame rgb (height_px x width_px x 3, else std::invalid_argument), timed n / fps. Waits (at most
  // timeout, then std::runtime_error) while more than a few frames are still being encoded; std::runtime_error on
  // an error of the pipeline or after finish()
  void write(std::span<const std::uint8_t> rgb, std::chrono::milliseconds timeout = std::chrono::seconds(10));

  // ends the stream and waits (at most timeout) until the file is complete; std::runtime_error on an error of
  // the pipeline or on timeout. A second call does nothing.
  void finish(std::chrono::milliseconds timeout = std::chrono::seconds(30));

  // frames written so far
  std::int64_t frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prescient::video
