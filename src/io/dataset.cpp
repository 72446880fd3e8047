// core/dataset.cpp: layout detection and loading of task folders, folders of tasks and index files.
#include "prescient/io/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::io {

using core::InputError;
using core::Motion;
using core::Trajectory;

namespace fs = std::filesystem;

namespace {

constexpr double kXsensDefaultRateHz = 60.0;
constexpr double kPaperDefaultRateHz = 100.0;
constexpr int kPaperPoseColumns = 7;
constexpr int kPaperJointColumns = 32;
constexpr int kPaperComColumns = 3;
constexpr const char* kIndexName = "index.csv";

// the recording files of one id in a folder
struct Recording {
  std::string id;
  fs::path path;
};

bool is_digits(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// natural order of recording ids: numeric ids by value (1, 2, ..., 10), then the others by name
bool id_less(const std::string& a, const std::string& b) {
  const bool a_numeric = is_digits(a);
  const bool b_numeric = is_digits(b);
  if (a_numeric != b_numeric) {
    return a_numeric;
  }
  if (a_numeric) {
    const std::string_view a_digits = std::string_view(a).substr(std::min(a.find_first_not_of('0'), a.size()));
    const std::string_view b_digits = std::string_view(b).substr(std::min(b.find_first_not_of('0'), b.size()));
    if (a_digits.size() != b_digits.size()) {
      return a_digits.size() < b_digits.size();
    }
    if (a_digits != b_digits) {
      return a_digits < b_digits;
    }
  }
  return a < b;
}

// the .csv files of a folder (not index.csv), sorted by name
std::vector<fs::path> csv_files(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& path = it->path();
    std::error_code type_ec;
    if (it->is_regular_file(type_ec) && path.extension() == ".csv" && path.filename() != kIndexName) {
      files.push_back(path);
    }
  }
  if (ec) {
    throw InputError(folder.string(), "cannot list the folder: " + ec.message());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// the id N of a file named <prefix>N.csv, N all digits
std::optional<std::string> numbered_id(const fs::path& path, std::string_view prefix) {
  const std::string stem = path.stem().string();
  if (path.extension() != ".csv" || stem.size() <= prefix.size() || stem.compare(0, prefix.size(), prefix) != 0) {
    return std::nullopt;
  }
  std::string id = stem.substr(prefix.size());
  if (!is_digits(id)) {
    return std::nullopt;
  }
  return id;
}

// the files <prefix>N.csv of a folder, sorted by N
std::vector<Recording> numbered_files(const std::vector<fs::path>& files, std::string_view prefix) {
  std::vector<Recording> recordings;
  for (const fs::path& path : files) {
    if (auto id = numbered_id(path, prefix)) {
      recordings.push_back({std::move(*id), path});
    }
  }
  std::sort(recordings.begin(), recordings.end(),
            [](const Recording& a, const Recording& b) { return id_less(a.id, b.id); });
  return recordings;
}

// the first line of a file without its line break (empty when unreadable or empty)
std::string first_line(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) {
    line.erase(0, 3);
  }
  if (!line.empty() && line.back() == '\r') {
    line.pop_back();
  }
  return line;
}

// the number of cells of a line: comma separated when it holds a comma, whitespace separated otherwise
int count_cells(std::string_view line) {
  if (line.find(',') != std::string_view::npos) {
    return static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1;
  }
  int count = 0;
  bool in_cell = false;
  for (const char c : line) {
    const bool blank = c == ' ' || c == '\t';
    if (!blank && !in_cell) {
      ++count;
    }
    in_cell = !blank;
  }
  return count;
}

bool starts_with_time(const std::string& line) { return line.rfind("time,", 0) == 0; }

// the folder's name, also for "." or a trailing slash
std::string folder_name(const fs::path& folder) {
  fs::path path = folder.lexically_normal();
  if (path.empty() || path.filename() == "." || path.filename() == "..") {
    path = fs::absolute(folder).lexically_normal();
  }
  if (path.filename().empty()) {
    path = path.parent_path();
  }
  return path.filename().string();
}

// the sampling rate to use for a headerless layout
double rate_for(const fs::path& folder, const LoadOptions& options, double default_hz) {
  if (options.rate_hz == 0.0) {
    return default_hz;
  }
  check_rate_hz(folder.string(), options.rate_hz);
  return options.rate_hz;
}

// throws InputError unless the folder exists and is a folder
void require_folder(const fs::path& folder) {
  std::error_code ec;
  const auto status = fs::status(folder, ec);
  if (!fs::exists(status)) {
    throw InputError(folder.string(), "folder not found");
  }
  if (!fs::is_directory(status)) {
    throw InputError(folder.string(), "not a folder");
  }
}

// the prediction signals of one Xsens pN.csv: the hand and waist positions
Trajectory xsens_recording(const fs::path& path, double rate_hz) {
  static const std::vector<std::string> segment_columns = {"RightHand_x", "RightHand_y", "RightHand_z",
                                                           "LeftHand_x",  "LeftHand_y",  "LeftHand_z",
                                                           "Pelvis_z"};
  static const std::vector<std::string> signal_names = {"right_hand_x", "right_hand_y", "right_hand_z",
                                                        "left_hand_x",  "left_hand_y",  "left_hand_z",
                                                        "waist_z"};
  Trajectory trajectory = select(read_xsens_segments(path, rate_hz), segment_columns);
  trajectory.names = signal_names;
  return trajectory;
}

// Xsens layout: the hand and waist positions of every pN.csv (N.csv joint angles are not used)
std::vector<Motion> load_xsens(const fs::path& folder, const std::string& task, double rate_hz) {
  const std::vector<Recording> recordings = numbered_files(csv_files(folder), "p");
  if (recordings.empty()) {
    throw InputError(folder.string(), "no pN.csv recordings (Xsens layout)");
  }
  std::vector<Motion> motions;
  for (const Recording& recording : recordings) {
    motions.push_back({task, recording.id, xsens_recording(recording.path, rate_hz)});
  }
  return motions;
}

// the N.csv or cN.csv file that goes with a pN.csv, which must exist
fs::path companion(const fs::path& folder, const Recording& pose, const std::string& name) {
  const fs::path path = folder / name;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(path.string(), "missing: recording " + pose.id + " of the paper layout needs p" + pose.id +
                                        ".csv, " + pose.id + ".csv and c" + pose.id + ".csv");
  }
  return path;
}

// one recording of the paper layout: pN.csv (waist z, hands), cN.csv (centre of mass), N.csv (32 joints [rad])
Trajectory paper_recording(const fs::path& folder, const Recording& pose, double rate_hz) {
  std::vector<std::string> names = {"waist_z",     "right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x",
                                    "left_hand_y", "left_hand_z",  "com_x",        "com_y",        "com_z"};
  std::vector<std::string> units(names.size(), "m");
  for (const std::string& joint : paper_joint_names()) {
    names.push_back(joint);
    units.emplace_back("rad");
  }
  const fs::path joints_path = companion(folder, pose, pose.id + ".csv");
  const fs::path com_path = companion(folder, pose, "c" + pose.id + ".csv");
  const NumericTable pose_table = read_numeric_table(pose.path, false, kPaperPoseColumns, Delimiter::kAuto);
  const NumericTable joint_table = read_numeric_table(joints_path, false, kPaperJointColumns, Delimiter::kAuto);
  const NumericTable com_table = read_numeric_table(com_path, false, kPaperComColumns, Delimiter::kAuto);
  const Eigen::Index n = pose_table.values.rows();
  if (joint_table.values.rows() != n || com_table.values.rows() != n) {
    throw InputError(pose.path.string(),
                     "the files of recording " + pose.id + " have different row counts: " +
                         pose.path.filename().string() + " " + std::to_string(n) + ", " +
                         joints_path.filename().string() + " " + std::to_string(joint_table.values.rows()) + ", " +
                         com_path.filename().string() + " " + std::to_string(com_table.values.rows()));
  }
  Trajectory trajectory;
  trajectory.source = pose.path.string();
  trajectory.names = std::move(names);
  trajectory.units = std::move(units);
  trajectory.time_s = uniform_time_stamps(pose.path.string(), n, rate_hz);
  trajectory.values.resize(n, static_cast<Eigen::Index>(trajectory.names.size()));
  trajectory.values << pose_table.values, com_table.values, joint_table.values;
  return trajectory;
}

// paper layout: every recording of a folder
std::vector<Motion> load_paper(const fs::path& folder, const std::string& task, double rate_hz) {
  const std::vector<fs::path> files = csv_files(folder);
  const std::vector<Recording> poses = numbered_files(files, "p");
  if (poses.empty()) {
    throw InputError(folder.string(), "no pN.csv recordings (paper layout)");
  }
  // a joint or centre-of-mass file without its pose file is an incomplete recording
  for (const char* prefix : {"", "c"}) {
    for (const Recording& other : numbered_files(files, prefix)) {
      const bool has_pose = std::any_of(poses.begin(), poses.end(), [&](const Recording& p) { return p.id == other.id; });
      if (!has_pose) {
        throw InputError((folder / ("p" + other.id + ".csv")).string(),
                         "missing: " + other.path.filename().string() + " has no matching pose file");
      }
    }
  }
  std::vector<Motion> motions;
  for (const Recording& pose : poses) {
    motions.push_back({task, pose.id, paper_recording(folder, pose, rate_hz)});
  }
  return motions;
}

// csv layout: every .csv file of the folder, all with the same columns
std::vector<Motion> load_plain(const fs::path& folder, const std::string& task) {
  std::vector<Recording> recordings;
  for (const fs::path& path : csv_files(folder)) {
    recordings.push_back({path.stem().string(), path});
  }
  if (recordings.empty()) {
    throw InputError(folder.string(), "no .csv recordings");
  }
  std::sort(recordings.begin(), recordings.end(),
            [](const Recording& a, const Recording& b) { return id_less(a.id, b.id); });
  std::vector<Motion> motions;
  for (const Recording& recording : recordings) {
    Trajectory trajectory = read_csv(recording.path);
    if (!motions.empty()) {
      const std::vector<std::string>& expected = motions.front().trajectory.names;
      const std::size_t common = std::min(expected.size(), trajectory.names.size());
      std::size_t c = 0;
      while (c < common && expected[c] == trajectory.names[c]) {
        ++c;
      }
      if (c < common || expected.size() != trajectory.names.size()) {
        throw InputError(recording.path.string(), 1, static_cast<int>(c) + 2,
                         "columns differ from those of " + motions.front().trajectory.source);
      }
    }
    motions.push_back({task, recording.id, std::move(trajectory)});
  }
  return motions;
}

// the task folders listed by an index file "task,path" (optional header row "task,path")
std::vector<Motion> load_index(const fs::path& index, const LoadOptions& options) {
  const std::string file = index.string();
  const std::vector<TextRow> rows = read_text_rows(index);
  std::vector<Motion> motions;
  bool any = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const TextRow& row = rows[i];
    const int n_cells = static_cast<int>(row.cells.size());
    if (i == 0 && n_cells == 2 && row.cells[0] == "task" && row.cells[1] == "path") {
      continue;
    }
    if (n_cells != 2) {
      throw InputError(file, row.line, n_cells < 2 ? n_cells + 1 : 3,
                       "expected 2 columns (task,path), found " + std::to_string(n_cells));
    }
    for (int c = 0; c < 2; ++c) {
      if (row.cells[c].empty()) {
        throw InputError(file, row.line, c + 1, c == 0 ? "empty task name" : "empty path");
      }
    }
    fs::path folder = row.cells[1];
    if (folder.is_relative()) {
      folder = index.parent_path() / folder;
    }
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) {
      throw InputError(file, row.line, 2, "task folder not found: " + folder.string());
    }
    LoadOptions task_options = options;
    if (task_options.task.empty()) {
      task_options.task = row.cells[0];
    }
    std::vector<Motion> task_motions = load_task_folder(folder, task_options);
    std::move(task_motions.begin(), task_motions.end(), std::back_inserter(motions));
    any = true;
  }
  if (!any) {
    throw InputError(file, 2, 1, "the index lists no task folder");
  }
  return motions;
}

}  // namespace

