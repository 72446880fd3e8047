// runtime/demo_report.cpp: the demo's report — report.json's entries of each dataset and of the fault run, and
// report.html: the shipped template data/demo/report.html.in with its placeholders filled by the rows below.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

#include "demo_parts.hpp"
#include "prescient/core/error.hpp"

namespace prescient::runtime {

namespace fs = std::filesystem;

namespace demo_detail {
namespace {

using Json = nlohmann::json;

// ------------------------------------------------------------------------------------------------ helpers

Json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return Json();
  try {
    return Json::parse(in);
  } catch (const std::exception&) {
    return Json();
  }
}

std::string esc(const std::string& in) {
  std::string o;
  for (char c : in) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

double num_of(const Json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return core::kNaN;
  return j[key].get<double>();
}

std::string check(bool ok) { return ok ? "<b style='color:#2ca02c'>yes</b>" : "<b style='color:#d62728'>no</b>"; }

// the names of every "@NAME@" of a text
std::vector<std::string> placeholders(const std::string& text) {
  std::vector<std::string> names;
  for (std::size_t at = text.find('@'); at != std::string::npos; at = text.find('@', at + 1)) {
    const std::size_t end = text.find('@', at + 1);
    if (end == std::string::npos) break;
    const std::string name = text.substr(at + 1, end - at - 1);
    const bool word = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
      return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    });
    if (!word) continue;
    names.push_back(name);
    at = end;
  }
  return names;
}

// ------------------------------------------------------------------------------------------------ report.html

// the placeholders of report.html.in, each filled by one function below
const std::vector<std::string>& report_placeholders() {
  static const std::vector<std::string> names = {
      "ROUND_TRIP_S", "TAU_F_S",    "SIGMA_S", "TAU_B_DELAY_S", "JITTER_BUFFER_S", "WALL_MIN", "RIGHT_HAND_ROWS",
      "SUMMARY_FIGURE", "DATASETS", "ROBOT_ROWS", "JITTER_ROWS", "LATENCY", "FAULT"};
  return names;
}

// the right hand per dataset, live beside offline
std::string right_hand_rows(const Json& summary) {
  std::ostringstream h;
  for (const Json& d : summary["datasets"]) {
    const double ra = num_of(d, "ratio_after"), ora = num_of(d, "offline_ratio_after");
    const double rra = num_of(d, "reference_ratio_after");
    // a live figure against its offline counterpart: the relative difference, and whether it is within 20 %
    const auto agreement_cell = [&](const char* live, const char* offline) {
      const double a = num_of(d, live) / num_of(d, offline) - 1.0;
      return (a >= 0 ? "+" : "") + fixed(100.0 * a, 0) + " % " + check(std::abs(a) <= 0.2);
    };
    const auto f2 = [&](const char* key) { return fixed(num_of(d, key), 2); };
    h << "<tr><td>" << esc(d.value("title", "")) << "</td><td>" << d.value("motions", 0) << "</td><td>"
      << f2("compensated_all_cm") << "</td><td>" << f2("delayed_all_cm") << "</td><td>" << f2("ratio_all") << "</td><td>"
      << f2("compensated_after_cm") << "</td><td>" << f2("delayed_after_cm") << "</td><td><b>" << fixed(ra, 2)
      << "</b></td><td>" << check(ra <= 1.0 / 3.0) << "</td><td>" << fixed(rra, 2) << " ("
      << f2("reference_compensated_after_cm") << " / " << f2("reference_delayed_after_cm") << ")</td><td>"
      << fixed(ora, 2) << " (" << f2("offline_compensated_after_cm") << " / " << f2("offline_delayed_after_cm")
      << ")</td><td>" << agreement_cell("reference_compensated_after_cm", "offline_compensated_after_cm") << "</td><td>"
      << f2("offline_robot_ratio_after") << " (" << f2("offline_robot_compensated_after_cm") << " / "
      << f2("offline_robot_delayed_after_cm") << ")</td><td>"
      << agreement_cell("compensated_after_cm", "offline_robot_compensated_after_cm") << "</td><td>" << f2("ideal_cm")
      << "</td></tr>\n";
  }
  return h.str();
}

std::string image(const Json& j, const char* key) {
  return j.contains(key) ? "<p><img src='" + j[key].get<std::string>() + "'></p>\n" : std::string();
}

// per dataset: every signal's errors, the Fig. 6 plot, the operator's view of both sessions
std::string dataset_sections(const Json& summary) {
  std::ostringstream h;
  for (const Json& d : summary["datasets"]) {
    h << "<h2>" << esc(d.value("title", "")) << "</h2>\n<table><tr><th>signal</th><th>compensated all</th><th>delayed all</th>"
         "<th>compensated after</th><th>delayed after</th></tr>\n";
    for (const Json& s : d["signals"]) {
      const std::string name = s.value("signal", "");
      const bool cm = name.find("hand") != std::string::npos || name.find("com") != std::string::npos || name == "waist_z";
      h << "<tr><td>" << esc(name) << (cm ? " [cm]" : "") << "</td>";
      for (const char* key : {"compensated_all", "delayed_all", "compensated_after", "delayed_after"})
        h << "<td>" << fixed(num_of(s, key), 2) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n" << image(d, "fig6");
    for (const char* cond : {"compensated", "delayed"}) {
      const std::string video = d.value("name", "") + "/" + cond + "/operator_view.webm";
      h << "<p>Operator view, " << cond << " (the operator's pose next to the robot's head and external cameras as "
           "they arrived): <br><video controls preload='metadata' src='" << video << "'></video></p>\n";
    }
  }
  return h.str();
}

// one row of a table per session: every dataset's two, then the fault run's
template <typename Row>
std::string session_rows(const Json& summary, const Row& row) {
  std::string rows;
  for (const Json& d : summary["datasets"])
    for (const char* cond : {"compensated", "delayed"}) rows += row(d.value("name", "") + " " + cond, d["sessions"][cond]);
  if (summary.contains("fault")) rows += row("fault run", summary["fault"]);
  return rows;
}

// the robot's 100 Hz loop: ticks, deadline misses, the stages' p99, rendering, falls
std::string robot_row(const std::string& name, const Json& session) {
  const Json& r = session["robot"];
  if (!r.is_object()) return {};
  const double rate = num_of(r, "deadline_miss_rate");
  auto p = [&](const char* key, const char* q) { return r.contains(key) ? 1e3 * num_of(r[key], q) : core::kNaN; };
  std::ostringstream h;
  h << "<tr><td>" << esc(name) << "</td><td>" << r.value("ticks", 0) << "</td><td>" << r.value("deadline_misses", 0)
    << "</td><td>" << fixed(100.0 * rate, 3) << " %</td><td>" << check(rate < 0.001) << "</td><td>"
    << fixed(p("tick_work_s", "p99"), 2) << "</td><td>" << fixed(p("tick_late_s", "p99"), 2)
    << "</td><td>" << fixed(p("predictor_step_s", "p99"), 2) << "</td><td>" << r.value("frames_rendered", 0)
    << "</td><td>" << fixed(p("render_s", "p50"), 1) << "</td><td>"
    << (r.value("falls", 0) > 0 ? "fell " + std::to_string(r.value("falls", 0)) + "x (reset to home)" : std::string("no"))
    << "</td></tr>\n";
  return h.str();
}

// the operator's jitter buffer: its added latency must not creep (a stale clock mapping under skew drifts it by the
// skew times the session's length); a creep over the session above a fifth of d fails
std::string jitter_row(const std::string& label, const Json& session) {
  const Json& op = session.contains("operator") ? session["operator"] : Json();
  if (!op.is_object() || !op.contains("jitter_buffer")) return {};
  const Json& jb = op["jitter_buffer"];
  const double d = num_of(jb, "length_s"), trend = num_of(jb, "added_trend");
  const double elapsed = session.contains("robot") ? num_of(session["robot"], "elapsed_s") : core::kNaN;
  const double creep = trend * elapsed;
  std::ostringstream h;
  h << "<tr><td>" << esc(label) << "</td><td>" << fixed(1e3 * d, 0) << "</td><td>"
    << fixed(1e3 * num_of(jb, "added_latency_mean_s"), 1) << " &plusmn; "
    << fixed(1e3 * num_of(jb, "added_latency_std_s"), 1) << "</td><td>" << fixed(6e4 * trend, 3)
    << "</td><td>" << fixed(1e3 * creep, 2) << "</td><td>" << check(std::abs(creep) < 0.2 * d) << "</td><td>"
    << jb.value("late", 0) << "</td></tr>\n";
  return h.str();
}

// latency per stage of the first dataset's compensated session, its jitter buffer and clock sync
std::string latency_section(const Json& summary) {
  if (summary["datasets"].empty()) return {};
  const Json& op = summary["datasets"][0]["sessions"]["compensated"]["operator"];
  if (!op.is_object() || !op.contains("latency_s")) return {};
  std::ostringstream h;
  h << "<h2>Latency per stage (" << esc(summary["datasets"][0].value("title", "")) << ", compensated)</h2>\n"
       "<table><tr><th>stage</th><th>count</th><th>mean [ms]</th><th>p50 [ms]</th><th>p95 [ms]</th><th>max [ms]</th></tr>\n";
  for (const auto& [stage, v] : op["latency_s"].items()) {
    h << "<tr><td>" << esc(stage) << "</td><td>" << v.value("count", 0) << "</td>";
    for (const char* key : {"mean", "p50", "p95", "max"}) h << "<td>" << fixed(1e3 * num_of(v, key), 2) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (op.contains("jitter_buffer")) h << "<p>Jitter buffer: <code>" << esc(op["jitter_buffer"].dump()) << "</code></p>\n";
  if (op.contains("clock_sync")) h << "<p>Clock sync: <code>" << esc(op["clock_sync"].dump()) << "</code></p>\n";
  return h.str();
}

// the fault run's checks: standing, no non-finite reference executed, every forged packet rejected
std::string fault_section(const Json& summary) {
  if (!summary.contains("fault")) return {};
  const Json& f = summary["fault"];
  const Json& robot = f["robot"];
  std::ostringstream h;
  const auto row = [&](const std::string& name, const std::string& value, const std::string& ok) {
    h << "<tr><td>" << name << "</td><td>" << value << "</td><td>" << ok << "</td></tr>\n";
  };
  const auto code = [&](const char* key) { return "<code>" + esc(robot.value(key, Json()).dump()) + "</code>"; };
  h << "<h2>Fault run</h2>\n<p>Relay: 20 % forward loss, 300 ms jitter, a 3 s outage in the middle, forged packets "
       "(HMAC under random keys). </p><table><tr><th>check</th><th>value</th><th>ok</th></tr>\n";
  const bool standing = f.value("standing", false);
  row("robot standing at the end", standing ? "standing" : "fell", check(standing));
  row("non-finite references executed", std::to_string(f.value("non_finite_commands", 0ull)),
      check(f.value("non_finite_commands", 1ull) == 0));
  const std::uint64_t sent = f.value("forged_sent", 0ull);
  row("forged packets sent / rejected", std::to_string(sent) + " / " + std::to_string(f.value("forged_rejected", 0ull)),
      check(sent > 0 && sent == f.value("forged_rejected", 1ull)));
  if (robot.is_object()) {
    row("safety (time per state)", code("safety_time_s"), "");
    row("safety counters", code("safety"), "");
    row("commands rejected", code("commands_rejected"), "");
  }
  if (f["relay"].is_object() && f["relay"].contains("forward"))
    row("relay, forward", "<code>" + esc(f["relay"]["forward"].dump()) + "</code>", "");
  h << "</table>\n<p><video controls preload='metadata' src='fault/operator_view.webm'></video></p>\n";
  return h.str();
}

// the median after-transition error's motion (Fig. 6 style: a typical one), 0 when none has an after window
int median_motion(const SessionMetrics& m) {
  std::vector<std::pair<double, int>> v;
  for (int k = 0; k < static_cast<int>(m.per_motion_after.size()); ++k)
    if (std::isfinite(m.per_motion_after[static_cast<std::size_t>(k)]))
      v.push_back({m.per_motion_after[static_cast<std::size_t>(k)], k});
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2].second;
}

// a file of data_dir/demo, whole; core::InputError naming it when it is missing, unreadable or empty
std::string read_shipped(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path.string(), "cannot read this file of the demo's report (shipped in data/demo)");
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().empty()) throw core::InputError(path.string(), "the demo's report file is empty");
  return text.str();
}

}  // namespace

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void write_text(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    if (!f) throw core::InputError(tmp.string(), "cannot write");
  }
  fs::rename(tmp, path);
}

