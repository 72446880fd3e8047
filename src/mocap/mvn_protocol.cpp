// mocap/mvn_protocol.cpp: encoding and bounds-checked parsing of MVN network streaming datagrams.
#include "prescient/mocap/mvn_protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace prescient::mocap {

namespace {

constexpr std::uint8_t kIdPrefix[4] = {'M', 'X', 'T', 'P'};

// the joint whose child is segment s (0-based), or -1 for the pelvis (no parent joint)
constexpr std::array<int, kSegmentCount> make_joint_of_child() {
  std::array<int, kSegmentCount> joint{};
  for (int& j : joint) j = -1;
  for (std::size_t j = 0; j < kJointSegments.size(); ++j) {
    joint[static_cast<std::size_t>(kJointSegments[j][1])] = static_cast<int>(j);
  }
  return joint;
}
constexpr std::array<int, kSegmentCount> kJointOfChild = make_joint_of_child();

// big-endian reads at an offset the caller has checked to be in bounds
std::uint16_t read_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }
std::uint32_t read_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}
double read_f32(const std::uint8_t* p) { return static_cast<double>(std::bit_cast<float>(read_u32(p))); }

// big-endian writes into a buffer the caller has sized
std::uint8_t* write_u8(std::uint8_t* p, std::uint8_t v) {
  *p = v;
  return p + 1;
}
std::uint8_t* write_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
  return p + 2;
}
std::uint8_t* write_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
  return p + 4;
}
std::uint8_t* write_f32(std::uint8_t* p, double v) { return write_u32(p, std::bit_cast<std::uint32_t>(to_float32(v))); }

// what a datagram's header says besides the frame's sample counter and time code
struct HeaderFields {
  int message_type = 0;
  std::uint8_t character_id = 0;
  std::uint8_t item_count = 0;
  std::uint8_t datagram_counter = kLastDatagramFlag;  // index 0, the last (only) datagram of its message
  HeaderLayout layout = HeaderLayout::kCurrent;
  std::uint8_t finger_segments = 0;                   // declared with a current layout
};

// writes the 24-byte header of a datagram of one frame
std::uint8_t* write_header(std::uint8_t* p, const BodyFrame& frame, const HeaderFields& h, std::size_t item_bytes) {
  std::memcpy(p, kIdPrefix, 4);
  p[4] = static_cast<std::uint8_t>('0' + h.message_type / 10);
  p[5] = static_cast<std::uint8_t>('0' + h.message_type % 10);
  p += 6;
  p = write_u32(p, frame.sample_counter);
  p = write_u8(p, h.datagram_counter);
  p = write_u8(p, h.item_count);
  p = write_u32(p, frame.time_code_ms);
  p = write_u8(p, h.character_id);
  if (h.layout == HeaderLayout::kLegacy) {
    std::memset(p, 0, 7);  // reserved
    return p + 7;
  }
  p = write_u8(p, static_cast<std::uint8_t>(kSegmentCount));
  p = write_u8(p, 0);  // props
  p = write_u8(p, h.finger_segments);
  p = write_u16(p, 0);  // reserved
  return write_u16(p, static_cast<std::uint16_t>(h.item_count * item_bytes));
}

// writes one pose item
std::uint8_t* write_pose_item(std::uint8_t* p, std::uint32_t id, const BodyFrame& frame, int s) {
  p = write_u32(p, id);
  for (int k = 0; k < 3; ++k) p = write_f32(p, frame.segment_position_m(k, s));
  for (int k = 0; k < 4; ++k) p = write_f32(p, frame.segment_orientation_wxyz(k, s));
  return p;
}

// writes one joint-angle item of the segments parent and child (0-based), local point index 0
std::uint8_t* write_joint_item(std::uint8_t* p, int parent, int child, double x, double y, double z) {
  p = write_u32(p, static_cast<std::uint32_t>(segment_id(parent)) << 8);
  p = write_u32(p, static_cast<std::uint32_t>(segment_id(child)) << 8);
  p = write_f32(p, x);
  p = write_f32(p, y);
  return write_f32(p, z);
}

