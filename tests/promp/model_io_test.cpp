// promp/model_io_test.cpp: tests of the versioned task-library model file — round trip and every refusal.
#include <algorithm>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>

#include "prescient/core/error.hpp"
#include "prescient/promp/model_io.hpp"
#include "promp_test_util.hpp"

namespace prescient::promp {
namespace {

using nlohmann::json;

// a fresh folder unique to the running test and process, removed at the end
class TempFolder {
 public:
  TempFolder() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "prescient_promp_";
    name += info->name();
    name += "_" + std::to_string(::getpid());
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class ModelIo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TrainOptions options;
    options.basis = Basis{12, 0.07};
    options.obs_noise_rel = 0.03;
    options.onset_speed = 0.2;
    library_ = new TaskLibrary(train(testing::make_dataset(4, 9), options));
    text_ = new std::string(to_json(*library_));
  }
  static void TearDownTestSuite() {
    delete library_;
    delete text_;
  }
  // the model text after an edit of its JSON
  static std::string edited(void (*edit)(json&)) {
    json j = json::parse(*text_);
    edit(j);
    return j.dump(1);
  }
  // the InputError from_json throws on a text (fails the test when it does not throw)
  static core::InputError refusal(const std::string& text) {
    try {
      from_json(text, "model.json");
    } catch (const core::InputError& e) {
      return e;
    }
    ADD_FAILURE() << "expected an InputError";
    return core::InputError("", "none");
  }
  static TaskLibrary* library_;
  static std::string* text_;
};
TaskLibrary* ModelIo::library_ = nullptr;
std::string* ModelIo::text_ = nullptr;

// conditions every task on the first 80 rows of a motion and predicts all of it
Eigen::MatrixXd predictions(const TaskLibrary& lib, const core::Motion& m) {
  Eigen::MatrixXd all(m.trajectory.n_samples(), 0);
  for (const TaskModel& t : lib.tasks) {
    TaskPosterior post = make_task_posterior(t);
    condition_rows(t, post, 1.1, m.trajectory.time_s, m.trajectory.values, 0, 80);
    Eigen::MatrixXd mean, std;
    predict(t, post, 1.1, m.trajectory.time_s, mean, &std);
    Eigen::MatrixXd both(all.rows(), all.cols() + 6);
    both << all, mean, std;
    all = both;
  }
  return all;
}

TEST_F(ModelIo, SaveLoadRoundTripGivesIdenticalPredictions) {
  TempFolder folder;
  const std::filesystem::path file = folder.path() / "model.json";
  save_library(file, *library_);
  ASSERT_TRUE(std::filesystem::exists(file));
  // written atomically: nothing else is left in the folder
  int n_files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder.path())) (void)entry, ++n_files;
  EXPECT_EQ(n_files, 1);
  const TaskLibrary loaded = load_library(file);

  ASSERT_EQ(loaded.tasks.size(), library_->tasks.size());
  EXPECT_EQ(loaded.options.basis.n_basis, 12);
  EXPECT_EQ(loaded.options.basis.width, 0.07);
  EXPECT_EQ(loaded.options.obs_noise_rel, 0.03);
  EXPECT_EQ(loaded.options.onset_speed, 0.2);
  for (std::size_t k = 0; k < loaded.tasks.size(); ++k) {
    const TaskModel& a = library_->tasks[k];
    const TaskModel& b = loaded.tasks[k];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.signals, b.signals);
    EXPECT_EQ(a.units, b.units);
    EXPECT_EQ(a.alphas, b.alphas);
    EXPECT_EQ(a.mean_duration_s, b.mean_duration_s);
    EXPECT_EQ(a.n_demos, b.n_demos);
    EXPECT_EQ(a.onset_delay_s, b.onset_delay_s);
    for (std::size_t s = 0; s < a.promps.size(); ++s) {
      EXPECT_EQ(a.promps[s].mean_w, b.promps[s].mean_w);
      EXPECT_EQ(a.promps[s].cov_w, b.promps[s].cov_w);
      EXPECT_EQ(a.promps[s].obs_noise_var, b.promps[s].obs_noise_var);
      EXPECT_LT((a.promps[s].cov_sqrt - b.promps[s].cov_sqrt).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
  std::mt19937 rng(3);
  const core::Motion m = testing::make_motion(testing::task_shapes()[1], rng, "rt");
  const Eigen::MatrixXd before = predictions(*library_, m), after = predictions(loaded, m);
  ASSERT_EQ(before.cols(), 24);
  EXPECT_LT((before - after).cwiseAbs().maxCoeff(), 1e-12);
  // to_json of the loaded library is the same text
  EXPECT_EQ(to_json(loaded), *text_);
}

TEST_F(ModelIo, TheFileNamesFormatAndVersion) {
  const json j = json::parse(*text_);
  EXPECT_EQ(j.at("format"), "prescient.task_library");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("basis").at("n_basis"), 12);
  EXPECT_EQ(j.at("tasks").size(), 4u);
  EXPECT_EQ(j.at("tasks")[0].at("signals")[0].at("mean_w").size(), 12u);
  EXPECT_EQ(j.at("tasks")[0].at("signals")[0].at("cov_w").size(), 12u);
}

