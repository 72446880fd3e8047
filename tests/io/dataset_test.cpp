// core/dataset_test.cpp: tests of layout detection and dataset loading (real Xsens data, paper and csv layouts).
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "core/core_test_util.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::io {
namespace {

namespace fs = std::filesystem;
using core::InputError;
using core::Motion;
using core::Trajectory;
using core::testing::read_file;
using core::testing::kPutasideBox;
using core::testing::replace_cell;
using core::testing::TempFolder;
using core::testing::throws_input_error;


const std::vector<std::string> kXsensSignals = {"right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x",
                                                "left_hand_y",  "left_hand_z",  "waist_z"};

// a copy of the shipped recordings in a fresh folder
fs::path copy_real_data(const fs::path& to) {
  fs::create_directories(to);
  for (const auto& entry : fs::directory_iterator(kPutasideBox)) {
    fs::copy_file(entry.path(), to / entry.path().filename());
  }
  return to;
}

// n rows of `columns` comma-separated values, value = base + row + column / 100
std::string numbers(int n_rows, int columns, double base, const char* separator = ",") {
  std::string text;
  for (int r = 0; r < n_rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      if (c > 0) {
        text += separator;
      }
      text += std::to_string(base + r + c / 100.0);
    }
    text += "\n";
  }
  return text;
}

// writes the three files of recording id of the paper layout
void write_paper_recording(const TempFolder& temp, const std::string& folder, const std::string& id, int n_rows,
                           const char* separator = ",") {
  temp.write(folder + "/p" + id + ".csv", numbers(n_rows, 7, 1.0, separator));
  temp.write(folder + "/" + id + ".csv", numbers(n_rows, 32, 0.0, separator));
  temp.write(folder + "/c" + id + ".csv", numbers(n_rows, 3, 0.5, separator));
}

// a small valid Xsens pN.csv (identity quaternions scaled by 180/pi)
std::string xsens_file(int n_rows, double offset) {
  std::string text;
  for (int r = 0; r < n_rows; ++r) {
    for (int s = 0; s < 23; ++s) {
      if (s > 0) {
        text += ',';
      }
      text += std::to_string(offset + s);
      text += ',';
      text += std::to_string(r * 0.01);
      text += ",1,";
      text += std::to_string(kXsensQuaternionScale);
      text += ",0,0,0";
    }
    text += "\n";
  }
  return text;
}

// a plain csv motion with the given columns
std::string plain_csv(const std::string& header, int n_rows, double offset) {
  std::string text = header + "\n";
  const int columns = static_cast<int>(std::count(header.begin(), header.end(), ',')) + 1;
  for (int r = 0; r < n_rows; ++r) {
    text += std::to_string(r * 0.1);
    for (int c = 1; c < columns; ++c) {
      text += ',';
      text += std::to_string(offset + r + c);
    }
    text += "\n";
  }
  return text;
}

std::vector<std::string> ids_of(const std::vector<Motion>& motions) {
  std::vector<std::string> ids;
  for (const Motion& m : motions) {
    ids.push_back(m.id);
  }
  return ids;
}

// ---- the iCub joints

TEST(PaperJointNames, AreThe32IcubJointsInModelOrder) {
  const std::vector<std::string>& names = paper_joint_names();
  ASSERT_EQ(names.size(), 32u);
  EXPECT_EQ(names[0], "torso_pitch");
  EXPECT_EQ(names[5], "neck_yaw");
  EXPECT_EQ(names[6], "l_shoulder_pitch");
  EXPECT_EQ(names[9], "l_elbow");
  EXPECT_EQ(names[13], "r_shoulder_pitch");
  EXPECT_EQ(names[16], "r_elbow");
  EXPECT_EQ(names[20], "l_hip_pitch");
  EXPECT_EQ(names[23], "l_knee");
  EXPECT_EQ(names[26], "r_hip_pitch");
  EXPECT_EQ(names[29], "r_knee");
  EXPECT_EQ(names[31], "r_ankle_roll");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 32u);
}

// ---- the shipped Xsens recordings

TEST(RealData, PutasideBoxIsDetectedAsXsens) { EXPECT_EQ(detect_format(kPutasideBox), DatasetFormat::kXsens); }

