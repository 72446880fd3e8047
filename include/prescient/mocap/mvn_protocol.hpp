// mocap/mvn_protocol.hpp: the Xsens MVN real-time network streaming protocol (messages 02, 20, 24), both ways.
//
// What is implemented, after Xsens' "MVN real-time network streaming protocol specification" (document MV0305P)
// and the parser Xsens ships in its xsens_mvn_sdk (checked side by side: docs/mocap.md):
//
//   header, 24 bytes, every integer big-endian (network byte order), floats IEEE-754 float32 big-endian:
//     0  6  ID string: "MXTP" + message type as two ASCII digits ("MXTP02")
//     6  4  sample counter (uint32)
//    10  1  datagram counter (uint8): bit 7 set on the last datagram of the sample's message, bits 0-6 its index
//    11  1  number of items in this datagram (uint8)
//    12  4  time code (uint32) [ms] since the start of the recording
//    16  1  character ID (uint8)
//   bytes 17-23 come in two layouts (HeaderLayout):
//     current (MVN 2019 and later):
//    17  1  number of body segments (uint8): 23 for the full body
//    18  1  number of props (uint8)
//    19  1  number of finger-tracking segments (uint8)
//    20  2  reserved
//    22  2  size of the payload [bytes] (uint16), i.e. datagram length - 24
//     legacy (before 2019): 17-23 reserved, all zero; the payload is the rest of the datagram
//   02 pose, position + quaternion: per item 32 bytes: segment ID (int32), position x, y, z [m] (float32),
//      orientation q1..q4 = (w, x, y, z) (float32); body segments have IDs 1..23 in kXsensSegments order, then
//      props, then finger segments
//   20 joint angles: per item 20 bytes: parent point ID (uint32), child point ID (uint32), rotation about x, y, z
//      [deg] (float32); a point ID is 256 * segment ID + the point's local index on that segment. The 22 joints of
//      the body come first; newer MVN versions append further (parent, child) pairs: the ergonomic joint angles
//      (T8-Head, T8-LeftUpperArm, T8-RightUpperArm, Pelvis-T8, vertical-Pelvis, vertical-T8: 28 items in all)
//   24 centre of mass: one item of 12 bytes: position x, y, z [m] (float32)
//   a sample may be split over several datagrams of the same sample counter (datagram counters 0, 1, ..., 0x80 | n),
//   e.g. the body segments in one datagram, the finger segments or props in the next
//
// Choices where the specification leaves room (tell us if a real MVN installation disagrees):
//   - the time code is carried through untouched, nothing here depends on its origin: the sender writes ms since
//     the start of the recording, as the specification says; a receiver also meets senders that write ms since
//     midnight (older versions of this project, other tools) and takes those as they are;
//   - the layout of bytes 17-23 is told by their content: all zero is the legacy layout, anything else the
//     current one (whose payload size must then match the datagram: strict, no length is guessed; a body-segment
//     count of 0 with a payload size is accepted as "unset"). A legacy datagram must be exactly 24 + items x item
//     size bytes long, and, its header declaring no props or fingers, may carry items of segment IDs up to
//     kMaxLegacySegmentId (skipped like declared props and fingers);
//   - joints are recognised by their (parent segment, child segment) pair, i.e. point ID / 256; the local point
//     index is ignored when reading, and written as 0. A pair of two body segments that is none of the 22 joints
//     (the ergonomic joint angles, or any pair a later MVN version adds) is skipped and counted, not an error;
//   - a centre-of-mass message must say 1 item;
//   - items of props and finger segments (IDs 24 .. 23 + props + fingers, as declared by the header) are valid but
//     skipped: BodyFrame holds the 23 body segments only;
//   - the sender puts each message in one datagram (760 bytes at most, under a 1500-byte MTU) unless told to
//     emulate another layout (EncodeLayout); the reader accepts a message split over several datagrams of the same
//     sample counter (items carry their IDs), in any order.
//
// Coordinates are MVN's own (z up), the same global frame as the recordings: kept as they are.
// Float32 on the wire: parse(encode(frame)) == round_to_float32(frame), bit for bit.
//
// Every check is a bounds check on a span: a malformed datagram yields a DatagramStatus, never a crash, an
// exception or undefined behaviour.
#pragma once

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <span>