// the 02 datagram of the body segments; its size
std::size_t write_pose(const BodyFrame& frame, const HeaderFields& h, std::uint8_t* out) {
  HeaderFields f = h;
  f.message_type = kMessagePoseQuaternion;
  f.item_count = static_cast<std::uint8_t>(kSegmentCount);
  std::uint8_t* p = write_header(out, frame, f, kPoseItemBytes);
  for (int s = 0; s < kSegmentCount; ++s) p = write_pose_item(p, static_cast<std::uint32_t>(segment_id(s)), frame, s);
  return static_cast<std::size_t>(p - out);
}

// the 02 datagram of h.finger_segments finger segments (IDs after the body, no props), each at its hand's pose
std::size_t write_finger_part(const BodyFrame& frame, const HeaderFields& h, std::uint8_t* out) {
  constexpr int kLeftHand = 14, kRightHand = 10;  // indices into kXsensSegments
  HeaderFields f = h;
  f.message_type = kMessagePoseQuaternion;
  f.item_count = h.finger_segments;
  std::uint8_t* p = write_header(out, frame, f, kPoseItemBytes);
  for (int i = 0; i < h.finger_segments; ++i) {
    const int hand = 2 * i < h.finger_segments ? kLeftHand : kRightHand;
    p = write_pose_item(p, static_cast<std::uint32_t>(kSegmentCount + 1 + i), frame, hand);
  }
  return static_cast<std::size_t>(p - out);
}

// the 20 datagram: the 22 joints, then the 6 ergonomic joint angles (at 0) when asked; its size
std::size_t write_joint_angles(const BodyFrame& frame, const HeaderFields& h, bool ergonomic, std::uint8_t* out) {
  HeaderFields f = h;
  f.message_type = kMessageJointAngles;
  f.item_count = static_cast<std::uint8_t>(kJointCount + (ergonomic ? kErgonomicJointSegments.size() : 0));
  std::uint8_t* p = write_header(out, frame, f, kJointItemBytes);
  for (int j = 0; j < kJointCount; ++j) {
    const auto& [parent, child] = kJointSegments[static_cast<std::size_t>(j)];
    p = write_joint_item(p, parent, child, frame.joint_angle_deg(0, j), frame.joint_angle_deg(1, j),
                         frame.joint_angle_deg(2, j));
  }
  if (ergonomic) {
    for (const auto& [parent, child] : kErgonomicJointSegments) p = write_joint_item(p, parent, child, 0.0, 0.0, 0.0);
  }
  return static_cast<std::size_t>(p - out);
}

// the 24 datagram; its size
std::size_t write_centre_of_mass(const BodyFrame& frame, const HeaderFields& h, std::uint8_t* out) {
  HeaderFields f = h;
  f.message_type = kMessageCentreOfMass;
  f.item_count = 1;
  std::uint8_t* p = write_header(out, frame, f, kComItemBytes);
  for (int k = 0; k < 3; ++k) p = write_f32(p, frame.com_position_m(k));
  return static_cast<std::size_t>(p - out);
}

// the size of one item of a supported message type, 0 for any other type
std::size_t item_bytes(int message_type) {
  switch (message_type) {
    case kMessagePoseQuaternion: return kPoseItemBytes;
    case kMessageJointAngles: return kJointItemBytes;
    case kMessageCentreOfMass: return kComItemBytes;
    default: return 0;
  }
}

// the status of n floats read at p, each bounded by max_abs
DatagramStatus check_values(const double* v, int n, double max_abs) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return DatagramStatus::kNonFinite;
  }
  for (int i = 0; i < n; ++i) {
    if (std::abs(v[i]) > max_abs) return DatagramStatus::kOutOfRange;
  }
  return DatagramStatus::kOk;
}

