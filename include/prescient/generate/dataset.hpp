// generate/dataset.hpp: the generated datasets of Table I (Multiple Tasks, Obstacles, Goals) — their scenes, splits
// and seeds — sampled with Xsens-level noise, retargeted, and written in the Xsens and the paper's robot layouts.
//
// Scene (operator frame, a 1.75 m operator, wrist positions [m]): a table in front (top at 0.75 m), the bottle's
// grasp at (0.42, -0.20, 0.90) on the table and at (0.40, -0.28, 1.12) on top of a box; the Multiple Tasks
// obstacle makes the hand pass over (0.28, -0.21, 1.13) (bottle on the table) or beside (0.27, -0.42, 1.10) (on the
// box); Obstacles and Goals use the bottle on the table with other via-points and positions (dataset.cpp). Boxes are
// 0.3 m wide, held by their sides; their centres (and headings): pick-up from a low stool in front (0.42, 0, 0.40),
// a chair on the right (0.40, -0.30, 0.62; -0.6 rad), the table on the left (0.48, 0.25, 0.88; 0.45 rad); placing
// on the floor in front (0.38, 0, 0.30), on the table on the left (0.45, 0.30, 0.88; 0.5 rad), in a container on the
// right (0.38, -0.40, 0.65; -0.5 rad), in the hands of a person standing in front (0.55, 0, 1.20). The tasks differ
// by where their targets are, as in the paper's lab. Every recording gets its own Xsens global frame: heading
// uniform in [-pi, pi), origin uniform in [-1.5, 1.5] m (x, y).
//
// Seeds: each demonstration draws from Random(derive_seed(seed, "<dataset>/<split>/<task>/<id>")), so that it does
// not change when others are added; its noise and its global frame use the sub-streams "/noise" and "/frame".
//
// Sampling: the plan is sampled at 300 Hz; the human files keep every (300 / human_rate_hz)-th sample (60 Hz: every
// 5th), the robot files are the retargeting of every 3rd (100 Hz), so both show the same noisy motion. Noise per
// segment and axis: smooth random processes (white noise through two cascaded first-order filters of time
// constant 0.1 s) of std 2 mm on positions and 0.4 deg on orientations (a small rotation): the few millimetres of
// drift of an inertial suit's filtered output, without sample-to-sample jitter.
//
// Files (no header, comma-separated, "\n" line ends, fixed decimals):
//   <out>/<dataset>/<split>/human/<task>/pN.csv   23 segments x (x, y, z [m] %.5f, quaternion w, x, y, z times 180/pi
//                                                 %.4f) - the shipped export's quirk, so io::read_xsens_segments
//                                                 reads it back
//   <out>/<dataset>/<split>/human/<task>/N.csv    22 joints x 3 angles [deg] %.3f (retarget::joint_angles_rad)
//   <out>/<dataset>/<split>/robot/<task>/pN.csv   waist z, right hand x y z, left hand x y z [m] %.4f, 100 Hz,
//                                                 retargeted from the session's calibration pose (MotionPlan)
//   <out>/<dataset>/<split>/robot/<task>/N.csv    32 iCub joints [rad] %.3f in io::paper_joint_names() order: the
//                                                 retargeted 11 joints, the others at their home angles
//   <out>/<dataset>/<split>/robot/<task>/cN.csv   CoM x, y, z [m] %.4f
// A value that rounds to zero is written "0".
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"
#include "prescient/generate/motion.hpp"
#include "prescient/retarget/retarget.hpp"

namespace prescient::generate {

// one split of a dataset: its demonstrations; the id of a trial is its 1-based rank among the trials of its task
struct DatasetSplit {
  std::string name;  // "train" or "test"
  std::vector<TrialSpec> trials;
};

// a dataset of Table I
struct DatasetSpec {
  std::string name;
  std::vector<DatasetSplit> splits;
};

// "multiple_tasks", "obstacles", "goals"
const std::vector<std::string>& dataset_names();
// the spec of a dataset by name; throws core::InputError for an unknown name
DatasetSpec dataset_spec(const std::string& name);

// which layouts are produced
enum class Layout { kHuman, kRobot, kBoth };

// how datasets are generated
struct GenerateOptions {
  std::uint64_t seed = 2023;
  double human_rate_hz = 60.0;     // must divide 300
  Layout layout = Layout::kBoth;
  double stature_m = 1.75;
  Variability variability;
  double noise_position_m = 0.002;
  double noise_orientation_rad = 0.007;  // 0.4 deg
  double noise_time_constant_s = 0.1;
  double frame_offset_m = 1.5;     // half-range of the random Xsens origin
};

// the internal sampling rate [Hz] and the paper layout's robot rate
inline constexpr double kInternalRateHz = 300.0;
inline constexpr double kRobotRateHz = 100.0;

// one generated demonstration
struct GeneratedMotion {
  std::string dataset, split, task;
  int id = 0;
  double alpha = 1.0;             // its speed factor
  core::Trajectory segments;      // human, human_rate_hz: the columns of io::read_xsens_segments (empty in kRobot)
  core::Trajectory joints;        // human, human_rate_hz: the columns of io::read_xsens_joints [deg] (empty in kRobot)
  core::Trajectory robot;         // 100 Hz: the columns io::load_dataset gives for the paper layout (empty in kHuman)
};

// generates one demonstration of a split (id = rank within its task) with its own seed
GeneratedMotion generate_motion(const std::string& dataset, const std::string& split, const TrialSpec& trial, int id,
                                const GenerateOptions& options, const retarget::RetargetModel& model);

// generates every demonstration of a dataset (splits in order, trials in order) and hands each to `sink`
void generate_dataset(const std::string& dataset, const GenerateOptions& options,
                      const retarget::RetargetModel& model, const std::function<void(const GeneratedMotion&)>& sink);

// the files of a motion, as in the file comment: (path relative to <out>, contents) pairs
std::vector<std::pair<std::filesystem::path, std::string>> motion_files(const GeneratedMotion& motion, Layout layout);

// writes the files of a motion under `out` (atomically, creating folders)
void write_motion(const std::filesystem::path& out, const GeneratedMotion& motion, Layout layout);

}  // namespace prescient::generate