// the 32 iCub joints of the paper's N.csv files, in the iCub model's joint order
const std::vector<std::string>& paper_joint_names() {
  static const std::vector<std::string> names = {
      "torso_pitch",      "torso_roll",      "torso_yaw",       "neck_pitch",     "neck_roll",
      "neck_yaw",         "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow",
      "l_wrist_prosup",   "l_wrist_pitch",   "l_wrist_yaw",     "r_shoulder_pitch", "r_shoulder_roll",
      "r_shoulder_yaw",   "r_elbow",         "r_wrist_prosup",  "r_wrist_pitch",  "r_wrist_yaw",
      "l_hip_pitch",      "l_hip_roll",      "l_hip_yaw",       "l_knee",         "l_ankle_pitch",
      "l_ankle_roll",     "r_hip_pitch",     "r_hip_roll",      "r_hip_yaw",      "r_knee",
      "r_ankle_pitch",    "r_ankle_roll"};
  return names;
}

// the layout of a folder, judged from the first line of its files
DatasetFormat detect_format(const fs::path& folder) {
  require_folder(folder);
  const std::vector<fs::path> files = csv_files(folder);
  if (files.empty()) {
    throw InputError(folder.string(), "no .csv files: not a task folder");
  }
  const std::vector<Recording> poses = numbered_files(files, "p");
  bool any_xsens = false;
  const Recording* paper = nullptr;
  for (const Recording& pose : poses) {
    const std::string line = first_line(pose.path);
    if (starts_with_time(line)) {
      return DatasetFormat::kCsv;
    }
    const int n_cells = count_cells(line);
    any_xsens = any_xsens || n_cells == kXsensSegmentColumns;
    if (n_cells == kPaperPoseColumns && paper == nullptr) {
      paper = &pose;
    }
  }
  if (any_xsens) {
    return DatasetFormat::kXsens;
  }
  if (paper != nullptr) {
    const fs::path joints_path = companion(folder, *paper, paper->id + ".csv");
    const fs::path com_path = companion(folder, *paper, "c" + paper->id + ".csv");
    const int joint_cells = count_cells(first_line(joints_path));
    if (joint_cells != kPaperJointColumns) {
      throw InputError(joints_path.string(), 1, std::min(joint_cells, kPaperJointColumns) + 1,
                       "p" + paper->id + ".csv has the 7 columns of the paper layout but this file has " +
                           std::to_string(joint_cells) + " columns, not 32 joints");
    }
    const int com_cells = count_cells(first_line(com_path));
    if (com_cells != kPaperComColumns) {
      throw InputError(com_path.string(), 1, std::min(com_cells, kPaperComColumns) + 1,
                       "p" + paper->id + ".csv has the 7 columns of the paper layout but this file has " +
                           std::to_string(com_cells) + " columns, not 3");
    }
    return DatasetFormat::kPaper;
  }
  for (const fs::path& path : files) {
    if (starts_with_time(first_line(path))) {
      return DatasetFormat::kCsv;
    }
  }
  if (!poses.empty()) {
    throw InputError(poses.front().path.string(), 1, 0,
                     "has " + std::to_string(count_cells(first_line(poses.front().path))) +
                         " columns: neither Xsens segments (161) nor the paper layout (7)");
  }
  throw InputError(folder.string(),
                   "no known layout: no pN.csv (Xsens, paper) and no .csv file starting with \"time,\"");
}

