// wbc/simulate_test.cpp: shipped motions through the controller and the plant: no fall, no slide, hand tracking.
#include "prescient/wbc/simulate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"
#include "prescient/retarget/retarget.hpp"
#include "sanitizers.hpp"
#include "wbc/wbc_test_util.hpp"

namespace prescient::wbc {
namespace {

using testing::untimed;
using tests::kSanitized;  // instrumented builds play a 2 s slice of each motion

const std::filesystem::path kData = PRESCIENT_DATA_DIR;

// one motion of a paper-layout task folder
core::Trajectory generated_motion(const std::string& task, const std::string& id) {
  io::LoadOptions options;
  options.format = io::DatasetFormat::kPaper;
  for (core::Motion& m : io::load_task_folder(kData / "generated/multiple_tasks/test/robot" / task, options)) {
    if (m.id == id) return std::move(m.trajectory);
  }
  throw std::runtime_error("no motion " + task + "/" + id);
}

// a PutasideBox recording, retargeted as `prescient retarget` does
core::Trajectory putaside_motion(const std::string& id) {
  const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
  return retarget::retarget_trajectory(model, io::read_xsens_segments(kData / "putaside_box" / ("p" + id + ".csv"), 60.0));
}

core::Trajectory maybe_sliced(const core::Trajectory& t) {
  if (!kSanitized) return t;
  const int n = std::min(t.n_samples(), static_cast<int>(2.0 * t.n_samples() / std::max(t.duration_s(), 1e-3)));
  return core::slice(t, 0, n);
}

void expect_no_fall_no_slide(const SimulationReport& r, const std::string& what) {
  std::printf("%s: hands RMS r %.2f l %.2f cm (max %.2f %.2f), CoM margin min %.1f mm, ZMP margin min %.1f mm, feet slide %.3f mm lift %.3f mm,"
              " %lld ticks, %lld qp failures, %.1fx real time\n",
              what.c_str(), 100 * r.right_hand_rms_m, 100 * r.left_hand_rms_m, 100 * r.right_hand_max_m,
              100 * r.left_hand_max_m, 1e3 * r.min_com_margin_m, 1e3 * r.min_cop_margin_m, 1e3 * r.max_foot_slide_m, 1e3 * r.max_foot_lift_m,
              static_cast<long long>(r.control_ticks), static_cast<long long>(r.counters.qp_failures),
              r.simulated_s / r.wall_s);
  EXPECT_FALSE(r.fell) << what;
  EXPECT_GT(r.min_com_margin_m, 0.0) << what;
  EXPECT_GT(r.min_cop_margin_m, -1e-4) << what;  // the measured ZMP inside the polygon (on an edge at worst)
  EXPECT_LT(r.max_foot_slide_m, 1e-3) << what;
  EXPECT_EQ(r.counters.qp_failures, 0) << what;
  EXPECT_EQ(r.counters.ok, r.control_ticks) << what;
  EXPECT_EQ(r.plant_unstable_steps, 0) << what;
}

TEST(Simulate, GeneratedBoxPlaceMotionStandsAndTracksTheHands) {
  const core::Trajectory reference = maybe_sliced(generated_motion("box_place_container", "1"));
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const SimulationReport r = simulate(reference, plant, controller);
  expect_no_fall_no_slide(r, "box_place_container/1");
  EXPECT_LT(r.right_hand_rms_m, 0.025);
  EXPECT_LT(r.left_hand_rms_m, 0.02);
  // the output: the reference's columns (the paper layout holds all 32 joints) and the three diagnostics
  EXPECT_EQ(r.actual.n_samples(), r.reference.n_samples());
  EXPECT_EQ(r.actual.n_signals(), reference.n_signals() + 3);
  EXPECT_EQ(r.actual.names[0], reference.names[0]);
  EXPECT_NO_THROW(r.actual.validate());
}

// p2 is the second shortest recording (every shipped motion is played by ShippedMotion.EveryOneStandsWithoutSliding)
TEST(Simulate, PutasideBoxRecordingStandsAndTracksTheHands) {
  const core::Trajectory reference = maybe_sliced(putaside_motion("2"));
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const SimulationReport r = simulate(reference, plant, controller);
  expect_no_fall_no_slide(r, "putaside_box/2");
  // S1's trade against the retarget's elbow and wrist angles, which are the operator's own while the hands move 0.4x
  EXPECT_LT(r.right_hand_rms_m, 0.035);
  EXPECT_LT(r.left_hand_rms_m, 0.035);
  // retarget's columns (com, waist, hands, 11 postures), then the 21 joints it lacks, then the diagnostics
  EXPECT_EQ(r.actual.n_signals(), reference.n_signals() + (sim::kJointCount - 11) + 3);
}

// issue 5's done-when: every generated and real motion of the shipped datasets, retargeted, runs without the robot
// falling (the CoM projection inside the support polygon at every physics step) and without a sole frame sliding
// more than 1 mm. The 41 generated Multiple Tasks test motions and the 7 PutasideBox recordings, as
// `prescient sim --all data/generated/multiple_tasks/test/robot data/putaside_box` plays them (about 17 s of CPU in
// a Release build). Sanitizer builds play a 2 s slice of every 8th motion.
TEST(ShippedMotion, EveryOneStandsWithoutSliding) {
  struct Named {
    std::string name;
    core::Trajectory trajectory;
  };
  std::vector<Named> motions;
  io::LoadOptions options;
  options.format = io::DatasetFormat::kPaper;
  const std::filesystem::path generated = kData / "generated/multiple_tasks/test/robot";
  std::vector<std::filesystem::path> tasks;
  for (const auto& entry : std::filesystem::directory_iterator(generated)) {
    if (entry.is_directory()) tasks.push_back(entry.path());
  }
  std::sort(tasks.begin(), tasks.end());
  for (const auto& task : tasks) {
    for (core::Motion& m : io::load_task_folder(task, options)) motions.push_back({m.task + "/" + m.id, std::move(m.trajectory)});
  }
  for (int id = 1; id <= 7; ++id) motions.push_back({"putaside_box/" + std::to_string(id), putaside_motion(std::to_string(id))});
  ASSERT_EQ(motions.size(), 48u);

  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  double worst_slide = 0.0;
  std::string worst;
  const std::size_t stride = kSanitized ? 8 : 1;
  for (std::size_t k = 0; k < motions.size(); k += stride) {
    const SimulationReport r = simulate(maybe_sliced(motions[k].trajectory), plant, controller);
    const std::string& what = motions[k].name;
    EXPECT_FALSE(r.fell) << what;
    EXPECT_GT(r.min_com_margin_m, 0.0) << what;
    EXPECT_LT(r.max_foot_slide_m, 1e-3) << what << ": a sole frame slid " << 1e3 * r.max_foot_slide_m << " mm";
    EXPECT_EQ(r.counters.qp_failures, 0) << what;
    EXPECT_EQ(r.plant_unstable_steps, 0) << what;
    if (r.max_foot_slide_m > worst_slide) {
      worst_slide = r.max_foot_slide_m;
      worst = what;
    }
  }
  std::printf("%zu shipped motions: largest foot slide %.3f mm (%s)\n", (motions.size() + stride - 1) / stride,
              1e3 * worst_slide, worst.c_str());
}

TEST(Simulate, MissingColumnIsAnInputErrorNamingIt) {
  core::Trajectory reference = generated_motion("box_place_container", "1");
  reference.names[reference.index("left_hand_y")] = "left_hand_q";
  sim::Plant plant;
  WholeBodyController controller(plant.model());
  try {
    simulate(reference, plant, controller);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("left_hand_y"), std::string::npos) << e.what();
  }
}

TEST(Simulate, NonFiniteReferenceIsRefusedBeforeSimulating) {
  core::Trajectory reference = core::slice(generated_motion("box_place_container", "1"), 0, 50);
  reference.values(20, 3) = std::numeric_limits<double>::quiet_NaN();
  sim::Plant plant;
  WholeBodyController controller(plant.model());
  EXPECT_THROW(simulate(reference, plant, controller), core::InputError);
  EXPECT_EQ(plant.time_s(), 0.0);
}

}  // namespace
}  // namespace prescient::wbc

