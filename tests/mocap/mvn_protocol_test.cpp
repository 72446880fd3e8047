// mocap/mvn_protocol_test.cpp: tests of MVN datagram encoding and parsing: layout, bit-exact round trips, rejections.
#include "prescient/mocap/mvn_protocol.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <limits>
#include <vector>

#include "mocap_test_util.hpp"
#include "prescient/mocap/recording.hpp"

namespace prescient::mocap {
namespace {

using testing::frames_bit_equal;
using testing::random_frame;
using testing::Bytes;
using testing::get_u32;
using testing::put_f32;
using testing::put_u16;
using testing::put_u32;

Bytes to_bytes(std::span<const std::uint8_t> s) { return Bytes(s.begin(), s.end()); }

// the three datagrams of a random frame with joint angles and a centre of mass
SampleDatagrams random_sample(std::uint32_t seed) {
  std::mt19937 rng(seed);
  SampleDatagrams d;
  EXPECT_EQ(encode_sample(random_frame(rng, seed), 0, d), DatagramStatus::kOk);
  return d;
}

DatagramStatus parse(const Bytes& b) {
  MvnMessage message;
  return parse_datagram(b, message);
}

// the pose datagram of a random frame
Bytes pose_datagram() { return to_bytes(random_sample(1).datagram(0)); }
Bytes joint_datagram() { return to_bytes(random_sample(1).datagram(1)); }
Bytes com_datagram() { return to_bytes(random_sample(1).datagram(2)); }

// offset of float k of pose item i
std::size_t pose_float(int i, int k) {
  return kHeaderBytes + static_cast<std::size_t>(i) * kPoseItemBytes + 4 + 4 * static_cast<std::size_t>(k);
}

TEST(MvnProtocol, HeaderLayoutIsBigEndianAsSpecified) {
  BodyFrame frame;
  frame.sample_counter = 0x01020304u;
  frame.time_code_ms = 0x0a0b0c0du;
  frame.segment_position_m(0, 0) = 1.5;  // 0x3fc00000
  Bytes b(kPoseDatagramBytes);
  ASSERT_EQ(encode_pose(frame, 7, b), kPoseDatagramBytes);
  const Bytes header = {'M', 'X', 'T', 'P', '0', '2', 0x01, 0x02, 0x03, 0x04, 0x80, 23,
                        0x0a, 0x0b, 0x0c, 0x0d, 7, 23, 0, 0, 0, 0, 0x02, 0xe0};  // payload 736 = 23 x 32
  EXPECT_TRUE(std::equal(header.begin(), header.end(), b.begin()));
  // item 0: segment ID 1 (Pelvis), x = 1.5, y = z = 0, quaternion (1, 0, 0, 0)
  EXPECT_EQ(get_u32(b, 24), 1u);
  EXPECT_EQ(get_u32(b, 28), 0x3fc00000u);
  EXPECT_EQ(get_u32(b, 40), 0x3f800000u);
  // the last item is segment 23 (LeftToe)
  EXPECT_EQ(get_u32(b, 24 + 22 * 32), 23u);
}

TEST(MvnProtocol, JointItemsCarryParentAndChildPointIds) {
  const Bytes b = joint_datagram();
  ASSERT_EQ(b.size(), kJointDatagramBytes);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 6), "MXTP20");
  EXPECT_EQ(b[11], 22);
  // jL5S1: Pelvis (1) -> L5 (2); jRightT4Shoulder (6): T8 (5) -> RightShoulder (8); jLeftBallFoot: 22 -> 23
  EXPECT_EQ(get_u32(b, 24), 1u << 8);
  EXPECT_EQ(get_u32(b, 28), 2u << 8);
  EXPECT_EQ(get_u32(b, 24 + 6 * 20), 5u << 8);
  EXPECT_EQ(get_u32(b, 28 + 6 * 20), 8u << 8);
  EXPECT_EQ(get_u32(b, 24 + 21 * 20), 22u << 8);
  EXPECT_EQ(get_u32(b, 28 + 21 * 20), 23u << 8);
}

TEST(MvnProtocol, SampleHoldsOnlyThePartsTheFrameHas) {
  std::mt19937 rng(3);
  BodyFrame frame = random_frame(rng, 5);
  SampleDatagrams d;
  frame.has_joint_angles = false;
  frame.has_com = false;
  ASSERT_EQ(encode_sample(frame, 0, d), DatagramStatus::kOk);
  EXPECT_EQ(d.count, 1);
  frame.has_com = true;
  ASSERT_EQ(encode_sample(frame, 0, d), DatagramStatus::kOk);
  ASSERT_EQ(d.count, 2);
  EXPECT_EQ(d.datagram(1).size(), kComDatagramBytes);
  EXPECT_EQ(d.datagram(1)[5], '4');
}