std::string fill_template(const std::string& text, const std::vector<std::pair<std::string, std::string>>& values,
                          const std::string& file) {
  const std::map<std::string, std::string> value(values.begin(), values.end());
  const std::vector<std::string> used = placeholders(text);
  for (const std::string& name : used)
    if (!value.count(name)) throw core::InputError(file, "unknown placeholder @" + name + "@ in the template");
  for (const auto& [name, v] : values)
    if (std::find(used.begin(), used.end(), name) == used.end())
      throw core::InputError(file, "the template has no @" + name + "@ (the report would lose it)");
  std::string out;
  std::size_t from = 0;
  for (const std::string& name : used) {
    const std::string token = "@" + name + "@";
    const std::size_t at = text.find(token, from);
    out.append(text, from, at - from);
    out += value.at(name);
    from = at + token.size();
    // a line of its own: the value brings its newlines
    const bool line_start = at == 0 || text[at - 1] == '\n';
    if (line_start && from < text.size() && text[from] == '\n') ++from;
  }
  out.append(text, from, std::string::npos);
  return out;
}

DemoFiles load_demo_files(const fs::path& data_dir) {
  const fs::path dir = data_dir / "demo";
  DemoFiles files{read_shipped(dir / "report.html.in"), read_shipped(dir / "session_plot.py"),
                  read_shipped(dir / "summary_plot.py")};
  // the template's placeholders are checked now, not when the report is written at the end of the run
  std::vector<std::pair<std::string, std::string>> empty;
  for (const std::string& name : report_placeholders()) empty.emplace_back(name, "");
  fill_template(files.report_template, empty, (dir / "report.html.in").string());
  return files;
}