// the largest segment ID a datagram may carry: the body, then the props and finger segments its header declares
// (a legacy header declares none: as many as MVN sends at most)
std::uint32_t max_segment_id(const MvnHeader& header) {
  if (header.layout == HeaderLayout::kLegacy) return kMaxLegacySegmentId;
  return static_cast<std::uint32_t>(kSegmentCount) + header.prop_count + header.finger_segment_count;
}

DatagramStatus parse_pose_items(const std::uint8_t* items, MvnMessage& out) {
  const std::uint32_t max_id = max_segment_id(out.header);
  for (int i = 0; i < out.header.item_count; ++i) {
    const std::uint8_t* p = items + static_cast<std::size_t>(i) * kPoseItemBytes;
    const std::uint32_t id = read_u32(p);  // an int32 on the wire: a negative ID reads as a huge one, rejected alike
    double v[7];
    for (int k = 0; k < 7; ++k) v[k] = read_f32(p + 4 + 4 * k);
    const bool body = id >= 1 && id <= static_cast<std::uint32_t>(kSegmentCount);
    if (id < 1 || id > max_id) return DatagramStatus::kBadItemId;
    if (DatagramStatus s = check_values(v, 3, kMaxAbsPositionM); s != DatagramStatus::kOk) return s;
    if (DatagramStatus s = check_values(v + 3, 4, 2.0); s != DatagramStatus::kOk) {
      return s == DatagramStatus::kOutOfRange ? DatagramStatus::kNonUnitQuaternion : s;
    }
    const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    if (std::abs(norm - 1.0) > kUnitQuaternionTolerance) return DatagramStatus::kNonUnitQuaternion;
    if (!body) {
      ++out.skipped[static_cast<std::size_t>(SkippedItem::kPropOrFingerSegment)];
      continue;
    }
    const int s = static_cast<int>(id) - 1;
    if (out.segments.test(static_cast<std::size_t>(s))) return DatagramStatus::kDuplicateItem;
    out.segments.set(static_cast<std::size_t>(s));
    out.values.segment_position_m.col(s) << v[0], v[1], v[2];
    out.values.segment_orientation_wxyz.col(s) << v[3], v[4], v[5], v[6];
  }
  return DatagramStatus::kOk;
}

DatagramStatus parse_joint_items(const std::uint8_t* items, MvnMessage& out) {
  const std::uint32_t max_id = max_segment_id(out.header);
  for (int i = 0; i < out.header.item_count; ++i) {
    const std::uint8_t* p = items + static_cast<std::size_t>(i) * kJointItemBytes;
    const std::uint32_t parent_id = read_u32(p) >> 8;  // point ID = 256 * segment ID + local point index
    const std::uint32_t child_id = read_u32(p + 4) >> 8;
    double v[3];
    for (int k = 0; k < 3; ++k) v[k] = read_f32(p + 8 + 4 * k);
    if (parent_id < 1 || parent_id > max_id || child_id < 1 || child_id > max_id) return DatagramStatus::kBadItemId;
    const bool body = parent_id <= static_cast<std::uint32_t>(kSegmentCount) &&
                      child_id <= static_cast<std::uint32_t>(kSegmentCount);
    int j = -1;
    if (body) {
      j = kJointOfChild[child_id - 1];
      if (j >= 0 && kJointSegments[static_cast<std::size_t>(j)][0] != static_cast<int>(parent_id) - 1) j = -1;
    }
    if (DatagramStatus s = check_values(v, 3, kMaxAbsJointAngleDeg); s != DatagramStatus::kOk) return s;
    if (j < 0) {  // a joint of the fingers or of a prop, or a pair of body segments that is none of the 22 joints
      ++out.skipped[static_cast<std::size_t>(body ? SkippedItem::kOtherBodyJoint : SkippedItem::kPropOrFingerJoint)];
      continue;
    }
    if (out.joints.test(static_cast<std::size_t>(j))) return DatagramStatus::kDuplicateItem;
    out.joints.set(static_cast<std::size_t>(j));
    out.values.joint_angle_deg.col(j) << v[0], v[1], v[2];
  }
  return DatagramStatus::kOk;
}

