// mocap/mvn_layouts_test.cpp: MVN streams as every MVN version sends them (issue 14), each datagram written field by
// field from the specification's byte layout (testing::SpecDatagram), not by the encoder: joint-angle messages with
// the ergonomic pairs, the pre-2019 header, a sample split over several datagrams, time codes of either origin; and
// the encoder's emulation of these layouts, byte for byte against the same writer.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "mocap_test_util.hpp"
#include "prescient/mocap/mvn_protocol.hpp"
#include "prescient/mocap/mvn_receiver.hpp"

namespace prescient::mocap {
namespace {

using testing::Bytes;
using testing::frames_bit_equal;
using testing::SpecDatagram;
using testing::SpecHeader;

// a random frame with joint angles and a centre of mass, its values already float32 (what comes off the wire)
BodyFrame layout_frame(std::uint32_t sample_counter) {
  std::mt19937 rng(sample_counter + 1400u);
  return round_to_float32(testing::random_frame(rng, sample_counter));
}

SpecHeader header_of(int type, const BodyFrame& f, bool legacy = false) {
  return SpecHeader{.message_type = type, .sample_counter = f.sample_counter, .time_code_ms = f.time_code_ms,
                    .legacy = legacy};
}

std::size_t skipped(const MvnMessage& m, SkippedItem r) {
  return static_cast<std::size_t>(m.skipped[static_cast<std::size_t>(r)]);
}

// --- 1. joint angles with more than 22 records ---------------------------------------------------------------

TEST(MvnLayouts, JointAnglesWithTheSixErgonomicPairsOfNewerMvnAreReadAndTheExtraPairsSkipped) {
  const BodyFrame f = layout_frame(3);
  const Bytes b = testing::spec_joints(header_of(20, f), f, 6);
  ASSERT_EQ(b.size(), 24u + 28u * 20u);
  EXPECT_EQ(b.size(), kErgonomicJointDatagramBytes);
  MvnMessage m;
  ASSERT_EQ(parse_datagram(b, m), DatagramStatus::kOk);
  EXPECT_TRUE(m.joints.all());
  EXPECT_TRUE(testing::bits_equal("joint_angle_deg", m.values.joint_angle_deg, f.joint_angle_deg));
  EXPECT_EQ(skipped(m, SkippedItem::kOtherBodyJoint), 6u);
  EXPECT_EQ(m.skipped_total(), 6);
}

TEST(MvnLayouts, AnyUnknownPairOfBodySegmentsIsSkippedButIdsOutsideTheCharacterAreNot) {
  const BodyFrame f = layout_frame(4);
  SpecDatagram d(header_of(20, f));
  d.joint(7u << 8, 5u << 8, 1.0f, 2.0f, 3.0f);            // Head -> T8: no joint of the body
  d.joint((23u << 8) | 3u, (1u << 8) | 1u, 0.0f, 0.0f, 0.0f);  // LeftToe -> Pelvis, local points 3 and 1
  MvnMessage m;
  ASSERT_EQ(parse_datagram(d.bytes(), m), DatagramStatus::kOk);
  EXPECT_TRUE(m.joints.none());
  EXPECT_EQ(skipped(m, SkippedItem::kOtherBodyJoint), 2u);
  // a pair naming segment 0 or a segment the character does not have is still malformed
  SpecDatagram zero(header_of(20, f));
  zero.joint(0u, 5u << 8, 0.0f, 0.0f, 0.0f);
  EXPECT_EQ(parse_datagram(zero.bytes(), m), DatagramStatus::kBadItemId);
  SpecDatagram beyond(header_of(20, f));
  beyond.joint(5u << 8, 24u << 8, 0.0f, 0.0f, 0.0f);  // no props or fingers declared
  EXPECT_EQ(parse_datagram(beyond.bytes(), m), DatagramStatus::kBadItemId);
  // declared finger segments: their joints are skipped under their own reason
  SpecHeader with_fingers = header_of(20, f);
  with_fingers.finger_segments = 40;
  SpecDatagram fingers(with_fingers);
  fingers.joint(15u << 8, 24u << 8, 5.0f, 0.0f, 0.0f);  // LeftHand -> the first finger segment
  ASSERT_EQ(parse_datagram(fingers.bytes(), m), DatagramStatus::kOk);
  EXPECT_EQ(skipped(m, SkippedItem::kPropOrFingerJoint), 1u);
  // a skipped item is still checked: a NaN in an ergonomic angle refuses the datagram
  SpecDatagram nan(header_of(20, f));
  nan.joint(5u << 8, 7u << 8, std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  EXPECT_EQ(parse_datagram(nan.bytes(), m), DatagramStatus::kNonFinite);
}

TEST(MvnLayouts, ReceiverCompletesFramesFrom28RecordJointAnglesAndCountsTheSkippedPairs) {
  MvnReceiver receiver({.expect_joint_angles = true});
  BodyFrame out;
  for (std::uint32_t k = 0; k < 5; ++k) {
    BodyFrame f = layout_frame(100 + k);
    EXPECT_FALSE(receiver.push(testing::spec_pose(header_of(2, f), f), 0.0, out).frame_ready);
    ASSERT_TRUE(receiver.push(testing::spec_joints(header_of(20, f), f, 6), 0.0, out).frame_ready) << k;
    f.has_com = false;
    f.com_position_m.setZero();
    EXPECT_TRUE(frames_bit_equal(out, f));
  }
  const ReceiverCounts& c = receiver.counts();
  EXPECT_EQ(c.frames_completed, 5u);
  EXPECT_EQ(c.rejected_total(), 0u);
  EXPECT_EQ(c.items_skipped_by(SkippedItem::kOtherBodyJoint), 30u);
  EXPECT_EQ(c.items_skipped_total(), 30u);
}

// --- 2. the pre-2019 header ----------------------------------------------------------------------------------

TEST(MvnLayouts, LegacyHeaderWithReservedBytesIsReadAsTheCurrentOne) {
  const BodyFrame f = layout_frame(5);
  const std::vector<std::pair<Bytes, Bytes>> pairs = {
      {testing::spec_pose(header_of(2, f, true), f), testing::spec_pose(header_of(2, f), f)},
      {testing::spec_joints(header_of(20, f, true), f, 6), testing::spec_joints(header_of(20, f), f, 6)},
      {testing::spec_com(header_of(24, f, true), f), testing::spec_com(header_of(24, f), f)}};
  for (const auto& [legacy, current] : pairs) {
    ASSERT_EQ(legacy.size(), current.size());
    for (std::size_t k = 17; k < 24; ++k) ASSERT_EQ(legacy[k], 0) << k;
    MvnMessage a, b;
    ASSERT_EQ(parse_datagram(legacy, a), DatagramStatus::kOk);
    ASSERT_EQ(parse_datagram(current, b), DatagramStatus::kOk);
    EXPECT_EQ(a.header.layout, HeaderLayout::kLegacy);
    EXPECT_EQ(b.header.layout, HeaderLayout::kCurrent);
    EXPECT_EQ(a.header.payload_bytes, b.header.payload_bytes);
    EXPECT_EQ(a.header.time_code_ms, f.time_code_ms);
    EXPECT_EQ(a.segments, b.segments);
    EXPECT_EQ(a.joints, b.joints);
    EXPECT_EQ(a.com, b.com);
    EXPECT_EQ(a.skipped, b.skipped);
    EXPECT_TRUE(testing::bits_equal("position", a.values.segment_position_m, b.values.segment_position_m));
    EXPECT_TRUE(testing::bits_equal("joints", a.values.joint_angle_deg, b.values.joint_angle_deg));
    EXPECT_TRUE(testing::bits_equal("com", a.values.com_position_m, b.values.com_position_m));
  }
}

TEST(MvnLayouts, LegacyHeaderLengthIsTheItemCountsAndItsSegmentIdsReachFingers) {
  const BodyFrame f = layout_frame(6);
  const Bytes pose = testing::spec_pose(header_of(2, f, true), f);
  MvnMessage m;
  EXPECT_EQ(parse_datagram(Bytes(pose.begin(), pose.end() - 1), m), DatagramStatus::kTruncated);
  Bytes longer = pose;
  longer.push_back(0);
  EXPECT_EQ(parse_datagram(longer, m), DatagramStatus::kOversized);
  Bytes no_items(pose.begin(), pose.begin() + 24);
  no_items[11] = 0;
  EXPECT_EQ(parse_datagram(no_items, m), DatagramStatus::kItemCountMismatch);
  // no props or fingers declared: IDs up to 23 + 4 + 40 are skipped, beyond is malformed
  ASSERT_EQ(parse_datagram(testing::spec_fingers(header_of(2, f, true), f, 44, 14), m), DatagramStatus::kOk);
  EXPECT_EQ(skipped(m, SkippedItem::kPropOrFingerSegment), 44u);
  EXPECT_EQ(parse_datagram(testing::spec_fingers(header_of(2, f, true), f, 45, 14), m), DatagramStatus::kBadItemId);
  // a current header declaring no props or fingers still refuses ID 24
  EXPECT_EQ(parse_datagram(testing::spec_fingers(header_of(2, f), f, 1, 14), m), DatagramStatus::kBadItemId);
}

TEST(MvnLayouts, ReceiverTakesBothHeaderLayoutsInOneStreamAndSaysWhichItSaw) {
  MvnReceiver receiver({.expect_joint_angles = true, .expect_com = true});
  BodyFrame out;
  for (std::uint32_t k = 0; k < 6; ++k) {
    const BodyFrame f = layout_frame(200 + k);
    const bool legacy = k % 2 == 1;
    receiver.push(testing::spec_pose(header_of(2, f, legacy), f), 0.0, out);
    receiver.push(testing::spec_joints(header_of(20, f, !legacy), f), 0.0, out);  // the other layout in a sample
    ASSERT_TRUE(receiver.push(testing::spec_com(header_of(24, f, legacy), f), 0.0, out).frame_ready) << k;
    EXPECT_TRUE(frames_bit_equal(out, f));
  }
  const ReceiverCounts& c = receiver.counts();
  EXPECT_EQ(c.rejected_total(), 0u);
  EXPECT_EQ(c.accepted_with(HeaderLayout::kLegacy), 9u);  // 02 and 24 of 3 samples, 20 of the other 3
  EXPECT_EQ(c.accepted_with(HeaderLayout::kCurrent), 9u);
}

// --- 3. a sample split over several datagrams ----------------------------------------------------------------

TEST(MvnLayouts, FingerPartAfterTheBodyIsTakenAndSkippedNotStale) {
  MvnReceiver receiver({.max_logs_per_s = 0});
  BodyFrame out;
  for (std::uint32_t k = 0; k < 4; ++k) {
    const BodyFrame f = layout_frame(300 + k);
    SpecHeader body = header_of(2, f);
    body.finger_segments = 40;
    body.datagram_counter = 0x00;  // index 0, more to come
    SpecHeader fingers = body;
    fingers.datagram_counter = 0x81;  // index 1, the last
    ASSERT_TRUE(receiver.push(testing::spec_pose(body, f), 0.0, out).frame_ready);
    const PushResult r = receiver.push(testing::spec_fingers(fingers, f, 40, 14), 0.0, out);
    EXPECT_EQ(r.status, DatagramStatus::kOk) << to_string(r.status);
    EXPECT_FALSE(r.frame_ready);
  }
  const ReceiverCounts& c = receiver.counts();
  EXPECT_EQ(c.frames_completed, 4u);
  EXPECT_EQ(c.accepted, 8u);
  EXPECT_EQ(c.parts_after_frame, 4u);
  EXPECT_EQ(c.rejected_total(), 0u);
  EXPECT_EQ(c.items_skipped_by(SkippedItem::kPropOrFingerSegment), 160u);
}

TEST(MvnLayouts, BodyAndFortyFingerSegmentsInOneDatagramAreRead) {
  // what a suit with finger tracking sends in one datagram: 63 items (Xsens' driver tests count 63 in its capture)
  const BodyFrame f = layout_frame(350);
  for (const bool legacy : {false, true}) {
    SpecHeader h = header_of(2, f, legacy);
    if (!legacy) h.finger_segments = 40;
    SpecDatagram d(h);
    for (int s = 0; s < kSegmentCount; ++s) d.pose_of(static_cast<std::uint32_t>(s + 1), f, s);
    for (int i = 0; i < 40; ++i) d.pose_of(static_cast<std::uint32_t>(24 + i), f, i < 20 ? 14 : 10);
    const Bytes b = d.bytes();
    ASSERT_EQ(b[11], 63);
    MvnMessage m;
    ASSERT_EQ(parse_datagram(b, m), DatagramStatus::kOk) << legacy;
    EXPECT_TRUE(m.segments.all());
    EXPECT_TRUE(testing::bits_equal("position", m.values.segment_position_m, f.segment_position_m));
    EXPECT_EQ(skipped(m, SkippedItem::kPropOrFingerSegment), 40u);
  }
}

TEST(MvnLayouts, LaterPartsAreTakenOnceAndMustMatchTheirSample) {
  MvnReceiver receiver({.max_logs_per_s = 0});
  BodyFrame out;
  const BodyFrame f = layout_frame(400);
  SpecHeader body = header_of(2, f, true);  // a legacy header: props and fingers undeclared
  body.datagram_counter = 0x00;
  SpecHeader props = body;
  props.datagram_counter = 0x81;
  const Bytes body_datagram = testing::spec_pose(body, f);
  const Bytes props_datagram = testing::spec_fingers(props, f, 2, 0);
  ASSERT_TRUE(receiver.push(body_datagram, 0.0, out).frame_ready);
  EXPECT_EQ(receiver.push(props_datagram, 0.0, out).status, DatagramStatus::kOk);
  // the same part again, and the body again: repeats of a sample handed out
  EXPECT_EQ(receiver.push(props_datagram, 0.0, out).status, DatagramStatus::kStale);
  EXPECT_EQ(receiver.push(body_datagram, 0.0, out).status, DatagramStatus::kStale);
  // a part of that sample with another time code does not belong to it
  SpecHeader other_time = props;
  other_time.datagram_counter = 0x82;
  other_time.time_code_ms += 1;
  EXPECT_EQ(receiver.push(testing::spec_fingers(other_time, f, 2, 0), 0.0, out).status,
            DatagramStatus::kInconsistentSample);
  // a part before its body is merged into the sample in progress; a repeat of it there is a duplicate
  const BodyFrame g = layout_frame(401);
  SpecHeader g_props = header_of(2, g);
  g_props.props = 2;
  g_props.datagram_counter = 0x81;
  SpecHeader g_body = g_props;
  g_body.datagram_counter = 0x00;
  EXPECT_EQ(receiver.push(testing::spec_fingers(g_props, g, 2, 0), 0.0, out).status, DatagramStatus::kOk);
  EXPECT_EQ(receiver.push(testing::spec_fingers(g_props, g, 2, 0), 0.0, out).status, DatagramStatus::kDuplicateItem);
  ASSERT_TRUE(receiver.push(testing::spec_pose(g_body, g), 0.0, out).frame_ready);
  EXPECT_EQ(out.sample_counter, 401u);
  const ReceiverCounts& c = receiver.counts();
  EXPECT_EQ(c.parts_after_frame, 1u);
  EXPECT_EQ(c.rejected_by(DatagramStatus::kStale), 2u);
  EXPECT_EQ(c.rejected_by(DatagramStatus::kInconsistentSample), 1u);
  EXPECT_EQ(c.rejected_by(DatagramStatus::kDuplicateItem), 1u);
  EXPECT_EQ(c.accepted + c.rejected_total(), c.datagrams);
}

TEST(MvnLayouts, BodySplitOverTwoDatagramsWithAFingerPartCompletesOnTheLastBodyPart) {
  MvnReceiver receiver;
  BodyFrame out;
  const BodyFrame f = layout_frame(500);
  SpecHeader h = header_of(2, f);
  h.finger_segments = 40;
  SpecDatagram first(h), second(h);
  for (int s = 0; s < 12; ++s) first.pose_of(static_cast<std::uint32_t>(s + 1), f, s);
  for (int s = 12; s < 23; ++s) second.pose_of(static_cast<std::uint32_t>(s + 1), f, s);
  h.datagram_counter = 0x82;
  const Bytes fingers = testing::spec_fingers(h, f, 40, 10);
  Bytes a = first.bytes(), b = second.bytes();
  a[10] = 0x00;
  b[10] = 0x01;
  EXPECT_FALSE(receiver.push(a, 0.0, out).frame_ready);
  ASSERT_TRUE(receiver.push(b, 0.0, out).frame_ready);
  EXPECT_EQ(receiver.push(fingers, 0.0, out).status, DatagramStatus::kOk);
  BodyFrame expected = f;
  expected.has_joint_angles = false;
  expected.joint_angle_deg.setZero();
  expected.has_com = false;
  expected.com_position_m.setZero();
  EXPECT_TRUE(frames_bit_equal(out, expected));
  EXPECT_EQ(receiver.counts().parts_after_frame, 1u);
}

// --- 4. time codes -------------------------------------------------------------------------------------------

TEST(MvnLayouts, TimeCodesSinceTheStartOrSinceMidnightAreCarriedThroughAsSent) {
  MvnReceiver receiver;
  BodyFrame out;
  // since the start of the recording (the specification), then since midnight across midnight
  const std::vector<std::uint32_t> codes = {0, 17, 33, 50, 86'399'983, 0, 17};
  for (std::size_t k = 0; k < codes.size(); ++k) {
    BodyFrame f = layout_frame(static_cast<std::uint32_t>(600 + k));
    f.time_code_ms = codes[k];
    ASSERT_TRUE(receiver.push(testing::spec_pose(header_of(2, f, k % 2 == 0), f), 0.0, out).frame_ready) << k;
    EXPECT_EQ(out.time_code_ms, codes[k]);
  }
  EXPECT_EQ(receiver.counts().rejected_total(), 0u);
}

// --- the encoder's emulation of these layouts, byte for byte -------------------------------------------------

TEST(MvnLayouts, EncoderWritesEachLayoutAsTheSpecificationLaysItOut) {
  BodyFrame f = layout_frame(700);
  SampleDatagrams d;
  // the current layout: 02, 20, 24
  ASSERT_EQ(encode_sample(f, 0, d), DatagramStatus::kOk);
  ASSERT_EQ(d.count, 3);
  EXPECT_EQ(Bytes(d.datagram(0).begin(), d.datagram(0).end()), testing::spec_pose(header_of(2, f), f));
  EXPECT_EQ(Bytes(d.datagram(1).begin(), d.datagram(1).end()), testing::spec_joints(header_of(20, f), f));
  EXPECT_EQ(Bytes(d.datagram(2).begin(), d.datagram(2).end()), testing::spec_com(header_of(24, f), f));
  // the legacy header
  ASSERT_EQ(encode_sample(f, 0, d, {.header = HeaderLayout::kLegacy}), DatagramStatus::kOk);
  EXPECT_EQ(Bytes(d.datagram(0).begin(), d.datagram(0).end()), testing::spec_pose(header_of(2, f, true), f));
  EXPECT_EQ(Bytes(d.datagram(2).begin(), d.datagram(2).end()), testing::spec_com(header_of(24, f, true), f));
  // the ergonomic joint angles: the encoder writes them at 0
  ASSERT_EQ(encode_sample(f, 0, d, {.ergonomic_joints = true}), DatagramStatus::kOk);
  SpecDatagram joints(header_of(20, f));
  for (std::size_t j = 0; j < 28; ++j) {
    const auto [parent, child] = testing::kSpecJointPairs[j];
    const auto c = static_cast<Eigen::Index>(j);
    if (j < 22) {
      joints.joint(parent << 8, child << 8, static_cast<float>(f.joint_angle_deg(0, c)),
                   static_cast<float>(f.joint_angle_deg(1, c)), static_cast<float>(f.joint_angle_deg(2, c)));
    } else {
      joints.joint(parent << 8, child << 8, 0.0f, 0.0f, 0.0f);
    }
  }
  EXPECT_EQ(Bytes(d.datagram(1).begin(), d.datagram(1).end()), joints.bytes());
  // a finger part: the body (0x00), 40 finger segments at the hands (0x81), the other messages after them
  ASSERT_EQ(encode_sample(f, 0, d, {.finger_segments = 40}), DatagramStatus::kOk);
  ASSERT_EQ(d.count, 4);
  SpecHeader body = header_of(2, f);
  body.finger_segments = 40;
  body.datagram_counter = 0x00;
  EXPECT_EQ(Bytes(d.datagram(0).begin(), d.datagram(0).end()), testing::spec_pose(body, f));
  SpecHeader part = body;
  part.datagram_counter = 0x81;
  SpecDatagram fingers(part);
  for (int i = 0; i < 40; ++i) fingers.pose_of(static_cast<std::uint32_t>(24 + i), f, i < 20 ? 14 : 10);
  EXPECT_EQ(Bytes(d.datagram(1).begin(), d.datagram(1).end()), fingers.bytes());
  SpecHeader joints_header = header_of(20, f);
  joints_header.finger_segments = 40;
  EXPECT_EQ(Bytes(d.datagram(2).begin(), d.datagram(2).end()), testing::spec_joints(joints_header, f));
  EXPECT_EQ(encode_sample(f, 0, d, {.finger_segments = 41}), DatagramStatus::kOutOfRange);
  EXPECT_EQ(d.count, 0);
}

TEST(MvnLayouts, EveryLayoutAndSkipReasonHasAName) {
  EXPECT_STREQ(to_string(HeaderLayout::kCurrent), "current");
  EXPECT_STREQ(to_string(HeaderLayout::kLegacy), "legacy");
  EXPECT_STREQ(to_string(SkippedItem::kPropOrFingerSegment), "prop-or-finger-segment");
  EXPECT_STREQ(to_string(SkippedItem::kPropOrFingerJoint), "prop-or-finger-joint");
  EXPECT_STREQ(to_string(SkippedItem::kOtherBodyJoint), "other-body-joint");
}

}  // namespace
}  // namespace prescient::mocap
