// generate/recognition_test.cpp: on the generated Multiple Tasks test split, the task is recognised from the first
// second after the motion's onset (promp::recognise over the 9 tasks learned from the training split).
#include <gtest/gtest.h>

#include <cstdio>

#include "generate/generate_test_util.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"
#include "sanitizers.hpp"

namespace prescient::generate {
namespace {

// the hands' speed that marks the onset of a motion [m/s, robot frame]: 12 % of a typical peak of 0.4 m/s
constexpr double kOnsetSpeed_mps = 0.05;

// the share of test motions whose task is recognised from the samples up to onset + window_s
double accuracy(const promp::TaskLibrary& library, const std::vector<core::Motion>& test, double window_s, int stride) {
  int right = 0, n = 0;
  for (std::size_t i = 0; i < test.size(); i += static_cast<std::size_t>(stride)) {
    const core::Trajectory& t = test[i].trajectory;
    const int onset = promp::detect_onset(t, {t.index("right_hand_x"), t.index("left_hand_x")}, kOnsetSpeed_mps);
    EXPECT_GE(onset, 0) << t.source;
    const Eigen::VectorXd t_rel = t.time_s.array() - t.time_s(0);
    int rows = onset;
    while (rows < t.n_samples() && t_rel(rows) <= t_rel(onset) + window_s) ++rows;
    const promp::Recognition r = promp::recognise(library, t_rel, t.values, rows, {});
    const bool ok = library.tasks[static_cast<std::size_t>(r.task)].name == test[i].task;
    if (!ok) {
      std::printf("  %.2f s after onset: %s/%s taken for %s\n", window_s, test[i].task.c_str(), test[i].id.c_str(),
                  library.tasks[static_cast<std::size_t>(r.task)].name.c_str());
    }
    right += ok;
    ++n;
  }
  return static_cast<double>(right) / n;
}

TEST(GeneratedRecognition, NineTasksAreRecognisedWithinASecondOfTheOnset) {
  const auto dir = testing::shipped_dir() / testing::kShippedDataset;
  const std::vector<core::Motion> train = io::load_dataset(dir / "train" / "robot");
  const std::vector<core::Motion> test = io::load_dataset(dir / "test" / "robot");
  ASSERT_EQ(train.size(), 54u);
  ASSERT_EQ(test.size(), 41u);
  const promp::TaskLibrary library = promp::train(train, {});
  ASSERT_EQ(library.tasks.size(), 9u);
  // a quarter of the motions under the sanitizers: the same code, ten times slower
  const int stride = tests::kSanitized ? 4 : 1;
  const double at_1s = accuracy(library, test, 1.0, stride);
  testing::report("recognition_accuracy_onset_plus_1s", at_1s);
  EXPECT_GE(at_1s, 0.95);
}

}  // namespace
}  // namespace prescient::generate
