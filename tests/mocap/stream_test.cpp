// mocap/stream_test.cpp: tests of playing recordings as MVN datagrams: pacing, counters, and live loopback runs.
#include "prescient/mocap/stream.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "mocap_test_util.hpp"
#include "prescient/mocap/mvn_receiver.hpp"

namespace prescient::mocap {
namespace {

using testing::frames_bit_equal;
using testing::kPutasideBox;

// a clock that jumps to each deadline at once, recording them
class FakeClock final : public Clock {
 public:
  std::int64_t now_ns() override { return now_; }
  bool sleep_until_ns(std::int64_t deadline_ns) override {
    deadlines.push_back(deadline_ns);
    if (deadline_ns > now_) now_ = deadline_ns;
    return true;
  }
  std::int64_t now_ = 1'000'000'000;
  std::vector<std::int64_t> deadlines;
};

// a loopback receiver socket with a large kernel buffer
net::UdpSocket receiver_socket() {
  net::UdpSocket socket(net::Endpoint{net::kLoopbackAddress, 0});
  socket.set_receive_buffer_bytes(8 << 20);
  return socket;
}

// receives datagrams until `frames` frames are complete or nothing arrives for timeout; returns the frames in order
std::vector<BodyFrame> receive_frames(net::UdpSocket& socket, MvnReceiver& receiver, std::size_t frames,
                                      std::chrono::milliseconds timeout) {
  std::vector<BodyFrame> out;
  out.reserve(frames);
  std::vector<std::uint8_t> buffer(kMaxDatagramBytes + 1);
  BodyFrame frame;
  while (out.size() < frames) {
    const net::Received r = socket.receive(buffer, timeout);
    if (r.status == net::ReceiveStatus::kTimeout) break;
    if (!r.ok()) continue;
    if (receiver.push(std::span<const std::uint8_t>(buffer.data(), r.size_bytes), 0.0, frame).frame_ready) {
      out.push_back(frame);
    }
  }
  return out;
}

// the frame a receiver should reconstruct for frame k of a stream
BodyFrame expected_frame(const Recording& recording, const StreamOptions& options, std::int64_t k) {
  BodyFrame frame;
  read_stream_frame(recording, options, k, frame);
  return round_to_float32(frame);
}

TEST(Stream, DeadlinesAreAbsoluteFromTheStart) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0);
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  StreamOptions options;
  options.speed = 2.0;
  options.max_frames = 50;
  const StreamStats stats = stream_recording(recording, options, tx, rx.local_endpoint(), clock);
  EXPECT_EQ(stats.frames, 50);
  EXPECT_EQ(stats.datagrams, 50);
  EXPECT_EQ(stats.bytes, 50 * static_cast<std::int64_t>(kPoseDatagramBytes));
  ASSERT_EQ(clock.deadlines.size(), 49u);  // frame 0 is due at the start
  for (std::size_t k = 1; k <= 49; ++k) {
    EXPECT_EQ(clock.deadlines[k - 1], 1'000'000'000 + std::llround(static_cast<double>(k) * 1e9 / 120.0));
  }
  EXPECT_NEAR(stats.achieved_rate_hz(), 120.0, 1e-6);
  EXPECT_EQ(stats.late_frames, 0);
}

TEST(Stream, FakeClockRunOverLoopbackReconstructsEveryFrameBitExactly) {
  const Recording recording = load_recording(kPutasideBox / "p1.csv", 60.0, kPutasideBox / "1.csv");
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  StreamOptions options;  // time codes since the start of the recording: 0, 17, 33, 50, ...
  const StreamStats stats = stream_recording(recording, options, tx, rx.local_endpoint(), clock);
  ASSERT_EQ(stats.frames, recording.n_frames());
  EXPECT_EQ(stats.datagrams, 2 * stats.frames);
  MvnReceiver receiver({.expect_joint_angles = true});
  const std::vector<BodyFrame> frames =
      receive_frames(rx, receiver, static_cast<std::size_t>(recording.n_frames()), std::chrono::milliseconds(500));
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(recording.n_frames()));
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_TRUE(frames_bit_equal(frames[k], expected_frame(recording, options, static_cast<std::int64_t>(k))))
        << "frame " << k;
  }
  EXPECT_EQ(frames[0].time_code_ms, 0u);
  EXPECT_EQ(frames[1].time_code_ms, 17u);
  EXPECT_EQ(frames[2].time_code_ms, 33u);
  EXPECT_EQ(frames[60].time_code_ms, 1000u);
  EXPECT_EQ(receiver.counts().rejected_total(), 0u);
}