TEST_F(ModelIo, NewerVersionIsRefusedNamingIt) {
  const core::InputError e = refusal(edited([](json& j) { j["version"] = 2; }));
  EXPECT_NE(std::string(e.what()).find("version 2"), std::string::npos) << e.what();
  EXPECT_EQ(e.file(), "model.json");
  const core::InputError e0 = refusal(edited([](json& j) { j["version"] = 0; }));
  EXPECT_NE(std::string(e0.what()).find("version"), std::string::npos) << e0.what();
}

TEST_F(ModelIo, WrongFormatTagIsRefused) {
  const core::InputError e = refusal(edited([](json& j) { j["format"] = "prescient.something_else"; }));
  EXPECT_NE(e.reason().find("prescient.task_library"), std::string::npos) << e.what();
  const core::InputError missing = refusal(edited([](json& j) { j.erase("format"); }));
  EXPECT_NE(missing.reason().find("not a prescient model file"), std::string::npos) << missing.what();
  EXPECT_NE(refusal("[1, 2, 3]").reason().find("not a prescient model file"), std::string::npos);
}

TEST_F(ModelIo, TruncatedJsonIsLocatedByLineAndColumn) {
  const std::string truncated = text_->substr(0, text_->size() / 2);
  const core::InputError e = refusal(truncated);
  EXPECT_GT(e.line(), 1);
  EXPECT_GT(e.column(), 0);
  // the parser stops at the end of the text: the last line of the truncated text
  const int lines = 1 + static_cast<int>(std::count(truncated.begin(), truncated.end(), '\n'));
  EXPECT_EQ(e.line(), lines) << e.what();
  EXPECT_NE(std::string(e.what()).find("model.json:" + std::to_string(e.line()) + ":"), std::string::npos) << e.what();
  // an error in the middle: a stray character on line 3
  std::string broken = *text_;
  std::size_t at = 0;
  for (int i = 0; i < 2; ++i) at = broken.find('\n', at) + 1;
  broken.insert(at, "#");
  const core::InputError mid = refusal(broken);
  EXPECT_EQ(mid.line(), 3) << mid.what();
  EXPECT_EQ(mid.column(), 1) << mid.what();
}

// edits of one field and the field path the error must name
struct FieldCase {
  const char* name;
  void (*edit)(json&);
  const char* field;
};