// loads every motion of one task folder, sorted by recording id
std::vector<Motion> load_task_folder(const fs::path& folder, const LoadOptions& options) {
  require_folder(folder);
  const DatasetFormat format = options.format == DatasetFormat::kAuto ? detect_format(folder) : options.format;
  const std::string task = options.task.empty() ? folder_name(folder) : options.task;
  switch (format) {
    case DatasetFormat::kXsens:
      return load_xsens(folder, task, rate_for(folder, options, kXsensDefaultRateHz));
    case DatasetFormat::kPaper:
      return load_paper(folder, task, rate_for(folder, options, kPaperDefaultRateHz));
    case DatasetFormat::kCsv:
      return load_plain(folder, task);
    case DatasetFormat::kAuto:
      break;
  }
  throw InputError(folder.string(), "unknown dataset format");
}

// one recording file, its siblings unread (but a paper pN.csv's N.csv and cN.csv)
Trajectory load_recording(const fs::path& path, const LoadOptions& options) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(path.string(), "no such file");
  }
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const std::string line = first_line(path);
  DatasetFormat format = options.format;
  if (format == DatasetFormat::kAuto) {
    const int n_cells = count_cells(line);
    format = starts_with_time(line)                ? DatasetFormat::kCsv
             : n_cells == kXsensSegmentColumns ? DatasetFormat::kXsens
             : n_cells == kPaperPoseColumns    ? DatasetFormat::kPaper
                                               : DatasetFormat::kAuto;
    if (format == DatasetFormat::kAuto) {
      throw InputError(path.string(), 1, 0,
                       "not a recording of a known layout: " + std::to_string(n_cells) +
                           " columns, neither a 'time,...' CSV, Xsens segments (161) nor a paper pN.csv (7)");
    }
  }
  switch (format) {
    case DatasetFormat::kCsv:
      return read_csv(path);
    case DatasetFormat::kXsens:
      return xsens_recording(path, rate_for(folder, options, kXsensDefaultRateHz));
    case DatasetFormat::kPaper: {
      const std::optional<std::string> id = numbered_id(path, "p");
      if (!id) {
        throw InputError(path.string(), "a recording of the paper layout is named pN.csv");
      }
      return paper_recording(folder, Recording{*id, path}, rate_for(folder, options, kPaperDefaultRateHz));
    }
    case DatasetFormat::kAuto:
      break;
  }
  throw InputError(path.string(), "unknown dataset format");
}