TEST(MvnProtocol, RoundTripIsBitExactAfterFloat32Rounding) {
  std::mt19937 rng(20230613);
  for (std::uint32_t n = 0; n < 2000; ++n) {
    const BodyFrame sent = random_frame(rng, n * 7919u);
    const BodyFrame expected = round_to_float32(sent);
    SampleDatagrams d;
    ASSERT_EQ(encode_sample(sent, 3, d), DatagramStatus::kOk);
    ASSERT_EQ(d.count, 3);
    BodyFrame received;
    received.has_joint_angles = true;
    received.has_com = true;
    for (int i = 0; i < d.count; ++i) {
      MvnMessage m;
      ASSERT_EQ(parse_datagram(d.datagram(i), m), DatagramStatus::kOk);
      EXPECT_EQ(m.header.sample_counter, sent.sample_counter);
      EXPECT_EQ(m.header.time_code_ms, sent.time_code_ms);
      EXPECT_EQ(m.header.character_id, 3);
      EXPECT_TRUE(m.header.is_last_datagram());
      received.sample_counter = m.header.sample_counter;
      received.time_code_ms = m.header.time_code_ms;
      if (m.segments.any()) {
        EXPECT_TRUE(m.segments.all());
        received.segment_position_m = m.values.segment_position_m;
        received.segment_orientation_wxyz = m.values.segment_orientation_wxyz;
      }
      if (m.joints.any()) {
        EXPECT_TRUE(m.joints.all());
        received.joint_angle_deg = m.values.joint_angle_deg;
      }
      if (m.com) received.com_position_m = m.values.com_position_m;
    }
    ASSERT_TRUE(frames_bit_equal(received, expected)) << "frame " << n;
    // encoding the rounded frame gives the same bytes: the rounding is all the protocol does
    SampleDatagrams again;
    ASSERT_EQ(encode_sample(expected, 3, again), DatagramStatus::kOk);
    for (int i = 0; i < d.count; ++i) {
      ASSERT_TRUE(std::ranges::equal(d.datagram(i), again.datagram(i)));
    }
  }
}

TEST(MvnProtocol, RecordedFramesRoundTripBitExactly) {
  const Recording recording = load_recording(testing::kPutasideBox / "p3.csv", 60.0, testing::kPutasideBox / "3.csv");
  BodyFrame frame;
  for (int i = 0; i < recording.n_frames(); ++i) {
    read_frame(recording, i, frame);
    SampleDatagrams d;
    ASSERT_EQ(encode_sample(frame, 0, d), DatagramStatus::kOk);
    ASSERT_EQ(d.count, 2);
    MvnMessage pose, joints;
    ASSERT_EQ(parse_datagram(d.datagram(0), pose), DatagramStatus::kOk);
    ASSERT_EQ(parse_datagram(d.datagram(1), joints), DatagramStatus::kOk);
    const BodyFrame expected = round_to_float32(frame);
    ASSERT_TRUE(testing::bits_equal("position", pose.values.segment_position_m, expected.segment_position_m));
    ASSERT_TRUE(testing::bits_equal("orientation", pose.values.segment_orientation_wxyz,
                                    expected.segment_orientation_wxyz));
    ASSERT_TRUE(testing::bits_equal("joints", joints.values.joint_angle_deg, expected.joint_angle_deg));
  }
}

TEST(MvnProtocol, EncodeRefusesFramesAReceiverWouldReject) {
  std::mt19937 rng(4);
  const BodyFrame good = random_frame(rng, 1);
  SampleDatagrams d;
  BodyFrame f = good;
  f.segment_position_m(2, 10) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_sample(f, 0, d), DatagramStatus::kNonFinite);
  EXPECT_EQ(d.count, 0);
  f = good;
  f.joint_angle_deg(0, 3) = 1e6;
  EXPECT_EQ(encode_sample(f, 0, d), DatagramStatus::kOutOfRange);
  f = good;
  f.segment_orientation_wxyz.col(4) << 1.0, 0.1, 0.0, 0.0;
  EXPECT_EQ(encode_sample(f, 0, d), DatagramStatus::kNonUnitQuaternion);
  f = good;
  f.has_com = false;
  f.com_position_m(0) = std::numeric_limits<double>::infinity();  // not sent, not checked
  EXPECT_EQ(encode_sample(f, 0, d), DatagramStatus::kOk);
}