std::string html_report(const std::string& report_template, const Json& summary) {
  const Json& link = summary["link"];
  const std::vector<std::pair<std::string, std::string>> values = {
      {"ROUND_TRIP_S", fixed(num_of(summary, "round_trip_s"), 2)},
      {"TAU_F_S", fixed(num_of(link, "tau_f_s"), 3)},
      {"SIGMA_S", fixed(num_of(link, "sigma_s"), 3)},
      {"TAU_B_DELAY_S", fixed(num_of(link, "tau_b_delay_s"), 3)},
      {"JITTER_BUFFER_S", fixed(num_of(link, "jitter_buffer_s"), 3)},
      {"WALL_MIN", fixed(num_of(summary, "wall_s") / 60.0, 1)},
      {"RIGHT_HAND_ROWS", right_hand_rows(summary)},
      {"SUMMARY_FIGURE", image(summary, "fig7")},
      {"DATASETS", dataset_sections(summary)},
      {"ROBOT_ROWS", session_rows(summary, robot_row)},
      {"JITTER_ROWS", session_rows(summary, jitter_row)},
      {"LATENCY", latency_section(summary)},
      {"FAULT", fault_section(summary)}};
  return fill_template(report_template, values, "report.html.in");
}

Json dataset_json(const DatasetRun& d, const DatasetResults& r, const fs::path& dir) {
  Json dj;
  dj["name"] = d.name;
  dj["title"] = d.title;
  dj["motions"] = static_cast<int>(d.test.size());
  dj["train_motions"] = static_cast<int>(d.train.size());
  auto cm = [](double v) { return std::isfinite(v) ? Json(100.0 * v) : Json(nullptr); };
  auto ratio = [](double a, double b) { return std::isfinite(a / b) ? Json(a / b) : Json(nullptr); };
  // the right hand's four figures under a key prefix: compensated / delayed, all ticks / after the transition, ratios
  const auto put = [&](const std::string& prefix, const RightHandErrors& e) {
    dj[prefix + "compensated_all_cm"] = cm(e.compensated_all);
    dj[prefix + "compensated_after_cm"] = cm(e.compensated_after);
    dj[prefix + "delayed_all_cm"] = cm(e.delayed_all);
    dj[prefix + "delayed_after_cm"] = cm(e.delayed_after);
    dj[prefix + "ratio_all"] = ratio(e.compensated_all, e.delayed_all);
    dj[prefix + "ratio_after"] = ratio(e.compensated_after, e.delayed_after);
  };
  put("", right_hand(r.compensated, r.delayed));
  put("reference_", right_hand(r.compensated_ref, r.delayed_ref));
  put("offline_", r.offline);
  put("offline_robot_", r.offline_robot);
  dj["ideal_cm"] = cm(r.ideal.value("right_hand_m", core::kNaN));
  dj["ideal"] = r.ideal;
  dj["motions_after"] = r.compensated.motions_after;
  const SessionMetrics& mc = r.compensated;
  Json per_signal = Json::array();
  for (std::size_t s = 0; s < mc.signals.size(); ++s)
    per_signal.push_back({{"signal", mc.signals[s]},
                          {"compensated_all", cm(mc.all[s])}, {"delayed_all", cm(metric(r.delayed, mc.signals[s], false))},
                          {"compensated_after", cm(mc.after[s])}, {"delayed_after", cm(metric(r.delayed, mc.signals[s], true))}});
  dj["signals"] = per_signal;
  for (const char* cond : {"compensated", "delayed"}) {
    Json& session = dj["sessions"][cond];
    session["robot"] = read_json(dir / cond / "robot_report.json");
    session["relay"] = read_json(dir / cond / "relay_report.json");
    session["operator"] = read_json(dir / cond / "operator_summary.json");
    // the video's own stage: each frame from the robot's physics step to the operator's display
    const Json view = read_json(dir / cond / "operator_view.json");
    Json& op = session["operator"];
    if (op.is_object() && op.contains("latency_s") && view.is_object() && view.contains("capture_to_shown_s"))
      op["latency_s"]["video_frame_capture_to_shown"] = view["capture_to_shown_s"];
  }
  return dj;
}

