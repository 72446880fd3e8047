// mocap/mvn_protocol_fuzz_test.cpp: a seeded corpus of mutated MVN datagrams through the parser and the receiver.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "mocap_test_util.hpp"
#include "prescient/mocap/mvn_protocol.hpp"
#include "prescient/mocap/mvn_receiver.hpp"

namespace prescient::mocap {
namespace {

using testing::Bytes;
using testing::put_f32;

// what a mutation is expected to give
enum class Expect { kAnything, kTruncated, kOversized, kNonFinite };

struct Case {
  Bytes bytes;
  Expect expect = Expect::kAnything;
};

// the valid datagrams mutations start from: pose, joint angles and centre of mass of a few random frames, a pose
// with a prop, a pose split in two datagrams; and the layouts of other MVN versions, written from the
// specification's byte layout: the legacy header (bytes 17-23 zero) of each message, joint angles with the 6
// ergonomic pairs (28 items) in both layouts, a finger part (40 segments, declared; and undeclared, legacy)
std::vector<Bytes> seeds(std::mt19937& rng) {
  std::vector<Bytes> out;
  for (std::uint32_t n = 0; n < 4; ++n) {
    SampleDatagrams d;
    EXPECT_EQ(encode_sample(testing::random_frame(rng, n), 0, d), DatagramStatus::kOk);
    for (int i = 0; i < d.count; ++i) out.emplace_back(d.datagram(i).begin(), d.datagram(i).end());
  }
  Bytes with_prop = out[0];
  with_prop.insert(with_prop.end(), out[0].begin() + 24, out[0].begin() + 56);
  with_prop[24 + 23 * 32 + 3] = 24;
  with_prop[11] = 24;
  with_prop[18] = 1;
  with_prop[22] = static_cast<std::uint8_t>((24 * 32) >> 8);
  with_prop[23] = static_cast<std::uint8_t>(24 * 32);
  out.push_back(with_prop);
  Bytes first_half(out[0].begin(), out[0].begin() + 24 + 12 * 32);
  first_half[10] = 0;
  first_half[11] = 12;
  first_half[22] = static_cast<std::uint8_t>((12 * 32) >> 8);
  first_half[23] = static_cast<std::uint8_t>(12 * 32);
  out.push_back(first_half);

  const BodyFrame f = round_to_float32(testing::random_frame(rng, 9));
  for (const bool legacy : {true, false}) {
    const testing::SpecHeader pose{.message_type = 2, .sample_counter = 9, .time_code_ms = 150, .legacy = legacy};
    testing::SpecHeader joints = pose, com = pose;
    joints.message_type = 20;
    com.message_type = 24;
    if (legacy) {
      out.push_back(testing::spec_pose(pose, f));
      out.push_back(testing::spec_joints(joints, f));
      out.push_back(testing::spec_com(com, f));
    }
    out.push_back(testing::spec_joints(joints, f, 6));
    testing::SpecHeader fingers = pose;
    fingers.datagram_counter = 0x81;
    if (!legacy) fingers.finger_segments = 40;
    out.push_back(testing::spec_fingers(fingers, f, 40, 14));
  }
  return out;
}

// offsets of the float values of a valid seed (positions, quaternions, angles), by its message type
std::vector<std::size_t> float_offsets(const Bytes& b) {
  std::vector<std::size_t> at;
  const int type = (b[4] - '0') * 10 + (b[5] - '0');
  const std::size_t items = b[11];
  for (std::size_t i = 0; i < items; ++i) {
    if (type == kMessagePoseQuaternion) {
      for (std::size_t k = 0; k < 7; ++k) at.push_back(24 + i * 32 + 4 + 4 * k);
    } else if (type == kMessageJointAngles) {
      for (std::size_t k = 0; k < 3; ++k) at.push_back(24 + i * 20 + 8 + 4 * k);
    } else {
      for (std::size_t k = 0; k < 3; ++k) at.push_back(24 + 4 * k);
    }
  }
  return at;
}

// the corpus: bit flips, truncations at every length, extensions, random header fields, huge item counts,
// non-finite floats, random bytes behind a valid ID, and a few oversized datagrams
std::vector<Case> corpus(std::uint32_t seed) {
  std::mt19937 rng(seed);
  const std::vector<Bytes> base = seeds(rng);
  std::uniform_int_distribution<int> byte(0, 255);
  const auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  std::vector<Case> cases;
  for (const Bytes& b : base) cases.push_back({b, Expect::kAnything});
  // bit flips: 1 to 8 bits anywhere
  for (int n = 0; n < 4000; ++n) {
    Bytes b = base[pick(base.size())];
    const std::size_t flips = 1 + pick(8);
    for (std::size_t f = 0; f < flips; ++f) b[pick(b.size())] ^= static_cast<std::uint8_t>(1u << pick(8));
    cases.push_back({std::move(b), Expect::kAnything});
  }
  // truncations at every length of every seed
  for (const Bytes& b : base) {
    for (std::size_t n = 0; n < b.size(); ++n) {
      cases.push_back({Bytes(b.begin(), b.begin() + static_cast<long>(n)), Expect::kTruncated});
    }
  }
  // extensions by 1 to 64 random bytes, the header unchanged
  for (int n = 0; n < 600; ++n) {
    Bytes b = base[pick(base.size())];
    const std::size_t extra = 1 + pick(64);
    for (std::size_t k = 0; k < extra; ++k) b.push_back(static_cast<std::uint8_t>(byte(rng)));
    cases.push_back({std::move(b), Expect::kOversized});
  }
  // random header fields: each of bytes 6..23 replaced with probability 1/3
  for (int n = 0; n < 2000; ++n) {
    Bytes b = base[pick(base.size())];
    for (std::size_t k = 6; k < 24; ++k) {
      if (pick(3) == 0) b[k] = static_cast<std::uint8_t>(byte(rng));
    }
    cases.push_back({std::move(b), Expect::kAnything});
  }
  // huge item counts, with the payload size left alone, made consistent, or the payload filled with random items
  for (int n = 0; n < 600; ++n) {
    Bytes b = base[pick(base.size())];
    const std::size_t items = 200 + pick(56);
    b[11] = static_cast<std::uint8_t>(items);
    const int mode = static_cast<int>(pick(3));
    if (mode >= 1) {
      const std::size_t payload = items * 32;
      b[22] = static_cast<std::uint8_t>(payload >> 8);
      b[23] = static_cast<std::uint8_t>(payload);
      if (mode == 2) {
        while (b.size() < 24 + payload) b.push_back(static_cast<std::uint8_t>(byte(rng)));
        b.resize(24 + payload);
      }
    }
    cases.push_back({std::move(b), Expect::kAnything});
  }
  // one float replaced by a NaN (quiet, signalling, with a payload) or an infinity
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::signaling_NaN(), std::bit_cast<float>(0x7fc12345u),
                            std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  for (int n = 0; n < 1500; ++n) {
    Bytes b = base[pick(base.size())];
    const std::vector<std::size_t> at = float_offsets(b);
    put_f32(b, at[pick(at.size())], specials[pick(std::size(specials))]);
    cases.push_back({std::move(b), Expect::kNonFinite});
  }
  // extreme but finite floats (denormals, the largest float, huge values) in 1 to 3 places
  const float extremes[] = {std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max(), 1e20f, -0.0f, 1e-30f};
  for (int n = 0; n < 600; ++n) {
    Bytes b = base[pick(base.size())];
    const std::vector<std::size_t> at = float_offsets(b);
    for (std::size_t k = 0, m = 1 + pick(3); k < m; ++k) {
      put_f32(b, at[pick(at.size())], extremes[pick(std::size(extremes))]);
    }
    cases.push_back({std::move(b), Expect::kAnything});
  }
  // random bytes of random length behind "MXTP" and a supported type
  const char* types[] = {"02", "20", "24"};
  for (int n = 0; n < 800; ++n) {
    Bytes b(6 + pick(1200));
    for (auto& x : b) x = static_cast<std::uint8_t>(byte(rng));
    const char* t = types[pick(3)];
    const Bytes id = {'M', 'X', 'T', 'P', static_cast<std::uint8_t>(t[0]), static_cast<std::uint8_t>(t[1])};
    std::copy(id.begin(), id.end(), b.begin());
    cases.push_back({std::move(b), Expect::kAnything});
  }
  // oversized: beyond 64 KiB
  for (std::size_t size : {kMaxDatagramBytes + 1, kMaxDatagramBytes + 100, std::size_t{200000}}) {
    Bytes b = base[0];
    b.resize(size, 0x41);
    cases.push_back({std::move(b), Expect::kOversized});
  }
  return cases;
}

// every value of an accepted message is within the protocol's bounds
void expect_sane(const MvnMessage& m) {
  for (int s = 0; s < kSegmentCount; ++s) {
    if (!m.segments.test(static_cast<std::size_t>(s))) continue;
    ASSERT_TRUE(m.values.segment_position_m.col(s).allFinite());
    ASSERT_LE(m.values.segment_position_m.col(s).cwiseAbs().maxCoeff(), kMaxAbsPositionM);
    ASSERT_NEAR(m.values.segment_orientation_wxyz.col(s).norm(), 1.0, kUnitQuaternionTolerance);
  }
  for (int j = 0; j < kJointCount; ++j) {
    if (!m.joints.test(static_cast<std::size_t>(j))) continue;
    ASSERT_TRUE(m.values.joint_angle_deg.col(j).allFinite());
    ASSERT_LE(m.values.joint_angle_deg.col(j).cwiseAbs().maxCoeff(), kMaxAbsJointAngleDeg);
  }
  if (m.com) {
    ASSERT_TRUE(m.values.com_position_m.allFinite());
  }
}

TEST(MvnProtocolFuzz, TenThousandMutatedDatagramsAreRejectedOrAcceptedSafely) {
  const std::vector<Case> cases = corpus(0x5eed2023u);
  ASSERT_GE(cases.size(), 10000u);
  std::map<DatagramStatus, int> by_status;
  std::array<int, kHeaderLayoutCount> ok_by_layout{};
  std::array<int, kSkippedItemCount> skipped{};
  MvnMessage message;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const DatagramStatus status = parse_datagram(c.bytes, message);
    ++by_status[status];
    if (status == DatagramStatus::kOk) {
      ++ok_by_layout[static_cast<std::size_t>(message.header.layout)];
      for (std::size_t r = 0; r < kSkippedItemCount; ++r) skipped[r] += message.skipped[r];
    }
    switch (c.expect) {
      case Expect::kTruncated: ASSERT_EQ(status, DatagramStatus::kTruncated) << "case " << i; break;
      case Expect::kOversized: ASSERT_EQ(status, DatagramStatus::kOversized) << "case " << i; break;
      case Expect::kNonFinite: ASSERT_EQ(status, DatagramStatus::kNonFinite) << "case " << i; break;
      case Expect::kAnything: break;
    }
    if (status == DatagramStatus::kOk) expect_sane(message);
  }
  for (const auto& [status, n] : by_status) std::printf("  %-22s %6d\n", to_string(status), n);
  std::printf("  accepted: %d current header, %d legacy; items skipped: %d prop/finger segments, %d prop/finger "
              "joints, %d other body joints\n",
              ok_by_layout[0], ok_by_layout[1], skipped[0], skipped[1], skipped[2]);
  // the paths of other MVN versions are reached: legacy headers accepted, extra pairs and finger segments skipped
  EXPECT_GT(ok_by_layout[static_cast<std::size_t>(HeaderLayout::kLegacy)], 100);
  EXPECT_GT(skipped[static_cast<std::size_t>(SkippedItem::kOtherBodyJoint)], 100);
  EXPECT_GT(skipped[static_cast<std::size_t>(SkippedItem::kPropOrFingerSegment)], 100);
  // the corpus reaches most rejection reasons of the parser
  for (DatagramStatus s : {DatagramStatus::kOk, DatagramStatus::kTruncated, DatagramStatus::kOversized,
                           DatagramStatus::kBadId, DatagramStatus::kBadType, DatagramStatus::kUnsupportedType,
                           DatagramStatus::kBadSegmentCount, DatagramStatus::kItemCountMismatch,
                           DatagramStatus::kBadItemId, DatagramStatus::kNonFinite, DatagramStatus::kOutOfRange,
                           DatagramStatus::kNonUnitQuaternion}) {
    EXPECT_GT(by_status[s], 0) << to_string(s);
  }
}

TEST(MvnProtocolFuzz, ReceiverCountsEveryMutatedDatagram) {
  const std::vector<Case> cases = corpus(0xfeedu);
  ReceiverConfig config;
  config.expect_joint_angles = true;
  config.expect_com = true;
  config.max_logs_per_s = 0;  // keep the test output short; suppressed logs are counted
  MvnReceiver receiver(config);
  BodyFrame frame;
  std::uint64_t ready = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const PushResult r = receiver.push(cases[i].bytes, static_cast<double>(i) * 1e-3, frame);
    if (r.frame_ready) {
      ++ready;
      ASSERT_EQ(check_frame(frame), FrameStatus::kOk);
    }
  }
  const ReceiverCounts& c = receiver.counts();
  EXPECT_EQ(c.datagrams, cases.size());
  EXPECT_EQ(c.accepted + c.rejected_total(), c.datagrams);
  EXPECT_EQ(c.accepted_with(HeaderLayout::kCurrent) + c.accepted_with(HeaderLayout::kLegacy), c.accepted);
  EXPECT_EQ(c.frames_completed, ready);
  EXPECT_EQ(c.logs_suppressed, c.rejected_total());
  EXPECT_GT(c.accepted, 0u);
}

}  // namespace
}  // namespace prescient::mocap
