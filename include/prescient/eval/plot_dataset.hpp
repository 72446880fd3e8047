// eval/plot_dataset.hpp: a dataset drawn like Fig. S1/S2 — demonstrations over normalised time as thin lines and
// the learned ProMP's mean +- one standard deviation as a band, one panel per signal, one colour per task.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::eval {

// what a dataset figure shows
struct DatasetPlotOptions {
  std::vector<std::string> signals;  // panels; empty: default_plot_signals of the first motion
  std::vector<std::string> tasks;    // tasks drawn; empty: every task
  promp::TrainOptions train;         // how the ProMPs of the bands are learned (S15, S16)
  std::string title;                 // empty: the tasks and the number of demonstrations
  int points = 101;                  // samples of normalised time per curve
};

// the signals of Table S1 / Fig. S1 present in a trajectory (CoM, waist, hands, neck, torso, right arm), or, when
// fewer than two of them are, its first 16 signals
std::vector<std::string> default_plot_signals(const core::Trajectory& example);

// the figure's data: {"title", "phase": [...], "panels": [{"signal", "unit", "tasks": [{"name", "demos": [[...]],
// "mean": [...], "std": [...]}]}]}, lengths in cm and angles in rad; throws core::InputError when a signal or
// task is missing
std::string dataset_plot_json(const std::vector<core::Motion>& motions, const DatasetPlotOptions& options);

// draws the figure (PNG or SVG by the extension) with Debian's matplotlib through run_plot_script
void plot_dataset(const std::vector<core::Motion>& motions, const DatasetPlotOptions& options,
                  const std::filesystem::path& out);

}  // namespace prescient::eval