#include "prescient/mocap/frame.hpp"

namespace prescient::mocap {

// the message types read and written here (the number after "MXTP")
inline constexpr int kMessagePoseQuaternion = 2;
inline constexpr int kMessageJointAngles = 20;
inline constexpr int kMessageCentreOfMass = 24;

// sizes on the wire [bytes]: the header, and one item of each message
inline constexpr std::size_t kHeaderBytes = 24;
inline constexpr std::size_t kPoseItemBytes = 32;
inline constexpr std::size_t kJointItemBytes = 20;
inline constexpr std::size_t kComItemBytes = 12;
// the largest datagram accepted: the largest a uint16 payload size and a UDP datagram allow
inline constexpr std::size_t kMaxDatagramBytes = 65535;
// bit 7 of the datagram counter: the last datagram of a message
inline constexpr std::uint8_t kLastDatagramFlag = 0x80;
// the default port of MVN's network streamer
inline constexpr std::uint16_t kDefaultMvnPort = 9763;
// what MVN streams besides the 23 body segments: up to 4 props, up to 2 x 20 finger-tracking segments
inline constexpr int kMaxProps = 4;
inline constexpr int kMaxFingerSegments = 40;
// the largest segment ID of a legacy header's datagram (which declares no props or fingers): 23 + 4 + 40
inline constexpr std::uint32_t kMaxLegacySegmentId = kSegmentCount + kMaxProps + kMaxFingerSegments;

// the MVN network segment ID of body segment s (0-based index into kXsensSegments): s + 1
inline constexpr std::int32_t segment_id(int s) { return s + 1; }
// the (parent, child) segment indices of each joint of kXsensJoints (MVN's kinematic tree)
inline constexpr std::array<std::array<int, 2>, kJointCount> kJointSegments = {{
    {0, 1},   {1, 2},   {2, 3},   {3, 4},   {4, 5},   {5, 6},   {4, 7},   {7, 8},   {8, 9},   {9, 10},  {4, 11},
    {11, 12}, {12, 13}, {13, 14}, {0, 15},  {15, 16}, {16, 17}, {17, 18}, {0, 19},  {19, 20}, {20, 21}, {21, 22}}};

// the two layouts of header bytes 17-23 (see the top of this file)
enum class HeaderLayout : std::uint8_t {
  kCurrent,  // 17 body segments, 18 props, 19 finger segments, 20-21 reserved, 22-23 payload size
  kLegacy,   // 17-23 reserved, all zero (MVN before 2019)
  kCount
};
inline constexpr std::size_t kHeaderLayoutCount = static_cast<std::size_t>(HeaderLayout::kCount);
// "current", "legacy"
const char* to_string(HeaderLayout layout);

// why a valid item was not kept (BodyFrame holds the 23 body segments and the 22 joints only)
enum class SkippedItem : std::uint8_t {
  kPropOrFingerSegment,  // a pose item of a prop or a finger-tracking segment
  kPropOrFingerJoint,    // a joint-angle item whose parent or child is a prop or a finger-tracking segment
  kOtherBodyJoint,       // a joint-angle item of two body segments that is none of the 22 joints (the ergonomic
                         // joint angles newer MVN versions append: T8-Head, Pelvis-T8, ...)
  kCount
};
inline constexpr std::size_t kSkippedItemCount = static_cast<std::size_t>(SkippedItem::kCount);
// "prop-or-finger-segment", "prop-or-finger-joint", "other-body-joint"
const char* to_string(SkippedItem reason);

// why a datagram was not used (kOk: it was); the receiver counts each reason
enum class DatagramStatus : std::uint8_t {
  kOk,
  // malformed: found by parse_datagram
  kTruncated,           // shorter than the 24-byte header, or than the header plus its payload size
  kOversized,           // longer than the header plus its payload size, or than kMaxDatagramBytes
  kBadId,               // does not start with "MXTP"
  kBadType,             // the message type is not two ASCII digits
  kUnsupportedType,     // an MVN message type not read here (01, 03, 12, 13, 25, ...)
  kBadSegmentCount,     // the header's number of body segments is neither 23 nor 0 (unset)
  kItemCountMismatch,   // payload size != number of items x item size, no item (or a centre of mass with items != 1)
  kBadItemId,           // a segment or point ID outside the body and the props and fingers the header declares
                        // (up to kMaxLegacySegmentId with a legacy header)
  kDuplicateItem,       // the same segment or joint twice in one sample
  kNonFinite,           // a NaN or infinite float
  kOutOfRange,          // a position beyond kMaxAbsPositionM or a joint angle beyond kMaxAbsJointAngleDeg
  kNonUnitQuaternion,   // an orientation whose norm differs from 1 by more than kUnitQuaternionTolerance
  // well formed but not used: found by MvnReceiver
  kOtherCharacter,      // a character ID other than the one received
  kNotExpected,         // a message type the receiver was not configured to assemble
  kStale,               // a sample counter older than the one in progress or the last completed; or a datagram
                        // of the last completed sample that carries parts of it again (a repeated datagram)
  kInconsistentSample,  // the same sample counter as the sample in progress (or just handed out) with another
                        // time code
  kCount                // the number of statuses, for per-reason arrays
};
inline constexpr std::size_t kDatagramStatusCount = static_cast<std::size_t>(DatagramStatus::kCount);

// a short name of a status ("truncated", "bad-id", ...)
const char* to_string(DatagramStatus status);

// the 24-byte header of a datagram, decoded
struct MvnHeader {
  int message_type = 0;                                 // 2 for "MXTP02"
  std::uint32_t sample_counter = 0;                     // the sample this datagram belongs to
  std::uint8_t datagram_counter = kLastDatagramFlag;    // bit 7: last of its message; bits 0-6: index
  std::uint8_t item_count = 0;                          // items in this datagram
  std::uint32_t time_code_ms = 0;                       // [ms] since the start of the recording (or of the day)
  std::uint8_t character_id = 0;                        // which avatar (MVN streams one per character)
  HeaderLayout layout = HeaderLayout::kCurrent;         // of bytes 17-23; with kLegacy the four below are 0
  std::uint8_t body_segment_count = kSegmentCount;      // 23 (0: unset)
  std::uint8_t prop_count = 0;                          // props after the body segments
  std::uint8_t finger_segment_count = 0;                // finger segments after the props
  std::uint16_t payload_bytes = 0;                      // datagram length - kHeaderBytes