TEST(RealData, PutasideBoxLoadsSevenRecordingsOfHandAndWaist) {
  const std::vector<Motion> motions = load_task_folder(kPutasideBox);
  ASSERT_EQ(motions.size(), 7u);
  EXPECT_EQ(ids_of(motions), (std::vector<std::string>{"1", "2", "3", "4", "5", "6", "7"}));
  const std::vector<int> expected_rows = {272, 226, 229, 248, 233, 270, 206};
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const Motion& m = motions[k];
    const Trajectory& t = m.trajectory;
    SCOPED_TRACE("recording " + m.id);
    EXPECT_EQ(m.task, "putaside_box");
    EXPECT_EQ(t.source, (kPutasideBox / ("p" + m.id + ".csv")).string());
    EXPECT_EQ(t.names, kXsensSignals);
    EXPECT_EQ(t.units, std::vector<std::string>(7, "m"));
    EXPECT_EQ(t.n_samples(), expected_rows[k]);
    EXPECT_GE(t.n_samples(), 206);
    EXPECT_LE(t.n_samples(), 272);
    EXPECT_DOUBLE_EQ(t.time_s(1), 1.0 / 60.0);  // the default Xsens rate
    EXPECT_NO_THROW(t.validate());
    // the right hand travels more than a metre while carrying the box
    double path_m = 0.0;
    for (int i = 1; i < t.n_samples(); ++i) {
      path_m += (t.values.block<1, 3>(i, 0) - t.values.block<1, 3>(i - 1, 0)).norm();
    }
    EXPECT_GT(path_m, 1.0);
    EXPECT_LT(path_m, 2.0);
    // the waist stays between a crouch and standing height
    EXPECT_GT(t.values.col(6).minCoeff(), 0.6);
    EXPECT_LT(t.values.col(6).maxCoeff(), 1.1);
  }
}

TEST(RealData, SignalsAreTheRawSegmentColumns) {
  const std::vector<Motion> motions = load_task_folder(kPutasideBox);
  const Trajectory segments = read_xsens_segments(kPutasideBox / "p4.csv", 60.0);
  const Trajectory& t = motions[3].trajectory;
  const int raw_columns[7] = {70, 71, 72, 98, 99, 100, 2};
  for (int c = 0; c < 7; ++c) {
    EXPECT_EQ(t.values.col(c), segments.values.col(raw_columns[c])) << t.names[c];
  }
}

TEST(RealData, LoadDatasetOfATaskFolderMatchesLoadTaskFolder) {
  const std::vector<Motion> direct = load_task_folder(kPutasideBox);
  const std::vector<Motion> dataset = load_dataset(kPutasideBox);
  ASSERT_EQ(dataset.size(), direct.size());
  for (std::size_t k = 0; k < direct.size(); ++k) {
    EXPECT_EQ(dataset[k].id, direct[k].id);
    EXPECT_EQ(dataset[k].trajectory.values, direct[k].trajectory.values);
  }
  // a trailing slash does not change the task name
  EXPECT_EQ(load_task_folder(kPutasideBox.string() + "/").front().task, "putaside_box");
}

TEST(RealData, RateAndTaskOptionsApply) {
  LoadOptions options;
  options.rate_hz = 120.0;
  options.task = "box";
  const std::vector<Motion> motions = load_task_folder(kPutasideBox, options);
  EXPECT_EQ(motions.front().task, "box");
  EXPECT_DOUBLE_EQ(motions.front().trajectory.time_s(1), 1.0 / 120.0);
  options.rate_hz = -1.0;
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(kPutasideBox, options); }, kPutasideBox, 0, 0));
}

// issue 19: --rate-hz 1e-300 was accepted (three samples 1e300 s apart)
TEST(RealData, RatesOutsideOneHertzToTenKilohertzAreRefused) {
  LoadOptions options;
  for (const double rate : {1e-300, 0.5, 10001.0}) {
    options.rate_hz = rate;
    EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(kPutasideBox, options); }, kPutasideBox, 0, 0))
        << rate;
  }
  options.rate_hz = 1.0;
  EXPECT_NO_THROW((void)load_task_folder(kPutasideBox, options));  // 240 rows at 1 Hz: four minutes
}

