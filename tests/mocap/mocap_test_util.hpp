// mocap/mocap_test_util.hpp: shared helpers of the mocap tests (bitwise frame comparison, seeded random frames).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include "prescient/mocap/frame.hpp"

namespace prescient::mocap::testing {

// the shipped Xsens recordings
inline const std::filesystem::path kPutasideBox =
    std::filesystem::path(PRESCIENT_SOURCE_DIR) / "data" / "putaside_box";

// success when the two blocks hold the same bit patterns, element by element
template <typename A, typename B>
::testing::AssertionResult bits_equal(const char* what, const A& a, const B& b) {
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    for (Eigen::Index r = 0; r < a.rows(); ++r) {
      if (std::bit_cast<std::uint64_t>(a(r, c)) != std::bit_cast<std::uint64_t>(b(r, c))) {
        return ::testing::AssertionFailure() << what << "(" << r << ", " << c << ") differs: " << a(r, c) << " vs "
                                             << b(r, c);
      }
    }
  }
  return ::testing::AssertionSuccess();
}

// success when two frames are equal bit for bit (every field, whatever the flags say)
inline ::testing::AssertionResult frames_bit_equal(const BodyFrame& a, const BodyFrame& b) {
  if (a.sample_counter != b.sample_counter) {
    return ::testing::AssertionFailure() << "sample_counter " << a.sample_counter << " vs " << b.sample_counter;
  }
  if (a.time_code_ms != b.time_code_ms) {
    return ::testing::AssertionFailure() << "time_code_ms " << a.time_code_ms << " vs " << b.time_code_ms;
  }
  if (a.has_joint_angles != b.has_joint_angles) return ::testing::AssertionFailure() << "has_joint_angles differs";
  if (a.has_com != b.has_com) return ::testing::AssertionFailure() << "has_com differs";
  if (auto r = bits_equal("segment_position_m", a.segment_position_m, b.segment_position_m); !r) return r;
  if (auto r = bits_equal("segment_orientation_wxyz", a.segment_orientation_wxyz, b.segment_orientation_wxyz); !r) {
    return r;
  }
  if (auto r = bits_equal("joint_angle_deg", a.joint_angle_deg, b.joint_angle_deg); !r) return r;
  return bits_equal("com_position_m", a.com_position_m, b.com_position_m);
}

// a frame of random values within the protocol's bounds: positions in [-3, 3] m, random unit quaternions, joint
// angles in [-180, 180] deg, centre of mass in [-3, 3] m; both optional parts present
inline BodyFrame random_frame(std::mt19937& rng, std::uint32_t sample_counter) {
  std::uniform_real_distribution<double> position(-3.0, 3.0);
  std::uniform_real_distribution<double> angle(-180.0, 180.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  BodyFrame frame;
  frame.sample_counter = sample_counter;
  frame.time_code_ms = 36'000'000u + sample_counter * 17u;
  for (int s = 0; s < kSegmentCount; ++s) {
    for (int k = 0; k < 3; ++k) frame.segment_position_m(k, s) = position(rng);
    Eigen::Vector4d q;
    for (int k = 0; k < 4; ++k) q(k) = gauss(rng);
    frame.segment_orientation_wxyz.col(s) = q.normalized();
  }
  frame.has_joint_angles = true;
  for (int j = 0; j < kJointCount; ++j) {
    for (int k = 0; k < 3; ++k) frame.joint_angle_deg(k, j) = angle(rng);
  }
  frame.has_com = true;
  for (int k = 0; k < 3; ++k) frame.com_position_m(k) = position(rng);
  return frame;
}

// big-endian fields of a datagram under construction (the MVN network byte order)
using Bytes = std::vector<std::uint8_t>;
inline void put_u16(Bytes& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v >> 8);
  b[at + 1] = static_cast<std::uint8_t>(v);
}
inline void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(v >> (24 - 8 * k));
}
inline void put_f32(Bytes& b, std::size_t at, float v) { put_u32(b, at, std::bit_cast<std::uint32_t>(v)); }
inline std::uint32_t get_u32(const Bytes& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

// a datagram written field by field from the byte layout of the MVN streaming specification (and of Xsens' own
// parser), not by the encoder under test: the header of either layout, then the items appended
struct SpecHeader {
  int message_type = 2;                // 2, 20, 24
  std::uint32_t sample_counter = 0;
  std::uint8_t datagram_counter = 0x80;
  std::uint32_t time_code_ms = 0;
  std::uint8_t character_id = 0;
  bool legacy = false;                 // bytes 17-23 reserved (zero), as MVN before 2019 sends them
  std::uint8_t body_segments = 23, props = 0, finger_segments = 0;  // bytes 17, 18, 19 (current layout)
};

class SpecDatagram {
 public:
  explicit SpecDatagram(const SpecHeader& header) : header_(header) {}

  // a pose item: segment ID, position [m], quaternion (w, x, y, z)
  SpecDatagram& pose(std::uint32_t segment_id, const std::array<float, 3>& p, const std::array<float, 4>& q) {
    append_u32(segment_id);
    for (float v : p) append_f32(v);
    for (float v : q) append_f32(v);
    return item();
  }
  // the pose item of segment s (0-based) of a frame, under the ID given (segment s + 1 for the body)
  SpecDatagram& pose_of(std::uint32_t segment_id, const BodyFrame& frame, int s) {
    const auto f = [](double v) { return static_cast<float>(v); };
    return pose(segment_id,
                {f(frame.segment_position_m(0, s)), f(frame.segment_position_m(1, s)), f(frame.segment_position_m(2, s))},
                {f(frame.segment_orientation_wxyz(0, s)), f(frame.segment_orientation_wxyz(1, s)),
                 f(frame.segment_orientation_wxyz(2, s)), f(frame.segment_orientation_wxyz(3, s))});
  }
  // a joint-angle item: parent and child point IDs (256 x segment ID + local point), rotation about x, y, z [deg]
  SpecDatagram& joint(std::uint32_t parent_point, std::uint32_t child_point, float x, float y, float z) {
    append_u32(parent_point);
    append_u32(child_point);
    append_f32(x);
    append_f32(y);
    append_f32(z);
    return item();
  }
  // the centre-of-mass item [m]
  SpecDatagram& com(float x, float y, float z) {
    append_f32(x);
    append_f32(y);
    append_f32(z);
    return item();
  }

  // the whole datagram
  Bytes bytes() const {
    Bytes b(24 + payload_.size(), 0);  // sized at once (GCC 12 misreads an insert after the header as out of bounds)
    const char id[] = {'M', 'X', 'T', 'P', static_cast<char>('0' + header_.message_type / 10),
                       static_cast<char>('0' + header_.message_type % 10)};
    for (std::size_t k = 0; k < 6; ++k) b[k] = static_cast<std::uint8_t>(id[k]);
    put_u32(b, 6, header_.sample_counter);
    b[10] = header_.datagram_counter;
    b[11] = static_cast<std::uint8_t>(items_);
    put_u32(b, 12, header_.time_code_ms);
    b[16] = header_.character_id;
    if (!header_.legacy) {
      b[17] = header_.body_segments;
      b[18] = header_.props;
      b[19] = header_.finger_segments;
      put_u16(b, 22, static_cast<std::uint16_t>(payload_.size()));
    }
    std::copy(payload_.begin(), payload_.end(), b.begin() + 24);
    return b;
  }

 private:
  SpecDatagram& item() {
    ++items_;
    return *this;
  }
  void append_u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) payload_.push_back(static_cast<std::uint8_t>(v >> (24 - 8 * k)));
  }
  void append_f32(float v) { append_u32(std::bit_cast<std::uint32_t>(v)); }

  SpecHeader header_;
  Bytes payload_;
  int items_ = 0;
};