TEST(Stream, MixedLayoutsOfOtherMvnVersionsReconstructEveryFrameBitExactly) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0, kPutasideBox / "7.csv");
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  StreamOptions options;
  options.layout = StreamLayout::kMixed;
  options.max_frames = 100;  // 20 of each of the 5 layouts
  const StreamStats stats = stream_recording(recording, options, tx, rx.local_endpoint(), clock);
  // 02 + 20 per frame, and a finger part in 2 frames of 5
  ASSERT_EQ(stats.datagrams, 100 * 2 + 40);
  std::vector<std::vector<std::uint8_t>> datagrams;
  std::vector<std::uint8_t> buffer(kMaxDatagramBytes + 1);
  for (net::Received r; (r = rx.receive(buffer, std::chrono::milliseconds(500))).ok();) {
    datagrams.emplace_back(buffer.begin(), buffer.begin() + static_cast<long>(r.size_bytes));
    if (datagrams.size() == 240u) break;
  }
  ASSERT_EQ(datagrams.size(), 240u);

  // with joint angles: each frame completes on its MXTP20, after the finger part
  MvnReceiver with_joints({.expect_joint_angles = true, .max_logs_per_s = 0});
  // the pose only: a frame completes on its body segments, the finger part comes after it
  MvnReceiver pose_only({.max_logs_per_s = 0});
  std::vector<BodyFrame> frames;
  std::uint64_t pose_frames = 0;
  BodyFrame frame;
  for (const auto& d : datagrams) {
    if (with_joints.push(d, 0.0, frame).frame_ready) frames.push_back(frame);
    if (pose_only.push(d, 0.0, frame).frame_ready) ++pose_frames;
  }
  ASSERT_EQ(frames.size(), 100u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_TRUE(frames_bit_equal(frames[k], expected_frame(recording, options, static_cast<std::int64_t>(k))))
        << "frame " << k;
  }
  const ReceiverCounts& c = with_joints.counts();
  EXPECT_EQ(c.rejected_total(), 0u);
  EXPECT_EQ(c.accepted, 240u);
  // legacy headers on frames 1 and 4 of every 5: 20 x 2 + 20 x 3 datagrams
  EXPECT_EQ(c.accepted_with(HeaderLayout::kLegacy), 100u);
  EXPECT_EQ(c.accepted_with(HeaderLayout::kCurrent), 140u);
  EXPECT_EQ(c.parts_after_frame, 0u);
  EXPECT_EQ(c.items_skipped_by(SkippedItem::kPropOrFingerSegment), 40u * 40u);
  EXPECT_EQ(c.items_skipped_by(SkippedItem::kOtherBodyJoint), 40u * 6u);

  const ReceiverCounts& p = pose_only.counts();
  EXPECT_EQ(pose_frames, 100u);
  EXPECT_EQ(p.rejected_total(), p.rejected_by(DatagramStatus::kNotExpected));
  EXPECT_EQ(p.rejected_by(DatagramStatus::kNotExpected), 100u);  // the MXTP20s
  EXPECT_EQ(p.parts_after_frame, 40u);  // taken, not stale
  EXPECT_EQ(p.items_skipped_by(SkippedItem::kPropOrFingerSegment), 40u * 40u);
}