// issue 19: a headerless recording longer than an hour at its rate is refused at the row past the hour
TEST(PaperLayout, RowsPastAnHourAtTheRateAreRefusedAtTheirLine) {
  TempFolder temp;
  write_paper_recording(temp, "long", "1", 3602);
  LoadOptions options;
  options.rate_hz = 1.0;
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "long", options); },
                                 temp.path() / "long" / "p1.csv", 3602, 1));
  options.rate_hz = 2.0;
  EXPECT_EQ(load_task_folder(temp.path() / "long", options).front().trajectory.n_samples(), 3602);
}

// issue 19: predict read every sibling of its input and failed on a bad one
TEST(LoadRecording, ReadsTheFileAloneAsItsFolderWould) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "box");
  temp.write("box/p3.csv", replace_cell(read_file(folder / "p3.csv"), 4, 1, "garbage"));
  const std::vector<Motion> motions = load_task_folder(kPutasideBox);
  const Trajectory one = load_recording(folder / "p2.csv");
  EXPECT_EQ(one.names, motions[1].trajectory.names);
  EXPECT_EQ(one.values, motions[1].trajectory.values);
  EXPECT_EQ(one.time_s, motions[1].trajectory.time_s);
  EXPECT_TRUE(throws_input_error([&] { (void)load_recording(folder / "p3.csv"); }, folder / "p3.csv", 5, 2));
  EXPECT_TRUE(throws_input_error([&] { (void)load_recording(folder / "absent.csv"); }, folder / "absent.csv", 0, 0));
  // a paper recording with its companions, a plain CSV, an unknown layout
  write_paper_recording(temp, "paper", "4", 6);
  temp.write("paper/p5.csv", numbers(3, 7, 1.0));  // no 5.csv, c5.csv: not needed for p4
  EXPECT_EQ(load_recording(temp.path() / "paper" / "p4.csv").n_signals(), 42);
  const fs::path plain = temp.write("plain/a.csv", "time,x\n0,1\n1,2\n");
  temp.write("plain/b.csv", "time,x\n0,nan\n");
  EXPECT_EQ(load_recording(plain).n_samples(), 2);
  const fs::path odd = temp.write("odd.csv", "1,2,3\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_recording(odd); }, odd, 1, 0));
}

TEST(RealData, CsvRoundTripOfEveryRecordingIsExact) {
  TempFolder temp;
  for (const Motion& m : load_task_folder(kPutasideBox)) {
    const fs::path path = temp.path() / (m.id + ".csv");
    write_csv(path, m.trajectory);
    const Trajectory back = read_csv(path);
    EXPECT_EQ(back.names, m.trajectory.names);
    EXPECT_EQ(back.time_s, m.trajectory.time_s);
    EXPECT_EQ(back.values, m.trajectory.values);
  }
  // the written folder is itself a loadable dataset in the csv layout
  EXPECT_EQ(detect_format(temp.path()), DatasetFormat::kCsv);
  const std::vector<Motion> again = load_task_folder(temp.path(), {.task = "again"});
  ASSERT_EQ(again.size(), 7u);
  EXPECT_EQ(ids_of(again), (std::vector<std::string>{"1", "2", "3", "4", "5", "6", "7"}));
  EXPECT_EQ(again[6].trajectory.values, load_task_folder(kPutasideBox)[6].trajectory.values);
}

// ---- one corrupt recording among good ones

TEST(CorruptRecording, NotANumberInOneRecordingFailsTheWholeFolder) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "data" / "putaside_box");
  const fs::path bad = folder / "p4.csv";
  temp.write(bad.lexically_relative(temp.path()), replace_cell(read_file(bad), 99, 4, "abc"));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, bad, 100, 5));
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(folder); }, bad, 100, 5));
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(temp.path() / "data"); }, bad, 100, 5));
}

TEST(CorruptRecording, TruncatedLastRowFailsWithItsColumn) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "box");
  const fs::path bad = folder / "p7.csv";
  std::string text = read_file(bad);
  text.resize(text.size() - 1);  // drop the final newline, then the last 61 cells
  for (int i = 0; i < 61; ++i) {
    text.erase(text.rfind(','));
  }
  temp.write("box/p7.csv", text + "\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, bad, 206, 101));
}

TEST(CorruptRecording, NanAndBrokenQuaternionAreReported) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "box");
  const fs::path bad = folder / "p2.csv";
  const std::string original = read_file(bad);
  temp.write("box/p2.csv", replace_cell(original, 10, 71, "NaN"));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, bad, 11, 72));
  temp.write("box/p2.csv", replace_cell(original, 20, 3, "1.0"));  // Pelvis qw no longer 57.3
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, bad, 21, 4));
}