// MVN's body joints as (parent, child) segment IDs (1-based, the IDs on the wire), in kXsensJoints order, then the
// 6 ergonomic joint angles newer MVN versions append (T8-Head, T8-LeftUpperArm, T8-RightUpperArm, Pelvis-T8,
// vertical Pelvis, vertical T8), as Xsens' SDK lists them
inline constexpr std::array<std::array<std::uint32_t, 2>, 28> kSpecJointPairs = {{
    {1, 2},   {2, 3},   {3, 4},   {4, 5},   {5, 6},   {6, 7},   {5, 8},   {8, 9},   {9, 10},  {10, 11},
    {5, 12},  {12, 13}, {13, 14}, {14, 15}, {1, 16},  {16, 17}, {17, 18}, {18, 19}, {1, 20},  {20, 21},
    {21, 22}, {22, 23}, {5, 7},   {5, 13},  {5, 9},   {1, 5},   {1, 1},   {1, 5}}};

// the pose datagram of a frame's 23 body segments
inline Bytes spec_pose(const SpecHeader& h, const BodyFrame& frame) {
  SpecDatagram d(h);
  for (int s = 0; s < kSegmentCount; ++s) d.pose_of(static_cast<std::uint32_t>(s + 1), frame, s);
  return d.bytes();
}

// the joint-angle datagram of a frame: its 22 joints, then `extra` of the ergonomic pairs (0..6), whose angles are
// (e, -e, 2e) degrees for the e-th (nonzero: they must be skipped, not taken)
inline Bytes spec_joints(const SpecHeader& h, const BodyFrame& frame, int extra = 0) {
  SpecDatagram d(h);
  for (std::size_t j = 0; j < 22 + static_cast<std::size_t>(extra); ++j) {
    const auto [parent, child] = kSpecJointPairs[j];
    if (j < 22) {
      const auto c = static_cast<Eigen::Index>(j);
      d.joint(parent << 8, child << 8, static_cast<float>(frame.joint_angle_deg(0, c)),
              static_cast<float>(frame.joint_angle_deg(1, c)), static_cast<float>(frame.joint_angle_deg(2, c)));
    } else {
      const auto e = static_cast<float>(j - 21);
      d.joint(parent << 8, child << 8, e, -e, 2.0f * e);
    }
  }
  return d.bytes();
}

// the centre-of-mass datagram of a frame
inline Bytes spec_com(const SpecHeader& h, const BodyFrame& frame) {
  SpecDatagram d(h);
  d.com(static_cast<float>(frame.com_position_m(0)), static_cast<float>(frame.com_position_m(1)),
        static_cast<float>(frame.com_position_m(2)));
  return d.bytes();
}

// a datagram of n finger-tracking segments (IDs 24 .. 23 + n, the header declaring no props), each at the pose of
// body segment `at`
inline Bytes spec_fingers(const SpecHeader& h, const BodyFrame& frame, int n, int at) {
  SpecDatagram d(h);
  for (int i = 0; i < n; ++i) d.pose_of(static_cast<std::uint32_t>(24 + i), frame, at);
  return d.bytes();
}

}  // namespace prescient::mocap::testing