TEST_F(ModelIo, BadFieldsAreNamed) {
  const FieldCase cases[] = {
      {"missing mean", [](json& j) { j["tasks"][1]["signals"][2].erase("mean_w"); }, "tasks[1].signals[2].mean_w"},
      {"missing basis width", [](json& j) { j["basis"].erase("width"); }, "basis.width"},
      {"missing name", [](json& j) { j["tasks"][0].erase("name"); }, "tasks[0].name"},
      {"missing cov", [](json& j) { j["tasks"][3]["signals"][0].erase("cov_w"); }, "tasks[3].signals[0].cov_w"},
      {"string duration", [](json& j) { j["tasks"][0]["mean_duration_s"] = "long"; }, "tasks[0].mean_duration_s"},
      {"negative duration", [](json& j) { j["tasks"][2]["mean_duration_s"] = -1.0; }, "tasks[2].mean_duration_s"},
      {"short mean", [](json& j) { j["tasks"][0]["signals"][1]["mean_w"].erase(0); }, "tasks[0].signals[1].mean_w"},
      {"long mean", [](json& j) { j["tasks"][0]["signals"][1]["mean_w"].push_back(0.0); },
       "tasks[0].signals[1].mean_w"},
      {"string in mean", [](json& j) { j["tasks"][0]["signals"][1]["mean_w"][4] = "x"; }, "tasks[0].signals[1].mean_w"},
      {"missing cov row", [](json& j) { j["tasks"][1]["signals"][0]["cov_w"].erase(5); }, "tasks[1].signals[0].cov_w"},
      {"zero noise", [](json& j) { j["tasks"][0]["signals"][0]["obs_noise_var"] = 0.0; },
       "tasks[0].signals[0].obs_noise_var"},
      {"bad basis", [](json& j) { j["basis"]["n_basis"] = 1; }, "basis.n_basis"},
      {"empty alphas", [](json& j) { j["tasks"][0]["alphas"] = json::array(); }, "tasks[0].alphas"},
      {"other signals", [](json& j) { j["tasks"][2]["signals"][1]["name"] = "waist_z"; }, "tasks[2].signals"},
  };
  for (const FieldCase& c : cases) {
    const core::InputError e = refusal(edited(c.edit));
    EXPECT_NE(e.reason().find(std::string("'") + c.field + "'"), std::string::npos) << c.name << ": " << e.what();
  }
}

// issue 19: these loaded (K = 20.7 read as 20, n_demos = 1e12 cast to an int, speed factors of 0 or -1, two tasks
// of one name)
TEST_F(ModelIo, DimensionsCountsSpeedsAndNamesOutOfRangeAreRefusedNamingTheField) {
  const FieldCase cases[] = {
      {"fractional K", [](json& j) { j["basis"]["n_basis"] = 20.7; }, "basis.n_basis"},
      {"huge K", [](json& j) { j["basis"]["n_basis"] = 1e12; }, "basis.n_basis"},
      {"fractional n_demos", [](json& j) { j["tasks"][1]["n_demos"] = 6.5; }, "tasks[1].n_demos"},
      {"huge n_demos", [](json& j) { j["tasks"][1]["n_demos"] = 1e12; }, "tasks[1].n_demos"},
      {"zero n_demos", [](json& j) { j["tasks"][0]["n_demos"] = 0; }, "tasks[0].n_demos"},
      {"zero alpha", [](json& j) { j["tasks"][2]["alphas"][0] = 0.0; }, "tasks[2].alphas"},
      {"negative alpha", [](json& j) { j["tasks"][2]["alphas"][1] = -1.0; }, "tasks[2].alphas"},
      {"duplicated task", [](json& j) { j["tasks"][3]["name"] = j["tasks"][1]["name"]; }, "tasks[3].name"},
      {"duplicated signal", [](json& j) { j["tasks"][0]["signals"][1]["name"] = j["tasks"][0]["signals"][0]["name"]; },
       "tasks[0].signals[1].name"},
      {"a year long", [](json& j) { j["tasks"][0]["mean_duration_s"] = 3.2e7; }, "tasks[0].mean_duration_s"},
  };
  for (const FieldCase& c : cases) {
    const core::InputError e = refusal(edited(c.edit));
    EXPECT_EQ(e.file(), "model.json") << c.name;
    EXPECT_NE(e.reason().find(std::string("'") + c.field + "'"), std::string::npos) << c.name << ": " << e.what();
  }
}

