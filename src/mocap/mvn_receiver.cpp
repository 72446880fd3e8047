// mocap/mvn_receiver.cpp: the MVN frame assembler and its rejection counts and rate-limited log.
#include "prescient/mocap/mvn_receiver.hpp"

#include <spdlog/spdlog.h>

namespace prescient::mocap {

namespace {

// a is after b, modulo 2^32 (serial-number arithmetic, RFC 1982)
bool is_after(std::uint32_t a, std::uint32_t b) { return a != b && static_cast<std::uint32_t>(a - b) < 0x80000000u; }

// statuses that are ordinary traffic of a real MVN installation (other avatars, message types not assembled):
// logged at debug level, the others at warning level
bool is_benign(DatagramStatus status) {
  return status == DatagramStatus::kOtherCharacter || status == DatagramStatus::kNotExpected ||
         status == DatagramStatus::kUnsupportedType;
}

}  // namespace

std::uint64_t ReceiverCounts::rejected_total() const {
  std::uint64_t total = 0;
  for (const std::uint64_t n : rejected) total += n;
  return total;
}

MvnReceiver::MvnReceiver(const ReceiverConfig& config) : config_(config) {}

PushResult MvnReceiver::reject(DatagramStatus status, std::size_t bytes, double now_s) {
  ++counts_.rejected[static_cast<std::size_t>(status)];
  if (!log_window_open_ || now_s - log_window_start_s_ >= 1.0 || now_s < log_window_start_s_) {
    log_window_open_ = true;
    log_window_start_s_ = now_s;
    logs_in_window_ = 0;
  }
  if (logs_in_window_ >= config_.max_logs_per_s) {
    ++counts_.logs_suppressed;
    return PushResult{status, false};
  }
  ++logs_in_window_;
  const MvnHeader& h = message_.header;
  const auto level = is_benign(status) ? spdlog::level::debug : spdlog::level::warn;
  if (message_.header_decoded) {
    spdlog::log(level, "mvn: rejected a datagram of {} bytes ({}): MXTP{:02d}, sample {}, character {}", bytes,
                to_string(status), h.message_type, h.sample_counter, h.character_id);
  } else {
    spdlog::log(level, "mvn: rejected a datagram of {} bytes ({})", bytes, to_string(status));
  }
  return PushResult{status, false};
}

void MvnReceiver::start_sample(const MvnHeader& header) {
  in_progress_ = true;
  sample_counter_ = header.sample_counter;
  time_code_ms_ = header.time_code_ms;
  segments_.reset();
  joints_.reset();
  com_ = false;
  for (auto& p : parts_) p.reset();
}

bool MvnReceiver::seen_before(PartsSeen& parts) {
  const MvnHeader& h = message_.header;
  const std::size_t type = h.message_type == kMessagePoseQuaternion ? 0 : h.message_type == kMessageJointAngles ? 1 : 2;
  const auto index = static_cast<std::size_t>(h.datagram_index());
  const bool seen = parts[type].test(index);
  parts[type].set(index);
  return seen;
}

PushResult MvnReceiver::accept() {
  ++counts_.accepted;
  ++counts_.accepted_by_layout[static_cast<std::size_t>(message_.header.layout)];
  for (std::size_t r = 0; r < kSkippedItemCount; ++r) {
    counts_.items_skipped[r] += static_cast<std::uint64_t>(message_.skipped[r]);
  }
  return PushResult{DatagramStatus::kOk, false};
}

PushResult MvnReceiver::push(std::span<const std::uint8_t> datagram, double now_s, BodyFrame& frame) {
  ++counts_.datagrams;
  if (const DatagramStatus status = parse_datagram(datagram, message_); status != DatagramStatus::kOk) {
    return reject(status, datagram.size(), now_s);
  }
  const MvnHeader& h = message_.header;
  if (h.character_id != config_.character_id) return reject(DatagramStatus::kOtherCharacter, datagram.size(), now_s);
  if ((h.message_type == kMessageJointAngles && !config_.expect_joint_angles) ||
      (h.message_type == kMessageCentreOfMass && !config_.expect_com)) {
    return reject(DatagramStatus::kNotExpected, datagram.size(), now_s);
  }
  if (completed_any_ && h.sample_counter == last_completed_) {
    // a later part of the sample handed out (fingers or props after the body): taken when it adds nothing the
    // frame keeps and is not a repeat; a repeated datagram is stale
    if (message_.carries_body()) return reject(DatagramStatus::kStale, datagram.size(), now_s);
    if (h.time_code_ms != completed_time_code_ms_) {
      return reject(DatagramStatus::kInconsistentSample, datagram.size(), now_s);
    }
    if (seen_before(completed_parts_)) return reject(DatagramStatus::kStale, datagram.size(), now_s);
    ++counts_.parts_after_frame;
    return accept();
  }
  if (completed_any_ && !is_after(h.sample_counter, last_completed_)) {
    return reject(DatagramStatus::kStale, datagram.size(), now_s);
  }
  if (in_progress_ && h.sample_counter != sample_counter_) {
    if (!is_after(h.sample_counter, sample_counter_)) return reject(DatagramStatus::kStale, datagram.size(), now_s);
    ++counts_.frames_dropped;  // the sample in progress will never complete
    in_progress_ = false;
  }
  if (in_progress_ && h.time_code_ms != time_code_ms_) {
    return reject(DatagramStatus::kInconsistentSample, datagram.size(), now_s);
  }
  // a part carried twice (a duplicated datagram of a split message) is rejected whole, before anything is merged;
  // so is a repeated datagram that carries nothing the frame keeps (known by its type and index)
  if (in_progress_ && ((segments_ & message_.segments).any() || (joints_ & message_.joints).any() ||
                       (com_ && message_.com))) {
    return reject(DatagramStatus::kDuplicateItem, datagram.size(), now_s);
  }
  if (!in_progress_) start_sample(h);
  if (seen_before(parts_) && !message_.carries_body()) {
    return reject(DatagramStatus::kDuplicateItem, datagram.size(), now_s);
  }

  for (int s = 0; s < kSegmentCount; ++s) {
    if (!message_.segments.test(static_cast<std::size_t>(s))) continue;
    assembling_.segment_position_m.col(s) = message_.values.segment_position_m.col(s);
    assembling_.segment_orientation_wxyz.col(s) = message_.values.segment_orientation_wxyz.col(s);
  }
  for (int j = 0; j < kJointCount; ++j) {
    if (message_.joints.test(static_cast<std::size_t>(j))) {
      assembling_.joint_angle_deg.col(j) = message_.values.joint_angle_deg.col(j);
    }
  }
  if (message_.com) assembling_.com_position_m = message_.values.com_position_m;
  segments_ |= message_.segments;
  joints_ |= message_.joints;
  com_ = com_ || message_.com;
  accept();

  const bool complete =
      segments_.all() && (!config_.expect_joint_angles || joints_.all()) && (!config_.expect_com || com_);
  if (!complete) return PushResult{DatagramStatus::kOk, false};
  frame = assembling_;
  frame.sample_counter = sample_counter_;
  frame.time_code_ms = time_code_ms_;
  frame.has_joint_angles = config_.expect_joint_angles;
  frame.has_com = config_.expect_com;
  if (!frame.has_joint_angles) frame.joint_angle_deg.setZero();
  if (!frame.has_com) frame.com_position_m.setZero();
  in_progress_ = false;
  completed_any_ = true;
  last_completed_ = sample_counter_;
  completed_time_code_ms_ = time_code_ms_;
  completed_parts_ = parts_;
  ++counts_.frames_completed;
  return PushResult{DatagramStatus::kOk, true};
}

}  // namespace prescient::mocap