namespace prescient::wbc {
namespace {

// the compensator's references of a live run in which the robot fell backward (tests/data/ref_fall.csv: the 42
// signals of a robot log, 11 s): a deep squat (waist 0.47 m, torso pitch 0.58 rad, the ankles at their dorsiflexion
// limit) while the CoM x reference comes back from 0.057 to 0.009 m in 0.4 s. With the CoM speed capped at 0.15 m/s
// the robot rocked onto its toes and fell over its heels at t = 4.8 s; at 0.06 m/s (and the CoM target's slew limit)
// it stands. The feet rock on an edge there (the measured ZMP ~2 mm outside, a foot slides ~2 mm): not the shipped
// motions' < 1 mm, so the bounds are looser
TEST(Simulate, CompensatorSquatReferencesStand) {
  const core::Trajectory reference =
      maybe_sliced(io::read_csv(std::filesystem::path(PRESCIENT_SOURCE_DIR) / "tests/data/ref_fall.csv"));
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const SimulationReport r = simulate(reference, plant, controller);
  std::printf("ref_fall: hands RMS r %.2f l %.2f cm, CoM margin min %.1f mm, ZMP margin min %.1f mm, feet slide %.3f mm\n",
              100 * r.right_hand_rms_m, 100 * r.left_hand_rms_m, 1e3 * r.min_com_margin_m, 1e3 * r.min_cop_margin_m,
              1e3 * r.max_foot_slide_m);
  EXPECT_FALSE(r.fell);
  EXPECT_GE(r.min_com_margin_m, 0.0);
  EXPECT_LT(r.max_foot_slide_m, 4e-3);
  EXPECT_LT(r.right_hand_rms_m, 0.04);
  EXPECT_LT(r.left_hand_rms_m, 0.04);
  EXPECT_EQ(r.counters.qp_failures, 0);
  EXPECT_EQ(r.plant_unstable_steps, 0);
}

// the references of two live demo runs in which the robot fell (9.3 s of the full demo's robot log,
// box_place_container/2, tests/data/ref_hand_dip.csv; 6.3 s of a quick demo's, box_place_hands/1,
// ref_hand_dip2.csv): a pick predicted for a motion that is not one drops both compensated hands 17 cm and brings
// them back within 0.8 s while the waist, torso and CoM follow the delayed command. Played as the live robot plays
// its stream (no feed-forward), the robot stands; with S1's waist weight (0.65 instead of our 1.3) the hands drag
// the pelvis down and up and the robot falls on ref_hand_dip2.csv, even with the hands' acceleration cap
TEST(Simulate, DroppedPredictionHandDipsStand) {
  for (const char* file : {"tests/data/ref_hand_dip.csv", "tests/data/ref_hand_dip2.csv"}) {
    const core::Trajectory reference = io::read_csv(std::filesystem::path(PRESCIENT_SOURCE_DIR) / file);
    sim::Plant plant;
    SimulationOptions options;
    WholeBodyController controller(plant.model(), untimed());
    const SimulationReport r = simulate(reference, plant, controller, options);
    std::printf("%s: hands RMS r %.2f l %.2f cm, CoM margin min %.1f mm, feet slide %.3f mm\n", file,
                100 * r.right_hand_rms_m, 100 * r.left_hand_rms_m, 1e3 * r.min_com_margin_m, 1e3 * r.max_foot_slide_m);
    EXPECT_FALSE(r.fell) << file;
    EXPECT_GE(r.min_com_margin_m, 0.03) << file;
    EXPECT_LT(r.max_foot_slide_m, 2e-3) << file;
    EXPECT_LT(r.right_hand_rms_m, 0.04) << file;
    EXPECT_EQ(r.counters.qp_failures, 0) << file;

    ControllerConfig paper_waist = untimed();
    paper_waist.w_waist_height = 0.65;
    WholeBodyController controller_paper(plant.model(), paper_waist);
    const bool fell_paper_waist = simulate(reference, plant, controller_paper, options).fell;
    std::printf("  with S1's waist weight 0.65: %s\n", fell_paper_waist ? "falls" : "stands");
    if (std::string_view(file).ends_with("dip2.csv")) {
      EXPECT_TRUE(fell_paper_waist);
    }
  }
}

}  // namespace
}  // namespace prescient::wbc