TEST_F(ModelIo, TopLevelAndCovarianceRowFieldsAreNamed) {
  // the field is in the message (see ExactPathsOfTopLevelAndCovarianceRowFields for the exact spelling)
  const core::InputError tasks = refusal(edited([](json& j) { j.erase("tasks"); }));
  EXPECT_NE(tasks.reason().find("tasks'"), std::string::npos) << tasks.what();
  EXPECT_NE(tasks.reason().find("missing"), std::string::npos) << tasks.what();
  const core::InputError version = refusal(edited([](json& j) { j.erase("version"); }));
  EXPECT_NE(version.reason().find("version'"), std::string::npos) << version.what();
  const core::InputError row = refusal(edited([](json& j) { j["tasks"][1]["signals"][0]["cov_w"][5].erase(0); }));
  EXPECT_NE(row.reason().find("'tasks[1].signals[0].cov_w[5]"), std::string::npos) << row.what();
  EXPECT_NE(row.reason().find("expected an array of 12 numbers"), std::string::npos) << row.what();
}

TEST_F(ModelIo, ExactPathsOfTopLevelAndCovarianceRowFields) {
  const core::InputError tasks = refusal(edited([](json& j) { j.erase("tasks"); }));
  EXPECT_NE(tasks.reason().find("'tasks'"), std::string::npos) << tasks.what();
  const core::InputError row = refusal(edited([](json& j) { j["tasks"][1]["signals"][0]["cov_w"][5].erase(0); }));
  EXPECT_NE(row.reason().find("'tasks[1].signals[0].cov_w[5]'"), std::string::npos) << row.what();
}

TEST_F(ModelIo, NonFiniteNumbersAreRefusedNamingTheField) {
  // JSON has no NaN literal; an overflowing literal is the non-finite number a file can hold
  std::string text = *text_;
  const std::string key = "\"mean_duration_s\": ";
  std::size_t at = text.find(key) + key.size();
  text.replace(at, text.find_first_of(",\n", at) - at, "1e999");
  core::InputError e = refusal(text);
  // the parser itself refuses the literal: the error names the key before it and its line and column
  EXPECT_NE(e.reason().find("'mean_duration_s'"), std::string::npos) << e.what();
  EXPECT_NE(e.reason().find("finite"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')));
  EXPECT_GT(e.column(), 0);

  text = *text_;
  const std::string mean_key = "\"mean_w\": [\n";
  at = text.find(mean_key) + mean_key.size();
  const std::size_t end = text.find_first_of(",\n", at);
  text.replace(at, end - at, "-1e999");
  e = refusal(text);
  EXPECT_NE(e.reason().find("'mean_w'"), std::string::npos) << e.what();
  EXPECT_NE(e.reason().find("is not finite"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')));
}

TEST_F(ModelIo, CovarianceThatIsNotPsdIsRefusedNamingIt) {
  // symmetric, with a negative eigenvalue
  const core::InputError e = refusal(edited([](json& j) {
    json& cov = j["tasks"][2]["signals"][1]["cov_w"];
    for (std::size_t r = 0; r < cov.size(); ++r) cov[r][r] = -1.0;
  }));
  EXPECT_NE(e.reason().find("'tasks[2].signals[1].cov_w'"), std::string::npos) << e.what();
  EXPECT_NE(e.reason().find("positive semi-definite"), std::string::npos) << e.what();
  // asymmetric
  const core::InputError asym = refusal(edited([](json& j) { j["tasks"][0]["signals"][0]["cov_w"][0][3] = 5.0; }));
  EXPECT_NE(asym.reason().find("'tasks[0].signals[0].cov_w'"), std::string::npos) << asym.what();
}

TEST_F(ModelIo, MissingFileIsAnInputError) {
  TempFolder folder;
  const std::filesystem::path file = folder.path() / "absent.json";
  try {
    load_library(file);
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_NE(e.reason().find("cannot open"), std::string::npos);
  }
  // and a file on disk with a bad version names that file
  std::ofstream(folder.path() / "v2.json") << edited([](json& j) { j["version"] = 2; });
  try {
    load_library(folder.path() / "v2.json");
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), (folder.path() / "v2.json").string());
  }
}

}  // namespace
}  // namespace prescient::promp