TEST(CorruptRecording, CorruptFirstLineOfTheFirstRecordingStillNamesIt) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "box");
  temp.write("box/p1.csv", "1,2,3\n" + read_file(folder / "p1.csv"));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, folder / "p1.csv", 1, 4));
}

TEST(CorruptRecording, EmptyRecordingFailsTheFolder) {
  TempFolder temp;
  const fs::path folder = copy_real_data(temp.path() / "box");
  temp.write("box/p5.csv", "");
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, folder / "p5.csv", 1, 1));
}

// ---- the Xsens layout, synthetic

TEST(XsensLayout, IdsSortNumericallyAndJointFilesAreIgnored) {
  TempFolder temp;
  for (const int id : {10, 2, 1}) {
    std::string name = "reach/p";
    name += std::to_string(id);
    name += ".csv";
    temp.write(name, xsens_file(3 + id, id));
  }
  temp.write("reach/1.csv", "not, even, numbers\n");  // joint angles: never read
  temp.write("reach/notes.csv", "whatever\n");
  const std::vector<Motion> motions = load_task_folder(temp.path() / "reach");
  EXPECT_EQ(ids_of(motions), (std::vector<std::string>{"1", "2", "10"}));
  EXPECT_EQ(motions[2].trajectory.n_samples(), 13);
  EXPECT_EQ(motions[2].trajectory.values(0, 0), 20.0);  // RightHand x = offset + segment 10
  EXPECT_EQ(motions[2].trajectory.values(0, 3), 24.0);  // LeftHand x = offset + segment 14
  EXPECT_EQ(motions[2].trajectory.values(0, 6), 1.0);   // Pelvis z
  EXPECT_EQ(motions[0].task, "reach");
}

TEST(XsensLayout, ExplicitFormatWithoutRecordingsThrows) {
  TempFolder temp;
  temp.write("t/1.csv", "1,2\n");
  LoadOptions options;
  options.format = DatasetFormat::kXsens;
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "t", options); }, temp.path() / "t", 0, 0));
}

// ---- the paper layout, synthetic

TEST(PaperLayout, IsDetectedAndCombinesTheThreeFiles) {
  TempFolder temp;
  write_paper_recording(temp, "bottle", "2", 5);
  write_paper_recording(temp, "bottle", "1", 4, " ");  // whitespace separated
  const fs::path folder = temp.path() / "bottle";
  EXPECT_EQ(detect_format(folder), DatasetFormat::kPaper);
  const std::vector<Motion> motions = load_task_folder(folder);
  ASSERT_EQ(motions.size(), 2u);
  EXPECT_EQ(ids_of(motions), (std::vector<std::string>{"1", "2"}));
  const Trajectory& t = motions[1].trajectory;
  ASSERT_EQ(t.n_signals(), 42);
  EXPECT_EQ(t.names[0], "waist_z");
  EXPECT_EQ(t.names[1], "right_hand_x");
  EXPECT_EQ(t.names[6], "left_hand_z");
  EXPECT_EQ(t.names[7], "com_x");
  EXPECT_EQ(t.names[9], "com_z");
  EXPECT_EQ(t.names[10], "torso_pitch");
  EXPECT_EQ(t.names[41], "r_ankle_roll");
  EXPECT_EQ(t.units[9], "m");
  EXPECT_EQ(t.units[10], "rad");
  ASSERT_EQ(t.n_samples(), 5);
  EXPECT_DOUBLE_EQ(t.time_s(4), 0.04);  // 100 Hz
  EXPECT_DOUBLE_EQ(t.values(3, 0), 4.0);     // pose column 0, row 3: 1 + 3
  EXPECT_DOUBLE_EQ(t.values(3, 6), 4.06);    // pose column 6
  EXPECT_DOUBLE_EQ(t.values(3, 8), 3.51);    // com column 1: 0.5 + 3 + 0.01
  EXPECT_DOUBLE_EQ(t.values(3, 41), 3.31);   // joint column 31
  EXPECT_EQ(motions[0].trajectory.n_samples(), 4);
  EXPECT_DOUBLE_EQ(motions[0].trajectory.values(0, 10), 0.0);
  EXPECT_NO_THROW(t.validate());
}