Json session_plot_json(const DatasetRun& d, const SessionMetrics& compensated, const fs::path& dir) {
  const int example = median_motion(compensated);
  Json plot;
  plot["compensated"] = (dir / "compensated" / "operator_log.csv").string();
  plot["delayed"] = (dir / "delayed" / "operator_log.csv").string();
  plot["motion"] = example;
  const auto k = static_cast<std::size_t>(example);
  const double te = k < compensated.transition_end_s.size() ? compensated.transition_end_s[k] : core::kNaN;
  if (std::isfinite(te)) plot["transition_end_s"] = te;
  plot["title"] = d.title + ", motion " + d.test[k].task + "/" + d.test[k].id + ": what the operator did and saw";
  return plot;
}

Json fault_json(int operator_exit, const fs::path& dir) {
  Json fj;
  fj["operator_exit"] = operator_exit;
  fj["robot"] = read_json(dir / "robot_report.json");
  fj["relay"] = read_json(dir / "relay_report.json");
  fj["operator"] = read_json(dir / "operator_summary.json");
  const std::uint64_t forged = fj["relay"].contains("forward") ? fj["relay"]["forward"].value("forged", 0ull) : 0ull;
  const std::uint64_t rejected =
      fj["robot"].contains("commands_rejected") ? fj["robot"]["commands_rejected"].value("bad_hmac", 0ull) : 0ull;
  fj["forged_sent"] = forged;
  fj["forged_rejected"] = rejected;
  fj["standing"] = fj["robot"].is_object() && !fj["robot"].value("fell", true);
  fj["non_finite_commands"] = fj["robot"].is_object() ? fj["robot"].value("non_finite_commands", 0ull) : 0ull;
  return fj;
}

}  // namespace demo_detail

}  // namespace prescient::runtime