DatagramStatus parse_com_item(const std::uint8_t* item, MvnMessage& out) {
  double v[3];
  for (int k = 0; k < 3; ++k) v[k] = read_f32(item + 4 * k);
  if (DatagramStatus s = check_values(v, 3, kMaxAbsPositionM); s != DatagramStatus::kOk) return s;
  out.values.com_position_m << v[0], v[1], v[2];
  out.com = true;
  return DatagramStatus::kOk;
}

}  // namespace

const char* to_string(HeaderLayout layout) {
  switch (layout) {
    case HeaderLayout::kCurrent: return "current";
    case HeaderLayout::kLegacy: return "legacy";
    case HeaderLayout::kCount: break;
  }
  return "unknown";
}

const char* to_string(SkippedItem reason) {
  switch (reason) {
    case SkippedItem::kPropOrFingerSegment: return "prop-or-finger-segment";
    case SkippedItem::kPropOrFingerJoint: return "prop-or-finger-joint";
    case SkippedItem::kOtherBodyJoint: return "other-body-joint";
    case SkippedItem::kCount: break;
  }
  return "unknown";
}

const char* to_string(DatagramStatus status) {
  switch (status) {
    case DatagramStatus::kOk: return "ok";
    case DatagramStatus::kTruncated: return "truncated";
    case DatagramStatus::kOversized: return "oversized";
    case DatagramStatus::kBadId: return "bad-id";
    case DatagramStatus::kBadType: return "bad-type";
    case DatagramStatus::kUnsupportedType: return "unsupported-type";
    case DatagramStatus::kBadSegmentCount: return "bad-segment-count";
    case DatagramStatus::kItemCountMismatch: return "item-count-mismatch";
    case DatagramStatus::kBadItemId: return "bad-item-id";
    case DatagramStatus::kDuplicateItem: return "duplicate-item";
    case DatagramStatus::kNonFinite: return "non-finite";
    case DatagramStatus::kOutOfRange: return "out-of-range";
    case DatagramStatus::kNonUnitQuaternion: return "non-unit-quaternion";
    case DatagramStatus::kOtherCharacter: return "other-character";
    case DatagramStatus::kNotExpected: return "not-expected";
    case DatagramStatus::kStale: return "stale";
    case DatagramStatus::kInconsistentSample: return "inconsistent-sample";
    case DatagramStatus::kCount: break;
  }
  return "unknown";
}

DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, MvnMessage& out) {
  out.header = MvnHeader{};
  out.header_decoded = false;
  out.segments.reset();
  out.joints.reset();
  out.com = false;
  out.skipped = {};
  if (datagram.size() > kMaxDatagramBytes) return DatagramStatus::kOversized;
  if (datagram.size() < kHeaderBytes) return DatagramStatus::kTruncated;
  const std::uint8_t* p = datagram.data();
  if (std::memcmp(p, kIdPrefix, 4) != 0) return DatagramStatus::kBadId;
  if (p[4] < '0' || p[4] > '9' || p[5] < '0' || p[5] > '9') return DatagramStatus::kBadType;

  MvnHeader& h = out.header;
  h.message_type = (p[4] - '0') * 10 + (p[5] - '0');
  h.sample_counter = read_u32(p + 6);
  h.datagram_counter = p[10];
  h.item_count = p[11];
  h.time_code_ms = read_u32(p + 12);
  h.character_id = p[16];
  const bool legacy = std::all_of(p + 17, p + kHeaderBytes, [](std::uint8_t b) { return b == 0; });
  h.layout = legacy ? HeaderLayout::kLegacy : HeaderLayout::kCurrent;
  h.body_segment_count = p[17];
  h.prop_count = p[18];
  h.finger_segment_count = p[19];
  h.payload_bytes = read_u16(p + 22);
  out.header_decoded = true;

  const std::size_t item_size = item_bytes(h.message_type);
  if (item_size == 0) return DatagramStatus::kUnsupportedType;
  if (legacy) {
    // no payload size: the items the header counts must fill the datagram exactly
    if (h.item_count == 0) return DatagramStatus::kItemCountMismatch;
    const std::size_t expected_bytes = kHeaderBytes + static_cast<std::size_t>(h.item_count) * item_size;
    if (datagram.size() < expected_bytes) return DatagramStatus::kTruncated;
    if (datagram.size() > expected_bytes) return DatagramStatus::kOversized;
    h.payload_bytes = static_cast<std::uint16_t>(expected_bytes - kHeaderBytes);  // at most 255 x 32
  } else {
    const std::size_t expected_bytes = kHeaderBytes + h.payload_bytes;
    if (datagram.size() < expected_bytes) return DatagramStatus::kTruncated;
    if (datagram.size() > expected_bytes) return DatagramStatus::kOversized;
    if (h.body_segment_count != 0 && h.body_segment_count != kSegmentCount) return DatagramStatus::kBadSegmentCount;
    if (h.item_count == 0 || static_cast<std::size_t>(h.item_count) * item_size != h.payload_bytes) {
      return DatagramStatus::kItemCountMismatch;
    }
  }

  const std::uint8_t* items = p + kHeaderBytes;  // h.item_count * item_size bytes, all inside the datagram
  switch (h.message_type) {
    case kMessagePoseQuaternion: return parse_pose_items(items, out);
    case kMessageJointAngles: return parse_joint_items(items, out);
    default:
      if (h.item_count != 1) return DatagramStatus::kItemCountMismatch;
      return parse_com_item(items, out);
  }
}