  // whether this is the last datagram of its message
  bool is_last_datagram() const { return (datagram_counter & kLastDatagramFlag) != 0; }
  // the datagram's index within its message (bits 0-6 of the datagram counter)
  int datagram_index() const { return datagram_counter & 0x7f; }
};

// what one valid datagram carried
struct MvnMessage {
  MvnHeader header;
  bool header_decoded = false;          // header holds the datagram's fields (false when rejected before them)
  BodyFrame values;                     // only the parts flagged below are meaningful; the rest keep defaults
  std::bitset<kSegmentCount> segments;  // body segments carried (message 02)
  std::bitset<kJointCount> joints;      // joints carried (message 20)
  bool com = false;                     // the centre of mass was carried (message 24)
  std::array<int, kSkippedItemCount> skipped{};  // valid items not kept, by SkippedItem

  // whether it carried anything a BodyFrame keeps
  bool carries_body() const { return segments.any() || joints.any() || com; }
  // all valid items not kept
  int skipped_total() const { return skipped[0] + skipped[1] + skipped[2]; }
};

// reads and checks one datagram. On kOk, out holds all it carried. On another status, out.header_decoded says
// whether out.header was read (a datagram of 24 bytes or more starting "MXTP" and two digits), for log messages;
// the rest of out is unspecified.
DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, MvnMessage& out);

