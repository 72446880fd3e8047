// apps/prescient/cmd_plot.cpp: `prescient plot` — a dataset drawn like Fig. S1/S2 (demonstrations and ProMP bands).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/eval/plot_dataset.hpp"

namespace prescient::cli {

void register_plot(CLI::App& app) {
  struct Args {
    std::string dataset;
    std::string out = "dataset.png";
    DatasetArgs format;
    eval::DatasetPlotOptions plot;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "plot",
      "draw a dataset like Fig. S1/S2: each demonstration over normalised time as a thin line, the ProMP learned\n"
      "from them (S15, S16) as its mean and a +-1 std band, one panel per signal, one colour per task.");
  cmd->add_option("dataset", a->dataset, "a task folder, a folder of task folders or an index.csv")->required();
  cmd->add_option("-o,--out", a->out, "figure file (.png or .svg)")->capture_default_str();
  cmd->add_option("--signals", a->plot.signals,
                  "signals to draw (default: CoM, waist, hands, neck, torso and right-arm signals present)")
      ->delimiter(',');
  cmd->add_option("--task", a->plot.tasks, "tasks to draw (default: all)")->delimiter(',');
  cmd->add_option("--title", a->plot.title, "figure title");
  add_dataset_options(*cmd, a->format);
  add_train_options(*cmd, a->plot.train);
  cmd->callback([a] {
    const std::vector<core::Motion> motions = load_all({a->dataset}, a->format);
    eval::plot_dataset(motions, a->plot, a->out);
    std::fprintf(stderr, "wrote %s (%zu motions)\n", a->out.c_str(), motions.size());
  });
}

}  // namespace prescient::cli