// loads a task folder, a folder of task folders or an index file; motions sorted by task name
std::vector<Motion> load_dataset(const fs::path& path, const LoadOptions& options) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!fs::exists(status)) {
    throw InputError(path.string(), "dataset not found");
  }
  std::vector<Motion> motions;
  if (fs::is_regular_file(status)) {
    motions = load_index(path, options);
  } else if (!fs::is_directory(status)) {
    throw InputError(path.string(), "neither a folder nor an index file");
  } else if (fs::is_regular_file(path / kIndexName, ec)) {
    motions = load_index(path / kIndexName, options);
  } else if (!csv_files(path).empty()) {
    motions = load_task_folder(path, options);
  } else {
    std::vector<fs::path> folders;
    for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
      std::error_code type_ec;
      const std::string name = it->path().filename().string();
      if (it->is_directory(type_ec) && !name.empty() && name.front() != '.') {
        folders.push_back(it->path());
      }
    }
    if (ec) {
      throw InputError(path.string(), "cannot list the folder: " + ec.message());
    }
    std::sort(folders.begin(), folders.end());
    for (const fs::path& folder : folders) {
      if (csv_files(folder).empty()) {
        continue;  // not a task folder (e.g. plots)
      }
      std::vector<Motion> task_motions = load_task_folder(folder, options);
      std::move(task_motions.begin(), task_motions.end(), std::back_inserter(motions));
    }
    if (motions.empty()) {
      throw InputError(path.string(), "no .csv recordings and no task folder holding .csv recordings");
    }
  }
  std::stable_sort(motions.begin(), motions.end(), [](const Motion& a, const Motion& b) { return a.task < b.task; });
  return motions;
}

}  // namespace prescient::io