TEST(MvnProtocol, EncodersRefuseShortBuffers) {
  const BodyFrame frame;
  Bytes b(kPoseDatagramBytes - 1);
  EXPECT_EQ(encode_pose(frame, 0, b), 0u);
  EXPECT_EQ(encode_joint_angles(frame, 0, std::span<std::uint8_t>(b).first(kJointDatagramBytes - 1)), 0u);
  EXPECT_EQ(encode_centre_of_mass(frame, 0, std::span<std::uint8_t>(b).first(kComDatagramBytes - 1)), 0u);
}

TEST(MvnProtocol, LengthFaultsHaveExactReasons) {
  const Bytes pose = pose_datagram();
  EXPECT_EQ(parse(Bytes{}), DatagramStatus::kTruncated);
  EXPECT_EQ(parse(Bytes(pose.begin(), pose.begin() + 23)), DatagramStatus::kTruncated);
  EXPECT_EQ(parse(Bytes(pose.begin(), pose.end() - 1)), DatagramStatus::kTruncated);
  Bytes longer = pose;
  longer.push_back(0);
  EXPECT_EQ(parse(longer), DatagramStatus::kOversized);
  Bytes huge = pose;
  huge.resize(kMaxDatagramBytes + 1);
  EXPECT_EQ(parse(huge), DatagramStatus::kOversized);
  Bytes says_more = pose;
  put_u16(says_more, 22, 23 * 32 + 32);
  EXPECT_EQ(parse(says_more), DatagramStatus::kTruncated);
  Bytes says_less = pose;
  put_u16(says_less, 22, 22 * 32);
  EXPECT_EQ(parse(says_less), DatagramStatus::kOversized);
}

TEST(MvnProtocol, IdentityFaultsHaveExactReasons) {
  Bytes b = pose_datagram();
  b[3] = 'Q';
  EXPECT_EQ(parse(b), DatagramStatus::kBadId);
  b = pose_datagram();
  b[5] = 'A';
  EXPECT_EQ(parse(b), DatagramStatus::kBadType);
  b = pose_datagram();
  b[5] = '1';  // MXTP01: pose as Euler angles, not read here
  EXPECT_EQ(parse(b), DatagramStatus::kUnsupportedType);
  b = pose_datagram();
  b[4] = '2';
  b[5] = '5';  // MXTP25: time code
  EXPECT_EQ(parse(b), DatagramStatus::kUnsupportedType);
  b = pose_datagram();
  b[17] = 19;
  EXPECT_EQ(parse(b), DatagramStatus::kBadSegmentCount);
  b[17] = 0;  // unset, as older MVN versions send
  EXPECT_EQ(parse(b), DatagramStatus::kOk);
}

TEST(MvnProtocol, ItemCountFaultsHaveExactReasons) {
  Bytes b = pose_datagram();
  b[11] = 22;
  EXPECT_EQ(parse(b), DatagramStatus::kItemCountMismatch);
  b[11] = 255;
  EXPECT_EQ(parse(b), DatagramStatus::kItemCountMismatch);
  Bytes empty(b.begin(), b.begin() + 24);
  empty[11] = 0;
  put_u16(empty, 22, 0);
  EXPECT_EQ(parse(empty), DatagramStatus::kItemCountMismatch);
  Bytes com = com_datagram();
  const Bytes item(com.end() - 12, com.end());
  com.insert(com.end(), item.begin(), item.end());
  com[11] = 2;
  put_u16(com, 22, 24);
  EXPECT_EQ(parse(com), DatagramStatus::kItemCountMismatch);
  Bytes joints = joint_datagram();
  joints[11] = 23;
  EXPECT_EQ(parse(joints), DatagramStatus::kItemCountMismatch);
}

TEST(MvnProtocol, ItemIdFaultsHaveExactReasons) {
  Bytes b = pose_datagram();
  put_u32(b, 24 + 5 * 32, 0);
  EXPECT_EQ(parse(b), DatagramStatus::kBadItemId);
  put_u32(b, 24 + 5 * 32, 24);  // a prop, but the header declares none
  EXPECT_EQ(parse(b), DatagramStatus::kBadItemId);
  put_u32(b, 24 + 5 * 32, 0xffffffffu);  // -1
  EXPECT_EQ(parse(b), DatagramStatus::kBadItemId);
  put_u32(b, 24 + 5 * 32, 7);  // segment 7 (Head) twice
  EXPECT_EQ(parse(b), DatagramStatus::kDuplicateItem);

  Bytes j = joint_datagram();
  put_u32(j, 24 + 3 * 20, 0);  // parent segment 0
  EXPECT_EQ(parse(j), DatagramStatus::kBadItemId);
  j = joint_datagram();
  put_u32(j, 28 + 3 * 20, 0x00ffff00u);  // child segment 65535
  EXPECT_EQ(parse(j), DatagramStatus::kBadItemId);
  j = joint_datagram();
  put_u32(j, 24 + 4 * 20, get_u32(j, 24 + 3 * 20));  // joint 3 twice
  put_u32(j, 28 + 4 * 20, get_u32(j, 28 + 3 * 20));
  EXPECT_EQ(parse(j), DatagramStatus::kDuplicateItem);
  j = joint_datagram();
  put_u32(j, 24, (1u << 8) | 5u);  // a local point index other than 0 names the same joint
  EXPECT_EQ(parse(j), DatagramStatus::kOk);
}

