// core/trajectory.cpp: lookup, validation, selection, slicing and linear resampling of trajectories.
#include "prescient/core/trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "prescient/core/error.hpp"

namespace prescient::core {

namespace {

// a double in its shortest round-trip form, as fmt's "{}" writes it (core depends on Eigen alone: no fmt here)
std::string shortest(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// throws unless the trajectory has at least one sample and consistent sizes
void require_samples(const Trajectory& trajectory, const char* what) {
  if (trajectory.values.rows() != trajectory.time_s.size() ||
      trajectory.values.cols() != static_cast<Eigen::Index>(trajectory.names.size())) {
    throw InputError(trajectory.source, std::string(what) + ": trajectory sizes disagree");
  }
  if (trajectory.n_samples() == 0) {
    throw InputError(trajectory.source, std::string(what) + ": trajectory has no samples");
  }
}

// the trajectory's metadata (source, names, units) with no samples
Trajectory empty_like(const Trajectory& trajectory) {
  Trajectory out;
  out.source = trajectory.source;
  out.names = trajectory.names;
  out.units = trajectory.units;
  return out;
}

// index k of the first time stamp greater than t (1 <= k <= n-1), for a trajectory with n >= 2 samples
Eigen::Index upper_index(const Eigen::VectorXd& time_s, double t_s) {
  const double* begin = time_s.data();
  const double* end = begin + time_s.size();
  const double* it = std::upper_bound(begin, end, t_s);
  Eigen::Index k = it - begin;
  return std::clamp<Eigen::Index>(k, 1, time_s.size() - 1);
}

}  // namespace

// column index of a signal, or -1 when absent
int Trajectory::find(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// column index of a signal; throws InputError naming the source when absent
int Trajectory::index(std::string_view name) const {
  const int i = find(name);
  if (i < 0) {
    throw InputError(source, "no signal named '" + std::string(name) + "'");
  }
  return i;
}

// checks sizes agree, time strictly increasing and every value finite
void Trajectory::validate() const {
  if (units.size() != names.size()) {
    throw InputError(source, "trajectory has " + std::to_string(names.size()) + " names but " +
                                 std::to_string(units.size()) + " units");
  }
  if (values.cols() != static_cast<Eigen::Index>(names.size())) {
    throw InputError(source, "trajectory has " + std::to_string(names.size()) + " names but " +
                                 std::to_string(values.cols()) + " value columns");
  }
  if (values.rows() != time_s.size()) {
    throw InputError(source, "trajectory has " + std::to_string(time_s.size()) + " time stamps but " +
                                 std::to_string(values.rows()) + " value rows");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty()) {
      throw InputError(source, "signal " + std::to_string(i + 1) + " has an empty name");
    }
  }
  for (Eigen::Index r = 0; r < time_s.size(); ++r) {
    if (!std::isfinite(time_s(r))) {
      throw InputError(source, "time stamp of sample " + std::to_string(r + 1) + " is not finite");
    }
    if (r > 0 && !(time_s(r) > time_s(r - 1))) {
      throw InputError(source, "time stamp of sample " + std::to_string(r + 1) + " is not greater than the previous");
    }
  }
  for (Eigen::Index c = 0; c < values.cols(); ++c) {
    for (Eigen::Index r = 0; r < values.rows(); ++r) {
      if (!std::isfinite(values(r, c))) {
        throw InputError(source, "value of '" + names[c] + "' at sample " + std::to_string(r + 1) +
                                     " is not finite");
      }
    }
  }
}

// a copy holding only the named signals, in that order
Trajectory select(const Trajectory& trajectory, const std::vector<std::string>& names) {
  Trajectory out;
  out.source = trajectory.source;
  out.time_s = trajectory.time_s;
  out.values.resize(trajectory.values.rows(), static_cast<Eigen::Index>(names.size()));
  out.names = names;
  out.units.reserve(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const int c = trajectory.index(names[i]);
    out.values.col(static_cast<Eigen::Index>(i)) = trajectory.values.col(c);
    out.units.push_back(c < static_cast<int>(trajectory.units.size()) ? trajectory.units[c] : std::string());
  }
  return out;
}

// rows [first, first + count) of a trajectory
Trajectory slice(const Trajectory& trajectory, int first, int count) {
  if (first < 0 || count < 0 || first > trajectory.n_samples() - count) {
    throw InputError(trajectory.source, "slice of " + std::to_string(count) + " samples from sample " +
                                            std::to_string(first) + " is outside the " +
                                            std::to_string(trajectory.n_samples()) + " samples");
  }
  Trajectory out = empty_like(trajectory);
  out.time_s = trajectory.time_s.segment(first, count);
  out.values = trajectory.values.middleRows(first, count);
  return out;
}

// value of one signal at time t (linear interpolation, clamped to the ends)
double interpolate(const Trajectory& trajectory, int column, double t_s) {
  require_samples(trajectory, "interpolate");
  if (column < 0 || column >= trajectory.values.cols()) {
    throw InputError(trajectory.source, "interpolate: column " + std::to_string(column) + " is outside the " +
                                            std::to_string(trajectory.values.cols()) + " signals");
  }
  if (std::isnan(t_s)) {
    throw InputError(trajectory.source, "interpolate: time is NaN");
  }
  const Eigen::VectorXd& time = trajectory.time_s;
  const Eigen::Index n = time.size();
  if (n == 1 || t_s <= time(0)) {
    return trajectory.values(0, column);
  }
  if (t_s >= time(n - 1)) {
    return trajectory.values(n - 1, column);
  }
  const Eigen::Index k = upper_index(time, t_s);
  const double t0 = time(k - 1);
  const double t1 = time(k);
  const double v0 = trajectory.values(k - 1, column);
  const double v1 = trajectory.values(k, column);
  const double a = (t_s - t0) / (t1 - t0);
  return v0 + a * (v1 - v0);
}

// linear interpolation of every signal at the given times (clamped to the ends)
Trajectory resample(const Trajectory& trajectory, const Eigen::VectorXd& time_s) {
  require_samples(trajectory, "resample");
  Trajectory out = empty_like(trajectory);
  out.time_s = time_s;
  out.values.resize(time_s.size(), trajectory.values.cols());
  for (Eigen::Index r = 0; r < time_s.size(); ++r) {
    if (!std::isfinite(time_s(r))) {
      throw InputError(trajectory.source, "resample: query time " + std::to_string(r + 1) + " is not finite");
    }
  }
  const Eigen::VectorXd& time = trajectory.time_s;
  const Eigen::Index n = time.size();
  for (Eigen::Index r = 0; r < time_s.size(); ++r) {
    const double t = time_s(r);
    if (n == 1 || t <= time(0)) {
      out.values.row(r) = trajectory.values.row(0);
    } else if (t >= time(n - 1)) {
      out.values.row(r) = trajectory.values.row(n - 1);
    } else {
      const Eigen::Index k = upper_index(time, t);
      const double a = (t - time(k - 1)) / (time(k) - time(k - 1));
      out.values.row(r) = trajectory.values.row(k - 1) + a * (trajectory.values.row(k) - trajectory.values.row(k - 1));
    }
  }
  return out;
}

// resample on a uniform grid from the first to the last time stamp at rate_hz
Trajectory resample_uniform(const Trajectory& trajectory, double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    throw InputError(trajectory.source, "resample_uniform: rate must be finite and > 0 Hz, got " + shortest(rate_hz));
  }
  require_samples(trajectory, "resample_uniform");
  const double t0 = trajectory.time_s(0);
  const double steps = trajectory.duration_s() * rate_hz;
  // a last grid point within rounding of the last time stamp counts as inside
  const double count = std::floor(steps + 1e-9 * std::max(1.0, steps)) + 1.0;
  // no file holds more (the readers refuse a longer span and a higher rate): the grid is sized by checked input
  constexpr double kMaxSamples = kMaxMotionDurationS * kMaxRateHz + 1.0;
  if (count > kMaxSamples) {
    throw InputError(trajectory.source, "resample_uniform: " + shortest(count) + " samples is too many (more than " +
                                            shortest(kMaxMotionDurationS) + " s at " + shortest(kMaxRateHz) + " Hz)");
  }
  const auto n = static_cast<Eigen::Index>(count);
  Eigen::VectorXd grid(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    grid(i) = t0 + static_cast<double>(i) / rate_hz;
  }
  return resample(trajectory, grid);
}

}  // namespace prescient::core
