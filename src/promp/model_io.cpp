// promp/model_io.cpp: reading and writing the versioned task-library model file.
#include "prescient/promp/model_io.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "prescient/core/file.hpp"
#include "prescient/core/error.hpp"

namespace prescient::promp {
namespace {

using nlohmann::json;

// the most demonstrations a task is learned from (the paper's: 7 to 50)
constexpr int kMaxDemos = 1'000'000;
// the speed factors a model may hold: a demonstration 100 times faster or slower than the mean
constexpr double kMinAlpha = 0.01;
constexpr double kMaxAlpha = 100.0;

json vector_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// the line and column (1-based) of a byte offset in a text
std::pair<int, int> locate(const std::string& text, std::size_t byte) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, column = 1;
    else ++column;
  }
  return {line, column};
}

struct Reader {
  const std::string& source;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw core::InputError(source, "model field '" + where + "': " + what);
  }
  static std::string join(const std::string& where, const char* key) {
    return where.empty() ? std::string(key) : where + "." + key;
  }
  const json& field(const json& j, const char* key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key)) fail(join(where, key), "missing");
    return j.at(key);
  }
  double number(const json& j, const char* key, const std::string& where) const {
    const json& v = field(j, key, where);
    if (!v.is_number()) fail(join(where, key), "not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(join(where, key), "not finite");
    return d;
  }
  // an integer within [lo, hi]: a dimension or a count, checked before anything is sized by it
  int integer(const json& j, const char* key, const std::string& where, int lo, int hi) const {
    const double d = number(j, key, where);
    if (d != std::floor(d)) fail(join(where, key), "not an integer: " + json(d).dump());
    if (!(d >= lo && d <= hi))
      fail(join(where, key), json(d).dump() + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(d);
  }
  std::string string(const json& j, const char* key, const std::string& where) const {
    const json& v = field(j, key, where);
    if (!v.is_string()) fail(join(where, key), "not a string");
    return v.get<std::string>();
  }
  Eigen::VectorXd vector(const json& j, const char* key, const std::string& where, Eigen::Index size) const {
    return array(field(j, key, where), join(where, key), size);
  }
  // a JSON array of `size` finite numbers, named `name` in errors
  Eigen::VectorXd array(const json& v, const std::string& name, Eigen::Index size) const {
    if (!v.is_array() || static_cast<Eigen::Index>(v.size()) != size)
      fail(name, "expected an array of " + std::to_string(size) + " numbers");
    Eigen::VectorXd out(size);
    for (Eigen::Index i = 0; i < size; ++i) {
      const json& x = v[static_cast<std::size_t>(i)];
      if (!x.is_number()) fail(name, "element " + std::to_string(i) + " is not a number");
      out(i) = x.get<double>();
      if (!std::isfinite(out(i))) fail(name, "element " + std::to_string(i) + " is not finite");
    }
    return out;
  }
};

}  // namespace

std::string to_json(const TaskLibrary& library) {
  json root;
  root["format"] = kModelFormat;
  root["version"] = kModelVersion;
  root["basis"] = {{"n_basis", library.options.basis.n_basis}, {"width", library.options.basis.width}};
  root["train_options"] = {{"obs_noise_rel", library.options.obs_noise_rel},
                           {"obs_noise_min", library.options.obs_noise_min},
                           {"onset_speed", library.options.onset_speed},
                           {"onset_displacement", library.options.onset_displacement},
                           {"onset_window_s", library.options.onset_window_s},
                           {"onset_backdate", library.options.onset_backdate},
                           {"onset_backdate_window_s", library.options.onset_backdate_window_s}};
  json tasks = json::array();
  for (const TaskModel& t : library.tasks) {
    json task;
    task["name"] = t.name;
    task["mean_duration_s"] = t.mean_duration_s;
    task["alphas"] = t.alphas;
    task["n_demos"] = t.n_demos;
    task["onset_delay_s"] = t.onset_delay_s;
    json signals = json::array();
    for (std::size_t s = 0; s < t.signals.size(); ++s) {
      const ProMP& p = t.promps[s];
      json cov = json::array();
      for (Eigen::Index r = 0; r < p.cov_w.rows(); ++r) cov.push_back(vector_json(p.cov_w.row(r).transpose()));
      signals.push_back({{"name", t.signals[s]},
                         {"unit", t.units[s]},
                         {"obs_noise_var", p.obs_noise_var},
                         {"mean_w", vector_json(p.mean_w)},
                         {"cov_w", cov}});
    }
    task["signals"] = signals;
    tasks.push_back(task);
  }
  root["tasks"] = tasks;
  return root.dump(1) + "\n";
}

