// core/xsens.cpp: readers for Xsens MVN segment-pose and joint-angle exports.
#include "prescient/io/xsens.hpp"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"

namespace prescient::io {

using core::InputError;
using core::Motion;
using core::Trajectory;

// reads pN.csv: 23 segments x (position xyz [m], orientation scaled by 180/pi) into positions and unit quaternions
Trajectory read_xsens_segments(const std::filesystem::path& path, double rate_hz) {
  check_rate_hz(path.string(), rate_hz);
  const NumericTable table = read_numeric_table(path, false, kXsensSegmentColumns, Delimiter::kComma);
  Trajectory trajectory;
  trajectory.source = path.string();
  trajectory.values = table.values;
  trajectory.time_s = uniform_time_stamps(path.string(), table.values.rows(), rate_hz);
  trajectory.names.reserve(kXsensSegmentColumns);
  trajectory.units.reserve(kXsensSegmentColumns);
  for (const std::string_view segment : kXsensSegments) {
    for (const char* suffix : {"_x", "_y", "_z"}) {
      trajectory.names.push_back(std::string(segment) + suffix);
      trajectory.units.emplace_back("m");
    }
    for (const char* suffix : {"_qw", "_qx", "_qy", "_qz"}) {
      trajectory.names.push_back(std::string(segment) + suffix);
      trajectory.units.emplace_back("1");
    }
  }
  const int n_segments = static_cast<int>(kXsensSegments.size());
  for (int s = 0; s < n_segments; ++s) {
    trajectory.values.middleCols(7 * s + 3, 4) /= kXsensQuaternionScale;
  }
  // row by row so that the first faulty line of the file is the one reported
  for (Eigen::Index r = 0; r < trajectory.values.rows(); ++r) {
    for (int s = 0; s < n_segments; ++s) {
      const int first = 7 * s + 3;
      const double norm = trajectory.values.row(r).segment(first, 4).norm();
      if (std::abs(norm - 1.0) > 1e-3) {
        throw InputError(trajectory.source, static_cast<int>(r) + 1, first + 1,
                         fmt::format("orientation of segment {} has norm {:.6g}, expected 180/pi = {:.6g} "
                                     "within 0.1% (a unit quaternion scaled by the export)",
                                     kXsensSegments[s], norm * kXsensQuaternionScale, kXsensQuaternionScale));
      }
    }
  }
  return trajectory;
}

// reads N.csv: 22 joints x 3 angles [deg]
Trajectory read_xsens_joints(const std::filesystem::path& path, double rate_hz) {
  check_rate_hz(path.string(), rate_hz);
  const NumericTable table = read_numeric_table(path, false, kXsensJointColumns, Delimiter::kComma);
  Trajectory trajectory;
  trajectory.source = path.string();
  trajectory.values = table.values;
  trajectory.time_s = uniform_time_stamps(path.string(), table.values.rows(), rate_hz);
  trajectory.names.reserve(kXsensJointColumns);
  trajectory.units.reserve(kXsensJointColumns);
  for (const std::string_view joint : kXsensJoints) {
    for (const char* suffix : {"_x", "_y", "_z"}) {
      trajectory.names.push_back(std::string(joint) + suffix);
      trajectory.units.emplace_back("deg");
    }
  }
  return trajectory;
}

}  // namespace prescient::io