TEST(PaperLayout, RowCountMismatchNamesTheFiles) {
  TempFolder temp;
  write_paper_recording(temp, "bottle", "1", 5);
  temp.write("bottle/c1.csv", numbers(6, 3, 0.0));
  const fs::path folder = temp.path() / "bottle";
  try {
    (void)load_task_folder(folder);
    FAIL() << "no error";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_EQ(error.file(), (folder / "p1.csv").string());
    EXPECT_NE(what.find("p1.csv 5"), std::string::npos) << what;
    EXPECT_NE(what.find("1.csv 5"), std::string::npos) << what;
    EXPECT_NE(what.find("c1.csv 6"), std::string::npos) << what;
  }
}

TEST(PaperLayout, MissingCompanionFileIsAnError) {
  TempFolder temp;
  write_paper_recording(temp, "bottle", "1", 5);
  write_paper_recording(temp, "bottle", "2", 5);
  fs::remove(temp.path() / "bottle" / "c2.csv");
  const fs::path folder = temp.path() / "bottle";
  LoadOptions options;
  options.format = DatasetFormat::kPaper;
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder, options); }, folder / "c2.csv", 0, 0));
  // and a joint file without its pose file
  write_paper_recording(temp, "bottle", "2", 5);
  temp.write("bottle/3.csv", numbers(5, 32, 0.0));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(folder); }, folder / "p3.csv", 0, 0));
}

TEST(PaperLayout, BadCellInAJointFileIsLocated) {
  TempFolder temp;
  write_paper_recording(temp, "bottle", "1", 5);
  const fs::path joints = temp.path() / "bottle" / "1.csv";
  temp.write("bottle/1.csv", replace_cell(read_file(joints), 3, 20, "1.5.2"));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "bottle"); }, joints, 4, 21));
}

TEST(PaperLayout, JointFileWithWrongWidthIsRejectedAtDetection) {
  TempFolder temp;
  write_paper_recording(temp, "bottle", "1", 5);
  temp.write("bottle/1.csv", numbers(5, 31, 0.0));
  const fs::path joints = temp.path() / "bottle" / "1.csv";
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(temp.path() / "bottle"); }, joints, 1, 32));
}

// ---- the csv layout

TEST(CsvLayout, LoadsEveryFileSortedById) {
  TempFolder temp;
  for (const char* id : {"10", "2", "1"}) {
    temp.write(std::string("wave/") + id + ".csv", plain_csv("time,q1[rad],q2[rad]", 4, std::stod(id)));
  }
  const fs::path folder = temp.path() / "wave";
  EXPECT_EQ(detect_format(folder), DatasetFormat::kCsv);
  const std::vector<Motion> motions = load_dataset(folder);
  EXPECT_EQ(ids_of(motions), (std::vector<std::string>{"1", "2", "10"}));
  EXPECT_EQ(motions[2].trajectory.names, (std::vector<std::string>{"q1", "q2"}));
  EXPECT_EQ(motions[2].trajectory.units, (std::vector<std::string>{"rad", "rad"}));
  EXPECT_EQ(motions[2].trajectory.values(0, 0), 11.0);
}

TEST(CsvLayout, FilesWithDifferentColumnsAreRejected) {
  TempFolder temp;
  temp.write("wave/1.csv", plain_csv("time,q1,q2", 3, 0.0));
  const fs::path second = temp.write("wave/2.csv", plain_csv("time,q1,q3", 3, 0.0));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "wave"); }, second, 1, 3));
  const fs::path wider = temp.write("wave/2.csv", plain_csv("time,q1,q2,q4", 3, 0.0));
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "wave"); }, wider, 1, 4));
}

TEST(CsvLayout, AFileWithoutTimeHeaderAmongCsvFilesIsAnError) {
  TempFolder temp;
  temp.write("wave/1.csv", plain_csv("time,q1", 3, 0.0));
  const fs::path bad = temp.write("wave/2.csv", "0,1\n0.1,2\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_task_folder(temp.path() / "wave"); }, bad, 1, 1));
}

// ---- detection errors

TEST(DetectFormat, RejectsFoldersWithoutAKnownLayout) {
  TempFolder temp;
  fs::create_directories(temp.path() / "empty");
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(temp.path() / "empty"); }, temp.path() / "empty", 0, 0));
  temp.write("numbers/1.csv", "1,2,3\n");
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(temp.path() / "numbers"); }, temp.path() / "numbers", 0, 0));
  const fs::path odd = temp.write("odd/p1.csv", "1,2,3,4\n");
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(temp.path() / "odd"); }, odd, 1, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(temp.path() / "absent"); }, temp.path() / "absent", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)detect_format(odd); }, odd, 0, 0));
}

