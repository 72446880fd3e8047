// eval/compensation_test.cpp: the delay experiment replayed on the shipped real data — a PutasideBox recording
// sent through the paper's 1.5 s round-trip link (Table S2: tau_f,D = tau_b = 0.75 s, sigma = 0.1 s) and
// compensated by a library trained on the other recordings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "prescient/compensate/compensator.hpp"
#include "prescient/compensate/link_model.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/trajectory.hpp"
#include "prescient/eval/compensation.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::eval {
namespace {

std::vector<core::Motion> putaside_box_100hz() {
  std::vector<core::Motion> motions = io::load_dataset(std::string(PRESCIENT_SOURCE_DIR) + "/data/putaside_box");
  for (core::Motion& m : motions) m.trajectory = core::resample_uniform(m.trajectory, 100.0);
  return motions;
}

// Table S2's set-up on the first PutasideBox recording: a library trained on the other six, the 1.5 s round trip
struct FirstRecordingOut {
  std::vector<core::Motion> motions = putaside_box_100hz();
  promp::TaskLibrary library = promp::train(std::vector<core::Motion>(motions.begin() + 1, motions.end()),
                                            promp::TrainOptions{});
  ReplayOptions options = [] {
    ReplayOptions o;
    o.config.backward_delay_s = 0.75;
    o.link = compensate::LinkModel::for_round_trip(1.5, 1);
    return o;
  }();
  const core::Motion& test() const { return motions.front(); }
};

TEST(CompensationReplay, PutasideBoxAtOneAndAHalfSecondsHalvesTheRightHandError) {
  const FirstRecordingOut setup;
  ASSERT_EQ(setup.motions.size(), 7u);
  const core::Motion& test = setup.test();
  const promp::TaskLibrary& library = setup.library;
  const ReplayOptions& options = setup.options;
  ASSERT_DOUBLE_EQ(options.link.jitter_std_s, 0.1);
  const compensate::Compensator compensator(library, options.config);
  const ReplayLog log = replay(compensator, test.trajectory, options);
  EXPECT_EQ(log.task, library.tasks.front().name);
  ASSERT_GE(log.compensated_from_s, 0.0) << "the motion was never compensated";
  EXPECT_GT(log.stats.reordered, 0u);  // the jitter reorders packets

  const ReplayErrors e = replay_errors(log);
  std::size_t k = e.signals.size();
  for (std::size_t i = 0; i < e.signals.size(); ++i)
    if (e.signals[i] == "right_hand") k = i;
  ASSERT_LT(k, e.signals.size());
  ASSERT_GT(e.ticks_after, 50);
  const double ratio = e.compensated_after[k] / e.delayed_after[k];
  std::printf("[ measured ] right hand after transition: compensated %.4f m, delayed %.4f m, ratio %.3f "
              "(%d ticks); with transition: %.4f / %.4f = %.3f (%d ticks)\n",
              e.compensated_after[k], e.delayed_after[k], ratio, e.ticks_after, e.compensated[k], e.delayed[k],
              e.compensated[k] / e.delayed[k], e.ticks);
  ::testing::Test::RecordProperty("right_hand_after_transition_ratio", std::to_string(ratio));
  EXPECT_LT(ratio, 0.5);
  EXPECT_LT(e.compensated[k], e.delayed[k]);  // with the transition too
}

// a movement the library does not know, begun from a pose far from the task's start: the second half of a
// PutasideBox recording (from the bent posture back up), as the operator's repositioning from one recording's end
// to the next one's start in the live demo. Recognition finds the (only) task, but the operator is outside its band
// at the recognised phase: no transition, the delayed command throughout (live, the prediction of the bend down to
// the floor tipped the robot). The same recording from its start is compensated.
TEST(CompensationReplay, AMovementBegunOutsideTheTasksBandIsNotCompensated) {
  const FirstRecordingOut setup;
  const core::Motion& test = setup.test();
  const ReplayOptions& options = setup.options;
  const compensate::Compensator compensator(setup.library, options.config);

  const int n = test.trajectory.n_samples();
  core::Trajectory second_half = core::slice(test.trajectory, n / 2, n - n / 2);
  second_half.time_s.array() -= second_half.time_s(0);
  const ReplayLog half = replay(compensator, second_half, options);
  int predicted_ticks = 0;
  for (const compensate::Mode m : half.mode)
    if (m == compensate::Mode::kTransition || m == compensate::Mode::kCompensated) ++predicted_ticks;
  std::printf("[ measured ] second half: onset %.2f s, %d predicted ticks of %zu; whole: from %.2f s\n", half.onset_s,
              predicted_ticks, half.mode.size(), replay(compensator, test.trajectory, options).compensated_from_s);
  EXPECT_GE(half.onset_s, 0.0);  // the movement was seen and recognised
  EXPECT_EQ(predicted_ticks, 0);
  EXPECT_EQ(half.compensated_from_s, -1.0);
  const ReplayLog whole = replay(compensator, test.trajectory, options);
  EXPECT_GE(whole.compensated_from_s, 0.0);
}

}  // namespace
}  // namespace prescient::eval
