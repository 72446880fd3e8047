// mocap/mvn_receiver.hpp: assembling MVN datagrams into body frames, with counts of what was rejected and why.
#pragma once

#include <array>
#include <bitset>
#include <cstdint>
#include <span>

#include "prescient/mocap/frame.hpp"
#include "prescient/mocap/mvn_protocol.hpp"

namespace prescient::mocap {

// what a receiver assembles (fixed once built)
struct ReceiverConfig {
  std::uint8_t character_id = 0;    // datagrams of other characters are counted and dropped
  bool expect_joint_angles = false;  // a frame is complete only with its 20 message (else 20 is "not expected")
  bool expect_com = false;           // a frame is complete only with its 24 message (else 24 is "not expected")
  int max_logs_per_s = 5;            // rejected datagrams logged (spdlog) per second at most; the rest are counted
};

// what a receiver has seen since it was built
struct ReceiverCounts {
  std::uint64_t datagrams = 0;  // pushed
  // valid and used: merged into a frame, or a later part of a sample already handed out (parts_after_frame)
  std::uint64_t accepted = 0;
  // (kHeaderLayoutCount) accepted datagrams by the layout of their header bytes 17-23, indexed by HeaderLayout
  std::array<std::uint64_t, kHeaderLayoutCount> accepted_by_layout{};
  // accepted datagrams of a sample already handed out that carried nothing it keeps (the finger segments or props
  // MVN sends after the body in a second datagram, or further joint pairs): their items are counted as skipped
  std::uint64_t parts_after_frame = 0;
  // (kDatagramStatusCount) rejected datagrams by reason, indexed by DatagramStatus; rejected[kOk] stays 0
  std::array<std::uint64_t, kDatagramStatusCount> rejected{};
  std::uint64_t frames_completed = 0;  // frames handed out
  std::uint64_t frames_dropped = 0;    // samples superseded by a newer sample counter before they were complete
  // (kSkippedItemCount) valid items of accepted datagrams not kept, by SkippedItem
  std::array<std::uint64_t, kSkippedItemCount> items_skipped{};
  std::uint64_t logs_suppressed = 0;   // rejections not logged because of max_logs_per_s

  // all rejected datagrams
  std::uint64_t rejected_total() const;
  // the rejected datagrams of one reason
  std::uint64_t rejected_by(DatagramStatus status) const { return rejected[static_cast<std::size_t>(status)]; }
  // the accepted datagrams of one header layout
  std::uint64_t accepted_with(HeaderLayout layout) const {
    return accepted_by_layout[static_cast<std::size_t>(layout)];
  }
  // all skipped items
  std::uint64_t items_skipped_total() const { return items_skipped[0] + items_skipped[1] + items_skipped[2]; }
  // the skipped items of one reason
  std::uint64_t items_skipped_by(SkippedItem reason) const { return items_skipped[static_cast<std::size_t>(reason)]; }
};

// the outcome of one push
struct PushResult {
  DatagramStatus status = DatagramStatus::kOk;  // kOk: accepted; otherwise why it was rejected
  bool frame_ready = false;                     // this datagram completed a frame, written to the caller's frame
};

// assembles the messages of one sample counter (02, and 20 / 24 when configured, each possibly split over several
// datagrams, in any order) into a BodyFrame, from headers of either layout. A frame is handed out as soon as it is
// complete: all 23 segments, and all 22 joints and the centre of mass when expected. A sample still incomplete
// when a newer sample counter arrives is dropped (counted). A later datagram of the sample last handed out is
// accepted when it carries nothing the frame keeps (fingers, props: parts_after_frame), once per message type and
// datagram index; one that carries parts of it again, and any datagram of an older sample, is stale (sample
// counters compare modulo 2^32, so they may wrap). Time codes are carried through whatever their origin (start of
// the recording or of the day). No allocation after construction; the spdlog call on a rejection is rate-limited.
class MvnReceiver {
 public:
  explicit MvnReceiver(const ReceiverConfig& config = {});

  // feeds one datagram received at now_s (a monotonic time [s], for the log rate only). [out] frame is written
  // only when the result says frame_ready.
  PushResult push(std::span<const std::uint8_t> datagram, double now_s, BodyFrame& frame);

  // counts so far
  const ReceiverCounts& counts() const { return counts_; }
  // the configuration it was built with
  const ReceiverConfig& config() const { return config_; }

 private:
  // the datagrams of one sample seen so far, by message type (02, 20, 24) and datagram index
  using PartsSeen = std::array<std::bitset<128>, 3>;

  PushResult reject(DatagramStatus status, std::size_t bytes, double now_s);
  PushResult accept();
  void start_sample(const MvnHeader& header);
  // whether parts already holds the current message's (type, index), and marks it
  bool seen_before(PartsSeen& parts);

  const ReceiverConfig config_;
  ReceiverCounts counts_;
  MvnMessage message_;  // scratch of the datagram being parsed
  // the sample being assembled
  bool in_progress_ = false;
  std::uint32_t sample_counter_ = 0;
  std::uint32_t time_code_ms_ = 0;
  BodyFrame assembling_;
  std::bitset<kSegmentCount> segments_;
  std::bitset<kJointCount> joints_;
  bool com_ = false;
  PartsSeen parts_;
  // the last sample handed out
  bool completed_any_ = false;
  std::uint32_t last_completed_ = 0;
  std::uint32_t completed_time_code_ms_ = 0;
  PartsSeen completed_parts_;
  // log rate limiting: rejections logged in the current one-second window
  double log_window_start_s_ = 0.0;
  int logs_in_window_ = 0;
  bool log_window_open_ = false;
};

}  // namespace prescient::mocap