std::size_t encode_pose(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out) {
  if (out.size() < kPoseDatagramBytes) return 0;
  return write_pose(frame, HeaderFields{.character_id = character_id}, out.data());
}

std::size_t encode_joint_angles(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out) {
  if (out.size() < kJointDatagramBytes) return 0;
  return write_joint_angles(frame, HeaderFields{.character_id = character_id}, false, out.data());
}

std::size_t encode_centre_of_mass(const BodyFrame& frame, std::uint8_t character_id, std::span<std::uint8_t> out) {
  if (out.size() < kComDatagramBytes) return 0;
  return write_centre_of_mass(frame, HeaderFields{.character_id = character_id}, out.data());
}

DatagramStatus encode_sample(const BodyFrame& frame, std::uint8_t character_id, SampleDatagrams& out,
                             const EncodeLayout& layout) {
  out.count = 0;
  switch (check_frame(frame)) {
    case FrameStatus::kOk: break;
    case FrameStatus::kNonFinite: return DatagramStatus::kNonFinite;
    case FrameStatus::kOutOfRange: return DatagramStatus::kOutOfRange;
    case FrameStatus::kNonUnitQuaternion: return DatagramStatus::kNonUnitQuaternion;
  }
  if (layout.finger_segments < 0 || layout.finger_segments > kMaxFingerSegments) return DatagramStatus::kOutOfRange;
  HeaderFields h{.character_id = character_id, .layout = layout.header};
  std::size_t n = 0;
  if (layout.finger_segments > 0) {
    h.finger_segments = static_cast<std::uint8_t>(layout.finger_segments);
    h.datagram_counter = 0;  // index 0, more to come
    out.sizes[n] = write_pose(frame, h, out.buffers[n].data());
    ++n;
    h.datagram_counter = kLastDatagramFlag | 1;
    out.sizes[n] = write_finger_part(frame, h, out.buffers[n].data());
    ++n;
    h.datagram_counter = kLastDatagramFlag;  // the other messages: one datagram each
  } else {
    out.sizes[n] = write_pose(frame, h, out.buffers[n].data());
    ++n;
  }
  if (frame.has_joint_angles) {
    out.sizes[n] = write_joint_angles(frame, h, layout.ergonomic_joints, out.buffers[n].data());
    ++n;
  }
  if (frame.has_com) {
    out.sizes[n] = write_centre_of_mass(frame, h, out.buffers[n].data());
    ++n;
  }
  out.count = static_cast<int>(n);
  return DatagramStatus::kOk;
}

}  // namespace prescient::mocap
