// generate/dataset_test.cpp: the Table I datasets — counts, both layouts reloaded, retargeting, byte-identity.
#include "prescient/generate/dataset.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "generate/generate_test_util.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::generate {
namespace {

namespace fs = std::filesystem;
using testing::robot_model;

std::map<std::string, int> count_tasks(const DatasetSplit& split) {
  std::map<std::string, int> n;
  for (const TrialSpec& t : split.trials) ++n[t.task];
  return n;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(DatasetSpec, MirrorsTableI) {
  const DatasetSpec mt = dataset_spec("multiple_tasks");
  ASSERT_EQ(mt.splits.size(), 2u);
  const auto train = count_tasks(mt.splits[0]), test = count_tasks(mt.splits[1]);
  EXPECT_EQ(train.size(), 9u);
  EXPECT_EQ(train.at("bottle_table"), 6);
  EXPECT_EQ(train.at("bottle_box"), 6);
  EXPECT_EQ(test.at("bottle_table"), 10);
  EXPECT_EQ(test.at("bottle_box"), 10);
  for (const char* task : {"box_pick_low", "box_pick_mid", "box_pick_table", "box_place_floor", "box_place_table",
                           "box_place_container", "box_place_hands"}) {
    EXPECT_EQ(train.at(task), 6) << task;
    EXPECT_EQ(test.at(task), 3) << task;
  }
  // half of the bottle reaches have the obstacle, in both splits
  for (const DatasetSplit& split : mt.splits) {
    int with = 0, without = 0;
    for (const TrialSpec& t : split.trials)
      if (t.task == "bottle_table") (t.via_m.empty() ? without : with) += 1;
    EXPECT_EQ(with, without);
  }
  EXPECT_EQ(mt.splits[0].trials.size(), 54u);  // 12 + 42
  EXPECT_EQ(mt.splits[1].trials.size(), 41u);  // 20 + 21
  const DatasetSpec obstacles = dataset_spec("obstacles");
  EXPECT_EQ(obstacles.splits[0].trials.size(), 6u);
  EXPECT_EQ(obstacles.splits[1].trials.size(), 9u);
  // the test layouts are not the training ones
  for (const TrialSpec& t : obstacles.splits[1].trials)
    for (const TrialSpec& u : obstacles.splits[0].trials) EXPECT_FALSE(t.via_m == u.via_m && !t.via_m.empty());
  const DatasetSpec goals = dataset_spec("goals");
  EXPECT_EQ(goals.splits[0].trials.size(), 7u);
  EXPECT_EQ(goals.splits[1].trials.size(), 10u);
  for (const TrialSpec& t : goals.splits[1].trials)
    for (const TrialSpec& u : goals.splits[0].trials) EXPECT_GT((t.goal_m - u.goal_m).norm(), 0.02);
  EXPECT_THROW(dataset_spec("nope"), core::InputError);
}

TEST(GeneratedDataset, ReloadsThroughLoadDatasetInBothLayouts) {
  testing::TempFolder tmp;
  GenerateOptions options;
  std::vector<GeneratedMotion> motions;
  generate_dataset("goals", options, robot_model(), [&](const GeneratedMotion& m) {
    write_motion(tmp.path(), m, Layout::kBoth);
    motions.push_back(m);
  });
  ASSERT_EQ(motions.size(), 17u);
  const fs::path split = tmp.path() / "goals" / "train";
  EXPECT_EQ(io::detect_format(split / "human" / "bottle_table"), io::DatasetFormat::kXsens);
  EXPECT_EQ(io::detect_format(split / "robot" / "bottle_table"), io::DatasetFormat::kPaper);
  const std::vector<core::Motion> human = io::load_dataset(split / "human");
  const std::vector<core::Motion> robot = io::load_dataset(split / "robot");
  ASSERT_EQ(human.size(), 7u);
  ASSERT_EQ(robot.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    const GeneratedMotion& m = motions[i];
    EXPECT_EQ(robot[i].task, "bottle_table");
    EXPECT_EQ(robot[i].id, std::to_string(m.id));
    // the paper layout gives back the in-memory robot trajectory to its 4 (positions) and 3 (angles) decimals
    ASSERT_EQ(robot[i].trajectory.names, m.robot.names);
    ASSERT_EQ(robot[i].trajectory.n_samples(), m.robot.n_samples());
    EXPECT_LT((robot[i].trajectory.values - m.robot.values).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-12);
    EXPECT_LT((robot[i].trajectory.values.leftCols(10) - m.robot.values.leftCols(10)).cwiseAbs().maxCoeff(),
              0.5e-4 + 1e-12);
    // the Xsens layout: the hands and the pelvis, at 60 Hz
    const core::Trajectory& h = human[i].trajectory;
    EXPECT_NEAR(h.duration_s(), m.segments.duration_s(), 1e-9);
    EXPECT_NEAR(h.values(10, h.index("right_hand_x")), m.segments.values(10, m.segments.index("RightHand_x")), 0.5e-5 + 1e-12);
    // the full segment file (quaternions times 180/pi) and the joint-angle file read back
    const std::string id = std::to_string(m.id);
    const core::Trajectory seg = io::read_xsens_segments(split / "human" / "bottle_table" / ("p" + id + ".csv"), 60.0);
    EXPECT_LT((seg.values - m.segments.values).cwiseAbs().maxCoeff(), 1e-5);
    const core::Trajectory joints = io::read_xsens_joints(split / "human" / "bottle_table" / (id + ".csv"), 60.0);
    EXPECT_EQ(joints.n_samples(), seg.n_samples());
    EXPECT_LT((joints.values - m.joints.values).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-9);
  }
  // the first pN.csv line has the export's quirk: 161 cells, quaternions of norm 180/pi
  std::ifstream in(split / "human" / "bottle_table" / "p1.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 160);
}

TEST(GeneratedDataset, RobotLayoutIsTheRetargetingOfTheHumanMotion) {
  const DatasetSpec spec = dataset_spec("multiple_tasks");
  const GeneratedMotion m = generate_motion("multiple_tasks", "train", spec.splits[0].trials.front(), 1, {}, robot_model());
  ASSERT_EQ(m.task, "bottle_table");
  const core::Trajectory& h = m.segments;
  const core::Trajectory& r = m.robot;
  const int hx = h.index("RightHand_x"), rx = r.index("right_hand_x");
  const int pz = h.index("Pelvis_z"), wz = r.index("waist_z");
  // both are sampled from the same 300 Hz stream: every 0.05 s is on both grids (60 Hz row 3k, 100 Hz row 5k)
  const int n = std::min((h.n_samples() - 1) / 3, (r.n_samples() - 1) / 5);
  ASSERT_GT(n, 100);
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d dh = (h.values.row(3 * k).segment<3>(hx) - h.values.row(0).segment<3>(hx)).transpose();
    const Eigen::Vector3d dr = (r.values.row(5 * k).segment<3>(rx) - r.values.row(0).segment<3>(rx)).transpose();
    EXPECT_NEAR(dr.norm(), 0.4 * dh.norm(), 1e-9);
    EXPECT_NEAR(dr.z(), 0.4 * dh.z(), 1e-9);
    const double dwaist = r.values(5 * k, wz) - r.values(0, wz);
    if (r.values(5 * k, wz) < robot_model().robot.waist_max_m - 1e-9) {
      EXPECT_NEAR(dwaist, 0.4 * (h.values(3 * k, pz) - h.values(0, pz)), 1e-9);
    }
  }
  // joints not retargeted stay at home; the retargeted ones move
  const retarget::RobotHome& home = robot_model().robot;
  EXPECT_EQ(r.values.col(r.index("l_knee")).maxCoeff(), home.q_home_rad(home.joint_index("l_knee")));
  EXPECT_EQ(r.values.col(r.index("l_knee")).minCoeff(), home.q_home_rad(home.joint_index("l_knee")));
  const auto elbow = r.values.col(r.index("r_elbow"));
  EXPECT_GT(elbow.maxCoeff() - elbow.minCoeff(), 0.1);
}

TEST(GeneratedDataset, SameSeedSameBytesOtherSeedOtherBytes) {
  const TrialSpec trial = dataset_spec("multiple_tasks").splits[1].trials.back();
  GenerateOptions options;
  const auto a = motion_files(generate_motion("multiple_tasks", "test", trial, 3, options, robot_model()), Layout::kBoth);
  const auto b = motion_files(generate_motion("multiple_tasks", "test", trial, 3, options, robot_model()), Layout::kBoth);
  options.seed = 7;
  const auto c = motion_files(generate_motion("multiple_tasks", "test", trial, 3, options, robot_model()), Layout::kBoth);
  ASSERT_EQ(a.size(), 5u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_TRUE(a[i].second == b[i].second) << a[i].first;
    EXPECT_FALSE(a[i].second == c[i].second) << a[i].first;
  }
}

TEST(GeneratedDataset, DurationsAreThoseOfTableI) {
  // mean durations of Appendix II: bottle 6.1 s, pick-up 7.2 s, placing 5.8 s (each sample mean carries the
  // spread of the speed factor: about 4 % for 30 motions)
  std::map<std::string, std::pair<double, int>> sum;
  GenerateOptions options;
  options.layout = Layout::kRobot;
  generate_dataset("multiple_tasks", options, robot_model(), [&](const GeneratedMotion& m) {
    const std::string group = m.task.rfind("bottle", 0) == 0 ? "bottle" : m.task.find("pick") != std::string::npos ? "pick" : "place";
    sum[group].first += m.robot.duration_s();
    sum[group].second += 1;
  });
  const std::map<std::string, double> paper = {{"bottle", 6.1}, {"pick", 7.2}, {"place", 5.8}};
  for (const auto& [group, s] : sum) {
    const double mean = s.first / s.second;
    testing::report("mean_duration_s_" + group, mean);
    EXPECT_NEAR(mean, paper.at(group), 0.1 * paper.at(group)) << group;
  }
}

TEST(GeneratedDataset, ShippedCopyIsByteIdenticalToItsRegeneration) {
  // data/generated holds `prescient generate --dataset multiple_tasks --layout robot --seed 2023`
  const fs::path root = testing::shipped_dir();
  ASSERT_TRUE(fs::is_directory(root / testing::kShippedDataset)) << root;
  std::set<fs::path> expected, shipped;
  GenerateOptions options;
  options.seed = testing::kShippedSeed;
  options.layout = Layout::kRobot;
  int mismatches = 0;
  generate_dataset(testing::kShippedDataset, options, robot_model(), [&](const GeneratedMotion& m) {
    for (const auto& [path, text] : motion_files(m, options.layout)) {
      expected.insert(path);
      if (read(root / path) != text) {
        ADD_FAILURE() << "differs from its regeneration: " << (root / path);
        ++mismatches;
      }
    }
  });
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file() && entry.path().extension() == ".csv") shipped.insert(fs::relative(entry.path(), root));
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(shipped, expected);
  EXPECT_EQ(expected.size(), 3u * 95u);
}

}  // namespace
}  // namespace prescient::generate
