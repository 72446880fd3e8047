// eval/plot_dataset.cpp: the Fig. S1/S2 dataset figure — demonstrations, ProMP mean and band per signal and task.
#include "prescient/eval/plot_dataset.hpp"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "prescient/core/error.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/promp/promp.hpp"

namespace prescient::eval {

namespace {

// one row of panels per four signals; demonstrations thin, the ProMP mean thick, +- sigma as a band
constexpr const char* kDatasetScript = R"PY(
import json, math, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
d = json.load(open(sys.argv[1]))
panels = d["panels"]
ncols = min(4, len(panels))
nrows = int(math.ceil(len(panels) / float(ncols)))
fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 2.9 * nrows), squeeze=False)
x = np.array(d["phase"]) * 100.0
colors = plt.get_cmap("tab10")
for i, p in enumerate(panels):
    ax = axes[i // ncols][i % ncols]
    for k, t in enumerate(p["tasks"]):
        c = colors(k % 10)
        for demo in t["demos"]:
            ax.plot(x, demo, color=c, lw=0.6, alpha=0.55)
        m = np.array(t["mean"]); s = np.array(t["std"])
        ax.fill_between(x, m - s, m + s, color=c, alpha=0.22, lw=0)
        ax.plot(x, m, color=c, lw=2.0, label=t["name"])
    ax.set_title(p["signal"], fontsize=9)
    ax.set_ylabel(p["unit"], fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_xlim(0, 100)
    ax.grid(alpha=0.3)
for j in range(len(panels), nrows * ncols):
    axes[j // ncols][j % ncols].axis("off")
for ax in axes[-1]:
    ax.set_xlabel("motion [% of its duration]", fontsize=8)
if len(panels[0]["tasks"]) > 1:
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(5, len(labels)), fontsize=8, frameon=False)
fig.suptitle(d["title"], fontsize=10)
fig.tight_layout(rect=(0, 0.05 if len(panels[0]["tasks"]) > 1 else 0, 1, 0.97))
fig.savefig(sys.argv[2], dpi=100)
)PY";

// a signal's column in the motion, or an InputError naming the recording
int column_of(const core::Motion& m, const std::string& signal) {
  const int c = m.trajectory.find(signal);
  if (c < 0) throw core::InputError(m.trajectory.source, "has no signal '" + signal + "' to plot");
  return c;
}

}  // namespace

std::vector<std::string> default_plot_signals(const core::Trajectory& example) {
  static const std::vector<std::string> paper = {
      "com_x",       "com_y",       "waist_z",    "right_hand_x", "right_hand_y",   "right_hand_z",
      "left_hand_x", "left_hand_y", "left_hand_z", "neck_pitch",  "neck_yaw",       "torso_pitch",
      "torso_roll",  "torso_yaw",   "r_shoulder_yaw", "r_elbow",  "r_wrist_prosup"};
  std::vector<std::string> present;
  for (const std::string& s : paper)
    if (example.find(s) >= 0) present.push_back(s);
  if (present.size() >= 2) return present;
  present.clear();
  for (int c = 0; c < std::min(example.n_signals(), 16); ++c) present.push_back(example.names[static_cast<std::size_t>(c)]);
  return present;
}

std::string dataset_plot_json(const std::vector<core::Motion>& motions, const DatasetPlotOptions& options) {
  if (motions.empty()) throw core::InputError("", "no motions to plot");
  const std::vector<std::string> signals =
      options.signals.empty() ? default_plot_signals(motions.front().trajectory) : options.signals;
  // the tasks, in the dataset's order
  std::vector<std::string> tasks = options.tasks;
  if (tasks.empty()) {
    for (const core::Motion& m : motions)
      if (std::find(tasks.begin(), tasks.end(), m.task) == tasks.end()) tasks.push_back(m.task);
  }
  std::map<std::string, std::vector<const core::Motion*>> by_task;
  for (const core::Motion& m : motions) by_task[m.task].push_back(&m);
  for (const std::string& t : tasks)
    if (by_task.find(t) == by_task.end()) throw core::InputError(t, "no such task in the dataset");

  const int points = std::max(options.points, 2);
  const Eigen::VectorXd phase = Eigen::VectorXd::LinSpaced(points, 0.0, 1.0);
  nlohmann::json panels = nlohmann::json::array();
  for (const std::string& signal : signals) {
    nlohmann::json panel;
    panel["signal"] = signal;
    const core::Motion& first = *by_task[tasks.front()].front();
    const std::string unit = first.trajectory.units[static_cast<std::size_t>(column_of(first, signal))];
    const double scale = unit == "m" ? 100.0 : 1.0;
    panel["unit"] = unit == "m" ? "cm" : unit;
    nlohmann::json task_list = nlohmann::json::array();
    for (const std::string& task : tasks) {
      std::vector<const core::Motion*> demos = by_task[task];
      // one-signal copies of the demonstrations, to learn this signal's ProMP
      std::vector<core::Motion> single;
      nlohmann::json demo_curves = nlohmann::json::array();
      for (const core::Motion* m : demos) {
        const core::Trajectory& t = m->trajectory;
        const int c = column_of(*m, signal);
        single.push_back({m->task, m->id, core::select(t, {signal})});
        std::vector<double> curve;
        for (int j = 0; j < points; ++j) curve.push_back(scale * core::interpolate(t, c, t.time_s(0) + phase(j) * t.duration_s()));
        demo_curves.push_back(curve);
      }
      std::vector<const core::Motion*> pointers;
      for (const core::Motion& m : single) pointers.push_back(&m);
      const promp::TaskModel model = promp::train_task(task, pointers, options.train);
      std::vector<double> mean, std;
      for (int j = 0; j < points; ++j) {
        mean.push_back(scale * promp::mean_at(model.promps.front(), phase(j)));
        std.push_back(scale * promp::std_at(model.promps.front(), phase(j)));
      }
      task_list.push_back({{"name", task + " (" + std::to_string(demos.size()) + ")"},
                           {"demos", demo_curves},
                           {"mean", mean},
                           {"std", std}});
    }
    panel["tasks"] = task_list;
    panels.push_back(panel);
  }
  std::string title = options.title;
  if (title.empty()) {
    std::size_t n = 0;
    for (const std::string& t : tasks) n += by_task[t].size();
    title = (tasks.size() == 1 ? "task " + tasks.front() : std::to_string(tasks.size()) + " tasks") + ": " +
            std::to_string(n) + " demonstrations (thin) and the learned ProMP, mean +- 1 std";
  }
  nlohmann::json data = {{"title", title}, {"phase", std::vector<double>(phase.data(), phase.data() + phase.size())},
                         {"panels", panels}};
  return data.dump();
}

void plot_dataset(const std::vector<core::Motion>& motions, const DatasetPlotOptions& options,
                  const std::filesystem::path& out) {
  run_plot_script(kDatasetScript, dataset_plot_json(motions, options), out);
}

}  // namespace prescient::eval