// how the encoder lays out a sample: this project's own stream by default (current header, one datagram per
// message, the 22 joints), or as other MVN versions send it, to test receivers against them
struct EncodeLayout {
  HeaderLayout header = HeaderLayout::kCurrent;
  // 20 with MVN's 6 ergonomic joint angles after the 22 joints (28 items; their angles are 0: this emulates the
  // layout, not MVN's ergonomics)
  bool ergonomic_joints = false;
  // 0..kMaxFingerSegments: the 02 message in two datagrams, the 23 body segments (datagram counter 0x00), then
  // this many finger-tracking segments (0x81), each at the pose of its hand (left hand first half, right hand
  // second half); with a current header both datagrams declare them (byte 19)
  int finger_segments = 0;
};

// the 6 ergonomic joint angles of newer MVN versions as (parent, child) segment indices (0-based, as
// kJointSegments; Pelvis-Pelvis and Pelvis-T8 stand for the vertical-Pelvis and vertical-T8 angles), in the order
// MVN appends them after the 22 joints
inline constexpr std::array<std::array<int, 2>, 6> kErgonomicJointSegments = {
    {{4, 6}, {4, 12}, {4, 8}, {0, 4}, {0, 0}, {0, 4}}};

// the datagrams of one sample, in fixed storage: 02 (one or two datagrams), then 20 when the frame has joint
// angles, then 24 when it has a centre of mass
struct SampleDatagrams {
  // the largest datagram written: the header and 40 finger-segment pose items
  static constexpr std::size_t kCapacityBytes = kHeaderBytes + kMaxFingerSegments * kPoseItemBytes;  // 1304
  static constexpr int kMaxDatagrams = 4;
  std::array<std::array<std::uint8_t, kCapacityBytes>, kMaxDatagrams> buffers{};
  std::array<std::size_t, kMaxDatagrams> sizes{};
  int count = 0;

  // datagram i (0 <= i < count)
  std::span<const std::uint8_t> datagram(int i) const {
    return {buffers[static_cast<std::size_t>(i)].data(), sizes[static_cast<std::size_t>(i)]};
  }
};

// the datagram sizes the encoders write [bytes]
inline constexpr std::size_t kPoseDatagramBytes = kHeaderBytes + kSegmentCount * kPoseItemBytes;    // 760
inline constexpr std::size_t kJointDatagramBytes = kHeaderBytes + kJointCount * kJointItemBytes;    // 464
inline constexpr std::size_t kErgonomicJointDatagramBytes =
    kHeaderBytes + (kJointCount + kErgonomicJointSegments.size()) * kJointItemBytes;                 // 584
inline constexpr std::size_t kComDatagramBytes = kHeaderBytes + kComItemBytes;                      // 36

// writes the 02 message of a frame (sample counter and time code from the frame) into out and returns its size,
// or 0 when out is shorter than kPoseDatagramBytes. Values are rounded to float32 (to_float32); the frame is not
// checked (encode_sample does).
std::size_t encode_pose(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out);
// the same for the 20 message (joint angles, whatever has_joint_angles says); 0 when out is too short
std::size_t encode_joint_angles(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out);
// the same for the 24 message (centre of mass, whatever has_com says); 0 when out is too short
std::size_t encode_centre_of_mass(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out);

// checks the frame (check_frame, so that only what a receiver accepts is sent) and writes its datagrams in the given
// layout; on any status but kOk (kOutOfRange too for finger_segments outside 0..kMaxFingerSegments), out.count is 0
DatagramStatus encode_sample(const BodyFrame& frame, std::uint8_t character_id, SampleDatagrams& out,
                             const EncodeLayout& layout = {});

}  // namespace prescient::mocap