TEST(Stream, LiveRunAt50xOverLoopbackDeliversEveryFrameInOrderBitExactly) {
  const Recording recording = load_recording(kPutasideBox / "p1.csv", 60.0, kPutasideBox / "1.csv");
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  StreamOptions options;
  options.speed = 50.0;  // 3000 frames/s, 6000 datagrams/s
  options.time_code_origin_ms = 45'296'789;  // 12:34:56.789: a receiver takes time codes since midnight too
  const auto n = static_cast<std::size_t>(recording.n_frames());
  MvnReceiver receiver({.expect_joint_angles = true});
  std::vector<BodyFrame> frames;
  std::thread listener([&] { frames = receive_frames(rx, receiver, n, std::chrono::milliseconds(3000)); });
  MonotonicClock clock;
  const StreamStats stats = stream_recording(recording, options, tx, rx.local_endpoint(), clock);
  listener.join();
  ASSERT_EQ(stats.frames, recording.n_frames());
  ASSERT_EQ(frames.size(), n) << receiver.counts().frames_dropped << " dropped";
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_TRUE(frames_bit_equal(frames[k], expected_frame(recording, options, static_cast<std::int64_t>(k))))
        << "frame " << k;
  }
  EXPECT_EQ(receiver.counts().rejected_total(), 0u);
  EXPECT_EQ(receiver.counts().frames_dropped, 0u);
  std::printf("  live x50: %lld frames, %lld datagrams, %lld bytes in %.4f s: %.1f frames/s (target 3000), "
              "%.0f datagrams/s, max lateness %.3f ms, %lld late\n",
              static_cast<long long>(stats.frames), static_cast<long long>(stats.datagrams),
              static_cast<long long>(stats.bytes), stats.elapsed_s, stats.achieved_rate_hz(),
              stats.datagrams_per_s(), stats.max_lateness_s * 1e3, static_cast<long long>(stats.late_frames));
  EXPECT_GT(stats.achieved_rate_hz(), 0.5 * 3000.0);  // absolute deadlines: the rate holds unless the host stalls
}

TEST(Stream, LoopKeepsCountersAndTimeCodeIncreasing) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0);
  const std::int64_t n = recording.n_frames();
  StreamOptions options;
  options.loop = true;
  options.time_code_origin_ms = 86'400'000u - 1000u;  // since the start: no wrap at midnight
  BodyFrame frame, first;
  read_stream_frame(recording, options, n + 3, frame);
  read_frame(recording, 3, first);
  EXPECT_EQ(frame.sample_counter, static_cast<std::uint32_t>(n + 3));
  EXPECT_TRUE(testing::bits_equal("position", frame.segment_position_m, first.segment_position_m));
  const std::int64_t offset_ms = std::llround(static_cast<double>(n + 3) * 1000.0 / 60.0);
  EXPECT_EQ(frame.time_code_ms, static_cast<std::uint32_t>(86'400'000 - 1000 + offset_ms));

  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  options.max_frames = 2 * n + 5;
  const StreamStats stats = stream_recording(recording, options, tx, rx.local_endpoint(), clock);
  EXPECT_EQ(stats.frames, 2 * n + 5);
  MvnReceiver receiver;
  const std::vector<BodyFrame> frames =
      receive_frames(rx, receiver, static_cast<std::size_t>(2 * n + 5), std::chrono::milliseconds(500));
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(2 * n + 5));
  EXPECT_EQ(frames.back().sample_counter, static_cast<std::uint32_t>(2 * n + 4));
  EXPECT_EQ(receiver.counts().frames_dropped, 0u);
}

TEST(Stream, StopFlagEndsTheStream) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0);
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  std::atomic<bool> stop{true};
  StreamOptions options;
  options.loop = true;
  EXPECT_EQ(stream_recording(recording, options, tx, rx.local_endpoint(), clock, &stop).frames, 0);
}

TEST(Stream, ProgressIsReportedAtMostOncePerInterval) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0);
  net::UdpSocket rx = receiver_socket();
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  StreamOptions options;
  options.max_frames = 181;  // 3 s of recording at x1
  int calls = 0;
  stream_recording(recording, options, tx, rx.local_endpoint(), clock, nullptr,
                   [&](const StreamStats&) { ++calls; });
  EXPECT_EQ(calls, 3);
}

TEST(Stream, NonPositiveSpeedIsRefused) {
  const Recording recording = load_recording(kPutasideBox / "p7.csv", 60.0);
  net::UdpSocket tx(net::Endpoint{net::kLoopbackAddress, 0});
  FakeClock clock;
  StreamOptions options;
  options.speed = 0.0;
  EXPECT_THROW(stream_recording(recording, options, tx, tx.local_endpoint(), clock), std::invalid_argument);
}

}  // namespace
}  // namespace prescient::mocap
