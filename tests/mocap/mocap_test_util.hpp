// mocap/mocap_test_util.hpp: shared helpers of the mocap tests (bitwise frame comparison, seeded random frames).
#pragma once

#include <gtest/gtest.h>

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

}  // namespace prescient::mocap::testing