TaskLibrary from_json(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    const auto [line, column] = locate(text, e.byte > 0 ? e.byte - 1 : 0);
    throw core::InputError(source, line, column, "not valid JSON (corrupt or truncated model file)");
  } catch (const json::out_of_range& e) {
    // a number too large for a double (1e999), the only way JSON text can hold a non-finite value: locate the
    // literal the parser names, and the key before it
    const std::string what = e.what();
    const auto q1 = what.find('\''), q2 = what.rfind('\'');
    const std::string literal = q1 != std::string::npos && q2 > q1 ? what.substr(q1 + 1, q2 - q1 - 1) : "";
    const std::size_t at = literal.empty() ? std::string::npos : text.find(literal);
    if (at == std::string::npos) throw core::InputError(source, std::string("not a valid model file: ") + e.what());
    const auto [line, column] = locate(text, at);
    std::string key;
    const std::size_t colon = text.rfind("\":", at);
    if (colon != std::string::npos) {
      const std::size_t open = text.rfind('"', colon - 1);
      if (open != std::string::npos) key = text.substr(open + 1, colon - open - 1);
    }
    throw core::InputError(source, line, column,
                           "model field '" + key + "': the number " + literal + " is not finite (overflows a double)");
  } catch (const json::exception& e) {
    throw core::InputError(source, std::string("not a valid model file: ") + e.what());
  }
  const Reader in{source};
  if (!root.is_object() || !root.contains("format") || root["format"] != kModelFormat)
    throw core::InputError(source, std::string("not a prescient model file (expected \"format\": \"") + kModelFormat + "\")");
  const double version = in.number(root, "version", "");
  if (version > kModelVersion)
    throw core::InputError(source, "model file version " + std::to_string(static_cast<int>(version)) +
                                       " is newer than this build reads (" + std::to_string(kModelVersion) +
                                       "); update prescient or retrain");
  if (version < 1) throw core::InputError(source, "unknown model file version");
  TaskLibrary library;
  const json& basis = in.field(root, "basis", "");
  library.options.basis.n_basis = in.integer(basis, "n_basis", "basis", 2, kMaxBasis);
  library.options.basis.width = in.number(basis, "width", "basis");
  if (!(library.options.basis.width > 0)) in.fail("basis.width", "must be > 0");
  // a model from before the displacement rule: its onset delays were learned with the speed rule
  library.options.onset_displacement = 0.0;
  if (root.contains("train_options")) {
    library.options.obs_noise_rel = in.number(root["train_options"], "obs_noise_rel", "train_options");
    library.options.obs_noise_min = in.number(root["train_options"], "obs_noise_min", "train_options");
    if (root["train_options"].contains("onset_speed"))
      library.options.onset_speed = in.number(root["train_options"], "onset_speed", "train_options");
    if (root["train_options"].contains("onset_displacement"))
      library.options.onset_displacement = in.number(root["train_options"], "onset_displacement", "train_options");
    if (root["train_options"].contains("onset_window_s"))
      library.options.onset_window_s = in.number(root["train_options"], "onset_window_s", "train_options");
    if (root["train_options"].contains("onset_backdate"))
      library.options.onset_backdate = in.number(root["train_options"], "onset_backdate", "train_options");
    if (root["train_options"].contains("onset_backdate_window_s"))
      library.options.onset_backdate_window_s =
          in.number(root["train_options"], "onset_backdate_window_s", "train_options");
  }
  const int k = library.options.basis.n_basis;
  const json& tasks = in.field(root, "tasks", "");
  if (!tasks.is_array() || tasks.empty()) in.fail("tasks", "expected a non-empty array");
  for (std::size_t ti = 0; ti < tasks.size(); ++ti) {
    const std::string where = "tasks[" + std::to_string(ti) + "]";
    const json& tj = tasks[ti];
    TaskModel task;
    task.name = in.string(tj, "name", where);
    task.mean_duration_s = in.number(tj, "mean_duration_s", where);
    if (!(task.mean_duration_s > 0 && task.mean_duration_s <= core::kMaxMotionDurationS))
      in.fail(where + ".mean_duration_s", "must be within (0, " + json(core::kMaxMotionDurationS).dump() + "] s");
    for (std::size_t other = 0; other < library.tasks.size(); ++other)
      if (library.tasks[other].name == task.name)
        in.fail(where + ".name", "'" + task.name + "' is also tasks[" + std::to_string(other) + "]'s");
    task.n_demos = in.integer(tj, "n_demos", where, 1, kMaxDemos);
    if (tj.contains("onset_delay_s")) task.onset_delay_s = in.number(tj, "onset_delay_s", where);
    const json& alphas = in.field(tj, "alphas", where);
    if (!alphas.is_array() || alphas.empty()) in.fail(where + ".alphas", "expected a non-empty array");
    task.alphas.resize(alphas.size());
    Eigen::Map<Eigen::VectorXd>(task.alphas.data(), static_cast<Eigen::Index>(alphas.size())) =
        in.vector(tj, "alphas", where, static_cast<Eigen::Index>(alphas.size()));
    // a speed factor T / T_i: a demonstration neither instantaneous nor standing still
    for (std::size_t i = 0; i < task.alphas.size(); ++i)
      if (!(task.alphas[i] >= kMinAlpha && task.alphas[i] <= kMaxAlpha))
        in.fail(where + ".alphas", "element " + std::to_string(i) + " is " + json(task.alphas[i]).dump() +
                                       ", outside [" + json(kMinAlpha).dump() + ", " + json(kMaxAlpha).dump() + "]");
    const json& signals = in.field(tj, "signals", where);
    if (!signals.is_array() || signals.empty()) in.fail(where + ".signals", "expected a non-empty array");
    for (std::size_t si = 0; si < signals.size(); ++si) {
      const std::string sw = where + ".signals[" + std::to_string(si) + "]";
      const json& sj = signals[si];
      task.signals.push_back(in.string(sj, "name", sw));
      for (std::size_t other = 0; other + 1 < task.signals.size(); ++other)
        if (task.signals[other] == task.signals.back())
          in.fail(sw + ".name", "'" + task.signals.back() + "' is also signals[" + std::to_string(other) + "]'s");
      task.units.push_back(in.string(sj, "unit", sw));
      ProMP p;
      p.basis = library.options.basis;
      p.n_demos = task.n_demos;
      p.obs_noise_var = in.number(sj, "obs_noise_var", sw);
      if (!(p.obs_noise_var > 0)) in.fail(sw + ".obs_noise_var", "must be > 0");
      p.mean_w = in.vector(sj, "mean_w", sw, k);
      const json& cov = in.field(sj, "cov_w", sw);
      if (!cov.is_array() || static_cast<int>(cov.size()) != k) in.fail(sw + ".cov_w", "expected K rows");
      p.cov_w.resize(k, k);
      for (int r = 0; r < k; ++r)
        p.cov_w.row(r) = in.array(cov[static_cast<std::size_t>(r)], sw + ".cov_w[" + std::to_string(r) + "]", k).transpose();
      try {
        factorize(p);
      } catch (const std::invalid_argument& e) {
        in.fail(sw + ".cov_w", e.what());
      }
      task.promps.push_back(std::move(p));
    }
    if (!library.tasks.empty() && task.signals != library.tasks.front().signals)
      in.fail(where + ".signals", "differ from those of the first task");
    library.tasks.push_back(std::move(task));
  }
  return library;
}

void save_library(const std::filesystem::path& path, const TaskLibrary& library) {
  core::write_file_atomic(path, to_json(library));
}

TaskLibrary load_library(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path.string(), "cannot open the model file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_json(buffer.str(), path.string());
}

}  // namespace prescient::promp
