// generate/plot_dataset_test.cpp: the Fig. S1/S2 dataset figure drawn from generated data (eval/plot_dataset.cpp).
#include "prescient/eval/plot_dataset.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>

#include "generate/generate_test_util.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"

namespace prescient::eval {
namespace {

std::vector<core::Motion> two_tasks() {
  const auto dir = generate::testing::shipped_dir() / generate::testing::kShippedDataset / "train" / "robot";
  std::vector<core::Motion> motions = io::load_dataset(dir / "bottle_table");
  std::vector<core::Motion> pick = io::load_dataset(dir / "box_pick_low");
  motions.insert(motions.end(), pick.begin(), pick.end());
  return motions;
}

TEST(PlotDataset, DefaultPanelsAreTheTableS1SignalsWithOneBandPerTask) {
  const std::vector<core::Motion> motions = two_tasks();
  const std::vector<std::string> signals = default_plot_signals(motions.front().trajectory);
  ASSERT_EQ(signals.size(), 17u);
  EXPECT_EQ(signals.front(), "com_x");
  EXPECT_EQ(signals.back(), "r_wrist_prosup");
  DatasetPlotOptions options;
  options.points = 51;
  const nlohmann::json d = nlohmann::json::parse(dataset_plot_json(motions, options));
  ASSERT_EQ(d["panels"].size(), 17u);
  ASSERT_EQ(d["phase"].size(), 51u);
  for (const auto& panel : d["panels"]) {
    ASSERT_EQ(panel["tasks"].size(), 2u);
    for (const auto& task : panel["tasks"]) {
      ASSERT_EQ(task["demos"].size(), 6u);
      // the ProMP mean lies within the demonstrations (+- 2 std margin) at every phase
      for (std::size_t j = 0; j < 51; ++j) {
        double lo = 1e300, hi = -1e300;
        for (const auto& demo : task["demos"]) lo = std::min(lo, demo[j].get<double>()), hi = std::max(hi, demo[j].get<double>());
        const double m = task["mean"][j].get<double>(), s = task["std"][j].get<double>();
        EXPECT_GE(s, 0.0);
        EXPECT_GE(m, lo - 2 * s - 1e-6) << panel["signal"];
        EXPECT_LE(m, hi + 2 * s + 1e-6) << panel["signal"];
      }
    }
  }
  EXPECT_EQ(d["panels"][2]["unit"], "cm");  // waist_z, lengths in cm
  options.signals = {"no_such_signal"};
  EXPECT_THROW(dataset_plot_json(motions, options), core::InputError);
}

TEST(PlotDataset, DrawsAPngWithMatplotlib) {
  const char* env = std::getenv("PRESCIENT_PYTHON");
  const std::string python = env && *env ? env : PRESCIENT_PYTHON;
  if (std::system((python + " -c 'import matplotlib' > /dev/null 2>&1").c_str()) != 0) {
    GTEST_SKIP() << python << " has no matplotlib";
  }
  generate::testing::TempFolder tmp;
  DatasetPlotOptions options;
  options.signals = {"right_hand_x", "right_hand_z", "torso_pitch"};
  plot_dataset(two_tasks(), options, tmp.path() / "dataset.png");
  ASSERT_TRUE(std::filesystem::exists(tmp.path() / "dataset.png"));
  EXPECT_GT(std::filesystem::file_size(tmp.path() / "dataset.png"), 10000u);
}

}  // namespace
}  // namespace prescient::eval
