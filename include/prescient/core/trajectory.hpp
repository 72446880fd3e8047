// core/trajectory.hpp: a sampled multi-signal trajectory (time stamps, values, column names and units).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace prescient::core {

// the longest motion a file may hold, first to last time stamp [s]. A teleoperated motion (the paper's are 2-10 s)
// or a whole session of them lasts minutes; an hour is far above any of them and keeps every buffer sized by a
// motion's duration small: at the highest rate below, 3.6e7 samples, and a reference resampled at a robot's 100 Hz
// 3.6e5 samples. A longer span is a wrong time stamp (1e300, a gap of 1e5 s) or a wrong unit (ms read as s).
inline constexpr double kMaxMotionDurationS = 3600.0;
// the sampling rates a recording or an option may declare [Hz]: 1 Hz to 10 kHz (motion capture 60-240 Hz, a
// robot's control loop 100-1000 Hz); at 1e-300 Hz three samples span 1e300 s
inline constexpr double kMinRateHz = 1.0;
inline constexpr double kMaxRateHz = 10000.0;

// a trajectory: row i holds the sample taken at time_s(i) of every named signal
struct Trajectory {
  std::string source;              // where it came from (a file path), for error messages and reports
  Eigen::VectorXd time_s;          // (n_samples) strictly increasing, seconds
  Eigen::MatrixXd values;          // (n_samples x n_signals)
  std::vector<std::string> names;  // (n_signals) e.g. "right_hand_x"
  std::vector<std::string> units;  // (n_signals) e.g. "m", "rad", "deg", "1"

  int n_samples() const { return static_cast<int>(time_s.size()); }
  int n_signals() const { return static_cast<int>(names.size()); }
  double duration_s() const { return n_samples() > 0 ? time_s(n_samples() - 1) - time_s(0) : 0.0; }

  // column index of a signal, or -1 when absent
  int find(std::string_view name) const;
  // column index of a signal; throws InputError naming the source when absent
  int index(std::string_view name) const;

  // checks sizes agree, time strictly increasing and every value finite; throws InputError otherwise (not the
  // span: a recording written by a long session may be longer than a motion; the readers check it)
  void validate() const;
};

// one recorded or generated motion of a task: a labelled trajectory (io::load_dataset reads them from folders)
struct Motion {
  std::string task;       // task label (the folder name unless an index says otherwise)
  std::string id;         // recording id within its task, e.g. "3" for p3.csv
  Trajectory trajectory;  // the prediction signals (io::load_dataset says which for each layout)
};

// a copy holding only the named signals, in that order; throws InputError when one is absent
Trajectory select(const Trajectory& trajectory, const std::vector<std::string>& names);

// rows [first, first + count) of a trajectory
Trajectory slice(const Trajectory& trajectory, int first, int count);

// linear interpolation of every signal at the given times (clamped to the ends)
Trajectory resample(const Trajectory& trajectory, const Eigen::VectorXd& time_s);

// resample on a uniform grid from the first to the last time stamp at rate_hz
Trajectory resample_uniform(const Trajectory& trajectory, double rate_hz);

// value of one signal at time t (linear interpolation, clamped to the ends)
double interpolate(const Trajectory& trajectory, int column, double t_s);

}  // namespace prescient::core
