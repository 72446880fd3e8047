// apps/prescient/cmd_retarget.cpp: `prescient retarget` — Xsens recordings to the robot's reference trajectories.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/retarget/retarget.hpp"

namespace prescient::cli {
namespace {

namespace fs = std::filesystem;

// the pN.csv files of a folder with the Xsens segment layout, sorted by N
std::vector<std::pair<std::string, fs::path>> xsens_recordings(const fs::path& folder) {
  std::vector<std::pair<std::string, fs::path>> out;
  if (io::detect_format(folder) != io::DatasetFormat::kXsens) {
    throw core::InputError(folder.string(), "not a folder of Xsens segment exports (pN.csv with 161 columns)");
  }
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() == ".csv" && stem.size() > 1 && stem[0] == 'p' &&
        std::all_of(stem.begin() + 1, stem.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      out.emplace_back(stem.substr(1), entry.path());
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) {
    return x.first.size() != y.first.size() ? x.first.size() < y.first.size() : x.first < y.first;
  });
  return out;
}

bool holds_csv(const fs::path& folder) {
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() == ".csv") return true;
  return false;
}

}  // namespace

void register_retarget(CLI::App& app) {
  struct Args {
    std::string input, out;
    double rate_hz = 60.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "retarget",
      "retarget Xsens recordings to the robot's reference trajectories (paper Supplementary I-C): CoM ground\n"
      "projection (normalised offset between the feet), waist height, hands (0.4 x the displacement from the start,\n"
      "added to the home hands) and the postures of S2 (torso, neck, shoulder yaw, elbow, forearm), in the robot\n"
      "frame, clamped to the joint limits. RECORDING (a pN.csv) gives one CSV; a task folder of pN.csv gives\n"
      "OUT/N.csv, a folder of task folders gives OUT/<task>/N.csv (plain 'time,<name>[unit]' CSV files).");
  cmd->add_option("input", a->input, "a pN.csv Xsens segment export, a task folder of them, or a folder of task folders")
      ->required();
  cmd->add_option("-o,--out", a->out, "output CSV file (for a recording) or folder")->required();
  cmd->add_option("--rate-hz", a->rate_hz, "sampling rate of the recordings")
      ->check(rate_hz(false))
      ->capture_default_str();
  cmd->callback([a] {
    const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
    auto one = [&](const fs::path& in, const fs::path& out) {
      const core::Trajectory reference = retarget::retarget_recording(model, in, a->rate_hz);
      io::write_csv(out, reference);
      std::fprintf(stderr, "%s -> %s (%d samples, %.2f s)\n", in.string().c_str(), out.string().c_str(),
                   reference.n_samples(), reference.duration_s());
    };
    const fs::path input = a->input;
    std::error_code ec;
    if (fs::is_regular_file(input, ec)) {
      one(input, a->out);
      return;
    }
    if (!fs::is_directory(input, ec)) {
      throw core::InputError(a->input, "not found");
    }
    if (holds_csv(input)) {
      for (const auto& [id, path] : xsens_recordings(input)) one(path, fs::path(a->out) / (id + ".csv"));
      return;
    }
    int tasks = 0;
    std::vector<fs::path> folders;
    for (const auto& entry : fs::directory_iterator(input))
      if (entry.is_directory() && entry.path().filename().string().front() != '.' && holds_csv(entry.path()))
        folders.push_back(entry.path());
    std::sort(folders.begin(), folders.end());
    for (const fs::path& folder : folders) {
      for (const auto& [id, path] : xsens_recordings(folder)) one(path, fs::path(a->out) / folder.filename() / (id + ".csv"));
      ++tasks;
    }
    if (tasks == 0) throw core::InputError(a->input, "no pN.csv recordings and no task folder holding them");
  });
}

}  // namespace prescient::cli
