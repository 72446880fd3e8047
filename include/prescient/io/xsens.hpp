// io/xsens.hpp: readers for Xsens MVN exports (segment poses pN.csv, joint angles N.csv) and the MVN body layout.
#pragma once

#include <array>
#include <filesystem>
#include <string_view>

#include "prescient/core/trajectory.hpp"

namespace prescient::io {

// the 23 segments of the Xsens MVN body model, in the standard MVN order (segment s starts at column 7*s)
inline constexpr std::array<std::string_view, 23> kXsensSegments = {
    "Pelvis",        "L5",           "L3",          "T12",          "T8",            "Neck",
    "Head",          "RightShoulder", "RightUpperArm", "RightForeArm", "RightHand",    "LeftShoulder",
    "LeftUpperArm",  "LeftForeArm",  "LeftHand",    "RightUpperLeg", "RightLowerLeg", "RightFoot",
    "RightToe",      "LeftUpperLeg", "LeftLowerLeg", "LeftFoot",     "LeftToe"};

// the 22 joints of the Xsens MVN body model, in the standard MVN order (joint j starts at column 3*j)
inline constexpr std::array<std::string_view, 22> kXsensJoints = {
    "jL5S1",          "jL4L3",         "jL1T12",      "jT9T8",       "jT1C7",        "jC1Head",
    "jRightT4Shoulder", "jRightShoulder", "jRightElbow", "jRightWrist", "jLeftT4Shoulder", "jLeftShoulder",
    "jLeftElbow",     "jLeftWrist",    "jRightHip",   "jRightKnee",  "jRightAnkle",  "jRightBallFoot",
    "jLeftHip",       "jLeftKnee",     "jLeftAnkle",  "jLeftBallFoot"};

inline constexpr int kXsensSegmentColumns = 7 * 23;  // 161
inline constexpr int kXsensJointColumns = 3 * 22;    // 66
// the export quirk of the shipped recordings: quaternions are scaled by 180/pi
inline constexpr double kXsensQuaternionScale = 57.29577951308232;

// reads a segment-pose export (pN.csv: 161 columns, no header) sampled at rate_hz. Columns of the result:
// "<Segment>_x/_y/_z" [m] then "<Segment>_qw/_qx/_qy/_qz" [1], the quaternion divided by 180/pi and checked to be
// unit within 1e-3 (a row that is not is an core::InputError naming line and column).
core::Trajectory read_xsens_segments(const std::filesystem::path& path, double rate_hz);

// reads a joint-angle export (N.csv: 66 columns, no header) sampled at rate_hz. Columns: "<joint>_x/_y/_z" [deg],
// the third angle of each joint being flexion/extension.
core::Trajectory read_xsens_joints(const std::filesystem::path& path, double rate_hz);

}  // namespace prescient::io