TEST(MvnProtocol, PropAndFingerItemsAreSkippedWhenDeclared) {
  Bytes b = pose_datagram();
  const Bytes prop(b.begin() + 24, b.begin() + 56);
  b.insert(b.end(), prop.begin(), prop.end());
  put_u32(b, 24 + 23 * 32, 24);  // the first prop
  b[11] = 24;
  put_u16(b, 22, 24 * 32);
  EXPECT_EQ(parse(b), DatagramStatus::kBadItemId);
  b[18] = 1;  // one prop declared
  MvnMessage m;
  ASSERT_EQ(parse_datagram(b, m), DatagramStatus::kOk);
  EXPECT_TRUE(m.segments.all());
  EXPECT_EQ(m.skipped_total(), 1);
  EXPECT_EQ(m.skipped[static_cast<std::size_t>(SkippedItem::kPropOrFingerSegment)], 1);
}

TEST(MvnProtocol, ValueFaultsHaveExactReasons) {
  Bytes b = pose_datagram();
  put_f32(b, pose_float(4, 1), std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(parse(b), DatagramStatus::kNonFinite);
  b = pose_datagram();
  put_f32(b, pose_float(9, 5), -std::numeric_limits<float>::infinity());
  EXPECT_EQ(parse(b), DatagramStatus::kNonFinite);
  b = pose_datagram();
  put_f32(b, pose_float(0, 2), 2e4f);
  EXPECT_EQ(parse(b), DatagramStatus::kOutOfRange);
  b = pose_datagram();
  put_f32(b, pose_float(12, 3), 1.0f);
  put_f32(b, pose_float(12, 4), 1.0f);
  EXPECT_EQ(parse(b), DatagramStatus::kNonUnitQuaternion);
  b = pose_datagram();
  put_f32(b, pose_float(12, 6), 3e38f);
  EXPECT_EQ(parse(b), DatagramStatus::kNonUnitQuaternion);
  Bytes j = joint_datagram();
  put_f32(j, 24 + 2 * 20 + 8, 1000.0f);
  EXPECT_EQ(parse(j), DatagramStatus::kOutOfRange);
  j = joint_datagram();
  put_f32(j, 24 + 21 * 20 + 16, std::numeric_limits<float>::signaling_NaN());
  EXPECT_EQ(parse(j), DatagramStatus::kNonFinite);
  Bytes com = com_datagram();
  put_f32(com, 28, std::numeric_limits<float>::infinity());
  EXPECT_EQ(parse(com), DatagramStatus::kNonFinite);
}

TEST(MvnProtocol, HeaderIsDecodedForRejectedMessagesToo) {
  Bytes b = pose_datagram();
  put_f32(b, pose_float(0, 0), std::numeric_limits<float>::quiet_NaN());
  MvnMessage m;
  ASSERT_EQ(parse_datagram(b, m), DatagramStatus::kNonFinite);
  EXPECT_TRUE(m.header_decoded);
  EXPECT_EQ(m.header.message_type, 2);
  EXPECT_EQ(m.header.sample_counter, 1u);
  EXPECT_EQ(m.header.item_count, 23);
}

TEST(MvnProtocol, HeaderIsNotDecodedForDatagramsRejectedBeforeIt) {
  MvnMessage m;
  Bytes b = pose_datagram();
  b[0] = 'X';
  ASSERT_EQ(parse_datagram(b, m), DatagramStatus::kBadId);
  EXPECT_FALSE(m.header_decoded);
  ASSERT_EQ(parse_datagram(Bytes(10, 0), m), DatagramStatus::kTruncated);
  EXPECT_FALSE(m.header_decoded);
}

TEST(MvnProtocol, EveryStatusHasAName) {
  for (std::size_t s = 0; s < kDatagramStatusCount; ++s) {
    EXPECT_STRNE(to_string(static_cast<DatagramStatus>(s)), "unknown") << s;
  }
}

}  // namespace
}  // namespace prescient::mocap