// ---- datasets of several tasks

TEST(Dataset, FolderOfTaskFoldersIsSortedByTask) {
  TempFolder temp;
  temp.write("all/wave/1.csv", plain_csv("time,q", 3, 0.0));
  temp.write("all/wave/2.csv", plain_csv("time,q", 3, 0.0));
  write_paper_recording(temp, "all/bottle", "1", 4);
  temp.write("all/plots/readme.txt", "not a task\n");
  temp.write("all/.hidden/1.csv", "garbage\n");
  const std::vector<Motion> motions = load_dataset(temp.path() / "all");
  ASSERT_EQ(motions.size(), 3u);
  EXPECT_EQ(motions[0].task, "bottle");
  EXPECT_EQ(motions[0].trajectory.n_signals(), 42);
  EXPECT_EQ(motions[1].task, "wave");
  EXPECT_EQ(motions[2].task, "wave");
  EXPECT_EQ(motions[2].id, "2");
}

TEST(Dataset, FolderOfTaskFoldersFailsOnOneBadTask) {
  TempFolder temp;
  temp.write("all/wave/1.csv", plain_csv("time,q", 3, 0.0));
  const fs::path bad = temp.write("all/zz/1.csv", "time,q\n0,1\n0,2\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(temp.path() / "all"); }, bad, 3, 1));
}

TEST(Dataset, IndexListsTaskFoldersRelativeToItself) {
  TempFolder temp;
  temp.write("elsewhere/w/1.csv", plain_csv("time,q", 3, 0.0));
  temp.write("set/r/p1.csv", xsens_file(4, 0.0));
  const fs::path index = temp.write("set/index.csv", "task,path\r\nwaving,../elsewhere/w\r\nreach,r\r\n\r\n");
  const std::vector<Motion> motions = load_dataset(index);
  ASSERT_EQ(motions.size(), 2u);
  EXPECT_EQ(motions[0].task, "reach");
  EXPECT_EQ(motions[0].trajectory.names, kXsensSignals);
  EXPECT_EQ(motions[1].task, "waving");
  // a folder holding index.csv is read through its index
  EXPECT_EQ(load_dataset(temp.path() / "set").size(), 2u);
  // and a headerless index works too
  const fs::path bare = temp.write("set/bare.csv", "reach," + (temp.path() / "set" / "r").string() + "\n");
  EXPECT_EQ(load_dataset(bare).front().task, "reach");
}

TEST(Dataset, IndexErrorsAreLocated) {
  TempFolder temp;
  temp.write("set/r/1.csv", plain_csv("time,q", 3, 0.0));
  const fs::path one_cell = temp.write("set/a.csv", "task,path\nr\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(one_cell); }, one_cell, 2, 2));
  const fs::path three = temp.write("set/b.csv", "r,r,extra\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(three); }, three, 1, 3));
  const fs::path no_task = temp.write("set/c.csv", "task,path\nr,r\n,r\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(no_task); }, no_task, 3, 1));
  const fs::path missing = temp.write("set/d.csv", "task,path\nr,r\nq,nowhere\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(missing); }, missing, 3, 2));
  const fs::path blank = temp.write("set/e.csv", "task,path\n\nr,r\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(blank); }, blank, 2, 1));
  const fs::path header_only = temp.write("set/f.csv", "task,path\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(header_only); }, header_only, 2, 1));
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(temp.path() / "nothing"); }, temp.path() / "nothing", 0, 0));
}

TEST(Dataset, FolderWithNoTasksIsAnError) {
  TempFolder temp;
  temp.write("all/plots/readme.txt", "not a task\n");
  EXPECT_TRUE(throws_input_error([&] { (void)load_dataset(temp.path() / "all"); }, temp.path() / "all", 0, 0));
}

}  // namespace
}  // namespace prescient::io
