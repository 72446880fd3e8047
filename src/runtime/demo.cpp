// runtime/demo.cpp: the end-to-end demo — sessions of three processes, the metrics of their logs, the report.
#include "prescient/runtime/demo.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "prescient/compensate/compensator.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/eval/compensation.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/promp/model_io.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/offline_robot.hpp"
#include "prescient/runtime/operator_node.hpp"
#include "prescient/runtime/process.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::runtime {

namespace fs = std::filesystem;

namespace {

using core::kNaN;

// ------------------------------------------------------------------------------------------------ the log file

// operator_log.csv as columns of numbers (the segment column as text)
struct LogTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> segment;
  int column(const std::string& name, const std::string& file) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) throw core::InputError(file, 1, 0, "the operator log has no column '" + name + "'");
    return static_cast<int>(it - columns.begin());
  }
  int find(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

LogTable read_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path, "cannot read the operator log");
  LogTable t;
  std::string line;
  if (!std::getline(in, line)) throw core::InputError(path, 1, 1, "empty operator log");
  t.columns = split(line);
  const int seg = t.column("segment", path);
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != t.columns.size())
      throw core::InputError(path, line_no, 1,
                             "expected " + std::to_string(t.columns.size()) + " cells, found " + std::to_string(cells.size()));
    std::vector<double> row(cells.size(), kNaN);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (static_cast<int>(c) == seg) continue;
      const std::string& s = cells[c];
      double v = 0.0;
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || p != s.data() + s.size()) {
        if (s == "nan" || s == "-nan") v = kNaN;
        else throw core::InputError(path, line_no, static_cast<int>(c) + 1, "not a number: '" + s + "'");
      }
      row[c] = v;
    }
    t.segment.push_back(cells[static_cast<std::size_t>(seg)]);
    t.rows.push_back(std::move(row));
  }
  return t;
}

// the error signals of a command layout: the hands as 3-D norms, then waist_z, com_x, com_y when present
struct ErrorSignal {
  std::string name;
  std::vector<std::string> parts;
};

std::vector<ErrorSignal> error_signals(const LogTable& t) {
  std::vector<ErrorSignal> out;
  for (const char* hand : {"right_hand", "left_hand"}) {
    ErrorSignal e{hand, {}};
    for (const char* axis : {"_x", "_y", "_z"}) {
      const std::string name = std::string(hand) + axis;
      if (t.find("op_" + name) >= 0 && t.find("seen_" + name) >= 0) e.parts.push_back(name);
    }
    if (e.parts.size() == 3) out.push_back(e);
  }
  for (const char* single : {"right_hand_x", "right_hand_y", "right_hand_z", "waist_z", "com_x", "com_y"})
    if (t.find(std::string("op_") + single) >= 0 && t.find(std::string("seen_") + single) >= 0)
      out.push_back({single, {single}});
  return out;
}

}  // namespace

SessionMetrics session_metrics(const std::string& path, const std::vector<double>& transition_end_in,
                               const std::string& seen_prefix) {
  const LogTable t = read_log(path);
  const int c_motion = t.column("motion", path), c_mt = t.column("motion_t_s", path), c_mode = t.column("mode", path);
  const std::vector<ErrorSignal> signals = error_signals(t);
  if (signals.empty()) throw core::InputError(path, 1, 0, "the operator log has no op_/seen_ pair of a known signal");
  SessionMetrics m;
  for (const ErrorSignal& e : signals) m.signals.push_back(e.name);
  int n_motions = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.segment[r] == "motion") n_motions = std::max(n_motions, static_cast<int>(t.rows[r][static_cast<std::size_t>(c_motion)]) + 1);
  m.motions = n_motions;
  m.rows = t.rows.size();
  // the transition's end per motion: the first played state of the motion sampled in kCompensated
  m.transition_end_s.assign(static_cast<std::size_t>(n_motions), kNaN);
  if (!transition_end_in.empty()) {
    for (int k = 0; k < n_motions && k < static_cast<int>(transition_end_in.size()); ++k)
      m.transition_end_s[static_cast<std::size_t>(k)] = transition_end_in[static_cast<std::size_t>(k)];
  } else {
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      if (t.segment[r] != "motion") continue;
      const auto k = static_cast<std::size_t>(t.rows[r][static_cast<std::size_t>(c_motion)]);
      const auto mode = static_cast<compensate::Mode>(static_cast<int>(t.rows[r][static_cast<std::size_t>(c_mode)]));
      if (mode == compensate::Mode::kCompensated && std::isnan(m.transition_end_s[k]))
        m.transition_end_s[k] = t.rows[r][static_cast<std::size_t>(c_mt)];
    }
  }
  // per motion, per signal: sums of squares over all and after
  const std::size_t ns = signals.size();
  std::vector<std::vector<double>> sum_all(static_cast<std::size_t>(n_motions), std::vector<double>(ns, 0.0)),
      sum_after = sum_all;
  std::vector<int> n_all(static_cast<std::size_t>(n_motions), 0), n_after(static_cast<std::size_t>(n_motions), 0);
  std::vector<std::vector<std::pair<int, int>>> cols(ns);
  for (std::size_t s = 0; s < ns; ++s)
    for (const std::string& p : signals[s].parts) cols[s].push_back({t.column("op_" + p, path), t.column(seen_prefix + p, path)});
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.segment[r] != "motion") continue;
    const std::vector<double>& row = t.rows[r];
    const auto k = static_cast<std::size_t>(row[static_cast<std::size_t>(c_motion)]);
    const double te = m.transition_end_s[k];
    const bool after = !std::isnan(te) && row[static_cast<std::size_t>(c_mt)] >= te;
    ++n_all[k];
    if (after) ++n_after[k];
    for (std::size_t s = 0; s < ns; ++s) {
      double sq = 0.0;
      for (const auto& [op, seen] : cols[s]) {
        const double d = row[static_cast<std::size_t>(op)] - row[static_cast<std::size_t>(seen)];
        sq += d * d;
      }
      sum_all[k][s] += sq;
      if (after) sum_after[k][s] += sq;
    }
  }
  m.all.assign(ns, 0.0);
  m.after.assign(ns, 0.0);
  std::vector<int> count_all(ns, 0), count_after(ns, 0);
  for (std::size_t k = 0; k < static_cast<std::size_t>(n_motions); ++k) {
    for (std::size_t s = 0; s < ns; ++s) {
      if (n_all[k] > 0) {
        m.all[s] += std::sqrt(sum_all[k][s] / n_all[k]);
        ++count_all[s];
      }
      if (n_after[k] > 0) {
        m.after[s] += std::sqrt(sum_after[k][s] / n_after[k]);
        ++count_after[s];
      }
    }
    m.per_motion_all.push_back(n_all[k] > 0 ? std::sqrt(sum_all[k][0] / n_all[k]) : kNaN);
    m.per_motion_after.push_back(n_after[k] > 0 ? std::sqrt(sum_after[k][0] / n_after[k]) : kNaN);
    if (n_after[k] > 0) ++m.motions_after;
  }
  for (std::size_t s = 0; s < ns; ++s) {
    m.all[s] = count_all[s] > 0 ? m.all[s] / count_all[s] : kNaN;
    m.after[s] = count_after[s] > 0 ? m.after[s] / count_after[s] : kNaN;
  }
  return m;
}

namespace {

// ------------------------------------------------------------------------------------------------ helpers

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nlohmann::json();
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nlohmann::json();
  }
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

nlohmann::json metrics_json(const SessionMetrics& m) {
  nlohmann::json j;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  for (std::size_t s = 0; s < m.signals.size(); ++s) j["signals"][m.signals[s]] = {{"all_m", num(m.all[s])}, {"after_m", num(m.after[s])}};
  nlohmann::json pa = nlohmann::json::array(), pall = nlohmann::json::array(), te = nlohmann::json::array();
  for (double v : m.per_motion_after) pa.push_back(num(v));
  for (double v : m.per_motion_all) pall.push_back(num(v));
  for (double v : m.transition_end_s) te.push_back(num(v));
  j["right_hand_per_motion_after_m"] = pa;
  j["right_hand_per_motion_all_m"] = pall;
  j["transition_end_s"] = te;
  j["motions"] = m.motions;
  j["motions_after"] = m.motions_after;
  j["rows"] = m.rows;
  return j;
}

double metric(const SessionMetrics& m, const std::string& signal, bool after) {
  for (std::size_t s = 0; s < m.signals.size(); ++s)
    if (m.signals[s] == signal) return after ? m.after[s] : m.all[s];
  return kNaN;
}

// a link setting of one session
struct LinkSettings {
  double tau_f_s = 0.75, sigma_s = 0.1, tau_b_s = 0.65, jitter_buffer_s = 0.1;
  double loss = 0.0;
  std::string outage;  // START:LEN
  double forge_rate_hz = 0.0;
  std::uint64_t seed = 1;
};

struct Session {
  std::string name;       // e.g. generated_compensated
  fs::path dir;
  fs::path library, motions;
  bool compensate = true;
  LinkSettings link;
  int max_motions = 0;
  double expected_s = 0.0;
};

// plays one session: relay, robot, operator; returns the operator's exit code (0: its outputs are there)
int run_session(const DemoConfig& cfg, const Session& s, const fs::path& key,
                const std::function<void(const std::string&)>& progress) {
  fs::create_directories(s.dir);
  const std::string exe = cfg.executable;
  const auto port = [&](int k) { return std::to_string(cfg.base_port + k); };
  const std::string lo = "127.0.0.1:";
  auto fmt = [](double v) {
    std::ostringstream o;
    o.precision(6);
    o << v;
    return o.str();
  };
  std::vector<std::string> relay = {"prescient", "relay", "--listen-op", lo + port(1), "--to-robot", lo + port(3),
                                    "--listen-robot", lo + port(2), "--to-op", lo + port(0), "--tau-f", fmt(s.link.tau_f_s),
                                    "--sigma", fmt(s.link.sigma_s), "--tau-b", fmt(s.link.tau_b_s), "--seed",
                                    std::to_string(s.link.seed), "--report", (s.dir / "relay_report.json").string(),
                                    "--quiet"};
  if (s.link.loss > 0.0) relay.insert(relay.end(), {"--loss", fmt(s.link.loss)});
  if (!s.link.outage.empty()) relay.insert(relay.end(), {"--outage", s.link.outage});
  if (s.link.forge_rate_hz > 0.0) relay.insert(relay.end(), {"--forge-rate", fmt(s.link.forge_rate_hz)});
  std::vector<std::string> robot = {"prescient", "robot", "--library", s.library.string(), "--key", key.string(),
                                    "--listen", lo + port(3), "--peer", lo + port(2), "--backward-delay",
                                    fmt(s.link.tau_b_s), "--jitter-buffer", fmt(s.link.jitter_buffer_s), "--out",
                                    s.dir.string()};
  if (!s.compensate) robot.push_back("--delayed");
  if (!cfg.video) robot.push_back("--no-render");
  std::vector<std::string> op = {"prescient", "operator", s.motions.string(), "--key-file", key.string(), "--listen",
                                 lo + port(0), "--relay", lo + port(1), "--jitter-buffer-s", fmt(s.link.jitter_buffer_s),
                                 "--backward-delay-s", fmt(s.link.tau_b_s), "--rest-before-s", "3", "--out",
                                 s.dir.string()};
  if (s.max_motions > 0) op.insert(op.end(), {"--max-motions", std::to_string(s.max_motions)});
  if (cfg.video) op.insert(op.end(), {"--video-out", (s.dir / "operator_view.webm").string()});

  ChildProcess relay_p(exe, relay, (s.dir / "relay.log").string());
  ChildProcess robot_p(exe, robot, (s.dir / "robot.log").string());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the robot loads its model and library
  ChildProcess op_p(exe, op, (s.dir / "operator.log").string());
  const auto start = std::chrono::steady_clock::now();
  int code = -1;
  const double limit_s = s.expected_s * 1.5 + 60.0;
  double next_note = 10.0;
  while (!op_p.wait(std::chrono::milliseconds(500), &code)) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t >= next_note) {
      next_note += 10.0;
      char line[160];
      std::snprintf(line, sizeof line, "  %s: %.0f / ~%.0f s", s.name.c_str(), t, s.expected_s);
      progress(line);
    }
    if (!robot_p.running() || !relay_p.running()) {
      progress("  " + s.name + ": the robot or the relay stopped early (see its log in " + s.dir.string() + ")");
      code = op_p.stop(std::chrono::milliseconds(3000));
      break;
    }
    if (t > limit_s) {
      progress("  " + s.name + ": the operator did not finish in time; stopping it");
      code = op_p.stop(std::chrono::milliseconds(3000));
      break;
    }
  }
  robot_p.stop(std::chrono::milliseconds(10000));
  relay_p.stop(std::chrono::milliseconds(5000));
  return code;
}

// the expected duration of a schedule (lead 3, per motion reposition 1.5 + rest 3 + T + rest 1.5, tail 3). The
// rest before a motion is 3 s, not the operator's default 1.5: the compensator takes 2 s of rest to end a motion
// before its phase 1 (CompensatorConfig::motion_end_rest_s), and a repositioning between tasks must be over before
// the next motion's onset, as each motion of the offline replay starts from rest
double expected_duration(const std::vector<core::Motion>& motions, int max_motions) {
  double t = 3.0 + 3.0;
  int k = 0;
  for (const core::Motion& m : motions) {
    if (max_motions > 0 && k++ >= max_motions) break;
    t += 6.0 + m.trajectory.duration_s();
  }
  return t;
}

// writes motions as plain CSV files under dir/<task>/<id>.csv (io::load_dataset reads them back)
void write_motions(const std::vector<core::Motion>& motions, const fs::path& dir) {
  fs::remove_all(dir);
  for (const core::Motion& m : motions) {
    fs::create_directories(dir / m.task);
    io::write_csv(dir / m.task / (m.id + ".csv"), m.trajectory);
  }
}

std::vector<core::Motion> first_per_task(const std::vector<core::Motion>& motions, int per_task, int max_total) {
  std::map<std::string, int> count;
  std::vector<core::Motion> out;
  for (const core::Motion& m : motions) {
    if (max_total > 0 && static_cast<int>(out.size()) >= max_total) break;
    if (per_task <= 0 || count[m.task]++ < per_task) out.push_back(m);
  }
  return out;
}

// the robot's tracking without any delay: simulate every test motion
nlohmann::json ideal_tracking(const std::vector<core::Motion>& test) {
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model());
  double r = 0.0, l = 0.0;
  int n = 0;
  bool fell = false;
  for (const core::Motion& m : test) {
    wbc::SimulationOptions o;
    const wbc::SimulationReport rep = wbc::simulate(m.trajectory, plant, controller, o);
    r += rep.right_hand_rms_m;
    l += rep.left_hand_rms_m;
    fell = fell || rep.fell;
    ++n;
  }
  return {{"right_hand_m", n ? r / n : kNaN}, {"left_hand_m", n ? l / n : kNaN}, {"motions", n}, {"fell", fell}};
}

struct DatasetRun {
  std::string name, title;
  std::vector<core::Motion> train, test;
};

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

constexpr const char* kSessionPlotScript = R"PY(
import csv, json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = json.load(open(sys.argv[1]))
def load(path):
    rows = list(csv.DictReader(open(path)))
    return rows
comp, dela = load(d["compensated"]), load(d["delayed"])
k = d["motion"]
axes_names = ["x", "y", "z"]
fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
for i, a in enumerate(axes_names):
    ax = axes[i]
    for rows, label, color, key in [(comp, "operator (now)", "k", "op_"), (comp, "seen, compensated", "#1f77b4", "seen_"),
                                    (dela, "seen, not compensated", "#7f7f7f", "seen_")]:
        t = [float(r["motion_t_s"]) for r in rows if r["motion"] == str(k) or r["motion"] == "%d.0" % k or (r["motion"].split(".")[0] == str(k))]
        y = [100 * float(r[key + "right_hand_" + a]) for r in rows if r["motion"].split(".")[0] == str(k)]
        ax.plot(t[:len(y)], y, color=color, lw=1.6 if key == "op_" else 1.3, label=label)
    te = d.get("transition_end_s")
    if te is not None: ax.axvline(te, color="#2ca02c", ls=":", lw=1)
    ax.set_ylabel("right hand %s [cm]" % a); ax.grid(alpha=0.3)
axes[0].legend(fontsize=8, loc="best")
axes[0].set_title(d["title"])
axes[-1].set_xlabel("motion time at the operator [s]")
fig.tight_layout(); fig.savefig(sys.argv[2], dpi=110)
)PY";

constexpr const char* kSummaryPlotScript = R"PY(
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
d = json.load(open(sys.argv[1]))
ds = d["datasets"]
fig, axes = plt.subplots(1, len(ds), figsize=(5.6 * len(ds), 4.6), squeeze=False)
for ax, x in zip(axes[0], ds):
    labels = ["all", "after transition"]
    f = lambda v: float("nan") if v is None else v
    pair = lambda key: [f(x.get(key + "_all_cm")), f(x.get(key + "_after_cm"))]
    # like for like: the live robot's measured states beside the offline replay on the robot, then the offline
    # replay on the references (what the robot was asked)
    bars = [("delayed", "#7f7f7f", "not compensated (live, measured)"),
            ("compensated", "#1f77b4", "compensated (live, measured)"),
            ("offline_robot_delayed", "#a9a9a9", "not compensated (offline, on the robot)"),
            ("offline_robot_compensated", "#6baed6", "compensated (offline, on the robot)"),
            ("offline_delayed", "#d9d9d9", "not compensated (offline, references)"),
            ("offline_compensated", "#c6dbef", "compensated (offline, references)")]
    pos = np.arange(2)
    w = 0.13
    for k, (key, color, label) in enumerate(bars):
        ax.bar(pos + (k - 2.5) * w, pair(key), w, color=color, label=label)
    ax.axhline(f(x.get("ideal_cm")), color="k", ls="--", lw=1, label="robot tracking, no delay")
    ax.set_xticks(pos); ax.set_xticklabels(labels)
    ax.set_ylabel("right-hand error, operator vs seen [cm]")
    ax.set_title("%s\n%d motions, %.2f s round trip" % (x["title"], x["motions"], d["round_trip_s"]), fontsize=10)
    ax.grid(alpha=0.3, axis="y")
handles, names = axes[0][0].get_legend_handles_labels()  # the line first, then the six bars
order = [1, 3, 5, 0, 2, 4, 6]  # two columns: not compensated (and the tracking line), compensated
fig.legend([handles[i] for i in order], [names[i] for i in order], loc="lower center", ncol=2, fontsize=7,
           frameon=False)
fig.tight_layout(rect=(0, 0.16, 1, 1)); fig.savefig(sys.argv[2], dpi=110)
)PY";


// ------------------------------------------------------------------------------------------------ the report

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

double num_of(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

std::string check(bool ok) { return ok ? "<b style='color:#2ca02c'>yes</b>" : "<b style='color:#d62728'>no</b>"; }

std::string html_report(const nlohmann::json& summary) {
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset='utf-8'><title>prescient demo report</title><style>"
       "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse;"
       "margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}th{background:#f3f3f3}"
       "td:first-child,th:first-child{text-align:left}img,video{max-width:100%}code{background:#f3f3f3;padding:1px 4px}"
       "</style></head><body>\n";
  h << "<h1>prescient: the whole system on a real link</h1>\n";
  const nlohmann::json& link = summary["link"];
  h << "<p>Three processes per session on loopback UDP (<code>prescient operator</code>, <code>prescient relay</code>, "
       "<code>prescient robot</code>), HMAC-SHA256 on every packet. Mean round trip <b>"
    << fixed(num_of(summary, "round_trip_s"), 2) << " s</b>: forward &tau;<sub>f</sub> = " << fixed(num_of(link, "tau_f_s"), 3)
    << " s + N(0, " << fixed(num_of(link, "sigma_s"), 3) << " s), backward &tau;<sub>b,D</sub> = "
    << fixed(num_of(link, "tau_b_delay_s"), 3) << " s + jitter buffer d = " << fixed(num_of(link, "jitter_buffer_s"), 3)
    << " s. Errors: at every state the operator's jitter buffer plays out, the operator's own command now against "
       "the robot's measured signal in that state (the states that really arrived). \"After\": from the compensated "
       "run's end of transition in each motion (the same window for the delayed run). Wall time "
    << fixed(num_of(summary, "wall_s") / 60.0, 1) << " min.</p>\n";

  h << "<h2>Right hand: what the operator does vs what the operator sees</h2>\n<table><tr><th>dataset</th><th>motions</th>"
       "<th>compensated all [cm]</th><th>delayed all [cm]</th><th>ratio</th><th>compensated after [cm]</th>"
       "<th>delayed after [cm]</th><th>ratio after</th><th>&le; 1/3</th><th>live reference ratio after [cm / cm]</th>"
       "<th>offline ratio after (eval compensation) [cm / cm]</th>"
       "<th>live reference vs offline</th><th>offline on the robot ratio after (eval compensation --on-robot) [cm / cm]</th>"
       "<th>measured vs offline on the robot</th><th>robot tracking, no delay [cm]</th></tr>\n";
  for (const nlohmann::json& d : summary["datasets"]) {
    const double ra = num_of(d, "ratio_after"), ora = num_of(d, "offline_ratio_after");
    const double rra = num_of(d, "reference_ratio_after");
    // a live figure against its offline counterpart: the relative difference, and whether it is within 20 %
    const auto agreement_cell = [&](const char* live, const char* offline) {
      const double a = num_of(d, live) / num_of(d, offline) - 1.0;
      return (a >= 0 ? "+" : "") + fixed(100.0 * a, 0) + " % " + check(std::abs(a) <= 0.2);
    };
    h << "<tr><td>" << esc(d.value("title", "")) << "</td><td>" << d.value("motions", 0) << "</td><td>"
      << fixed(num_of(d, "compensated_all_cm"), 2) << "</td><td>" << fixed(num_of(d, "delayed_all_cm"), 2) << "</td><td>"
      << fixed(num_of(d, "ratio_all"), 2) << "</td><td>" << fixed(num_of(d, "compensated_after_cm"), 2) << "</td><td>"
      << fixed(num_of(d, "delayed_after_cm"), 2) << "</td><td><b>" << fixed(ra, 2) << "</b></td><td>" << check(ra <= 1.0 / 3.0)
      << "</td><td>" << fixed(rra, 2) << " (" << fixed(num_of(d, "reference_compensated_after_cm"), 2) << " / "
      << fixed(num_of(d, "reference_delayed_after_cm"), 2) << ")</td><td>" << fixed(ora, 2) << " (" << fixed(num_of(d, "offline_compensated_after_cm"), 2) << " / "
      << fixed(num_of(d, "offline_delayed_after_cm"), 2) << ")</td><td>"
      << agreement_cell("reference_compensated_after_cm", "offline_compensated_after_cm") << "</td><td>"
      << fixed(num_of(d, "offline_robot_ratio_after"), 2) << " (" << fixed(num_of(d, "offline_robot_compensated_after_cm"), 2)
      << " / " << fixed(num_of(d, "offline_robot_delayed_after_cm"), 2) << ")</td><td>"
      << agreement_cell("compensated_after_cm", "offline_robot_compensated_after_cm") << "</td><td>"
      << fixed(num_of(d, "ideal_cm"), 2) << "</td></tr>\n";
  }
  h << "</table>\n";
  if (summary.contains("fig7")) h << "<p><img src='" << summary["fig7"].get<std::string>() << "'></p>\n";

  for (const nlohmann::json& d : summary["datasets"]) {
    h << "<h2>" << esc(d.value("title", "")) << "</h2>\n<table><tr><th>signal</th><th>compensated all</th><th>delayed all</th>"
         "<th>compensated after</th><th>delayed after</th></tr>\n";
    for (const nlohmann::json& s : d["signals"]) {
      const std::string name = s.value("signal", "");
      const bool cm = name.find("hand") != std::string::npos || name.find("com") != std::string::npos || name == "waist_z";
      h << "<tr><td>" << esc(name) << (cm ? " [cm]" : "") << "</td><td>" << fixed(num_of(s, "compensated_all"), 2) << "</td><td>"
        << fixed(num_of(s, "delayed_all"), 2) << "</td><td>" << fixed(num_of(s, "compensated_after"), 2) << "</td><td>"
        << fixed(num_of(s, "delayed_after"), 2) << "</td></tr>\n";
    }
    h << "</table>\n";
    if (d.contains("fig6")) h << "<p><img src='" << d["fig6"].get<std::string>() << "'></p>\n";
    for (const char* cond : {"compensated", "delayed"}) {
      const std::string video = d.value("name", "") + "/" + cond + "/operator_view.webm";
      h << "<p>Operator view, " << cond << " (the operator's pose next to the robot's head and external cameras as "
           "they arrived): <br><video controls preload='metadata' src='" << video << "'></video></p>\n";
    }
  }

  h << "<h2>The robot's 100 Hz loop and the link, per session</h2>\n<table><tr><th>session</th><th>ticks</th>"
       "<th>deadline misses</th><th>rate</th><th>&lt; 0.1 %</th><th>tick work p99 [ms]</th><th>tick start late p99 [ms]</th>"
       "<th>predictor step p99 [ms]</th><th>frames rendered</th><th>render p50 [ms]</th><th>falls</th></tr>\n";
  auto robot_row = [&](const std::string& name, const nlohmann::json& r) {
    if (!r.is_object()) return;
    const double rate = num_of(r, "deadline_miss_rate");
    auto p = [&](const char* key, const char* q) { return r.contains(key) ? 1e3 * num_of(r[key], q) : kNaN; };
    h << "<tr><td>" << esc(name) << "</td><td>" << r.value("ticks", 0) << "</td><td>" << r.value("deadline_misses", 0)
      << "</td><td>" << fixed(100.0 * rate, 3) << " %</td><td>" << check(rate < 0.001) << "</td><td>"
      << fixed(p("tick_work_s", "p99"), 2) << "</td><td>" << fixed(p("tick_late_s", "p99"), 2) << "</td><td>"
      << fixed(p("predictor_step_s", "p99"), 2) << "</td><td>" << r.value("frames_rendered", 0) << "</td><td>"
      << fixed(p("render_s", "p50"), 1) << "</td><td>"
      << (r.value("falls", 0) > 0 ? "fell " + std::to_string(r.value("falls", 0)) + "x (reset to home)" : std::string("no"))
      << "</td></tr>\n";
  };
  for (const nlohmann::json& d : summary["datasets"])
    for (const char* cond : {"compensated", "delayed"})
      robot_row(d.value("name", "") + " " + cond, d["sessions"][cond]["robot"]);
  if (summary.contains("fault")) robot_row("fault run", summary["fault"]["robot"]);
  h << "</table>\n";

  // the operator's jitter buffer per session: its added latency must not creep (a stale clock mapping under skew
  // drifts it by the skew times the session's length); a creep over the session above a fifth of d fails
  h << "<h2>Jitter buffer (operator side, fixed length d)</h2>\n<table><tr><th>session</th><th>d [ms]</th>"
       "<th>added latency mean &plusmn; std [ms]</th><th>trend [ms/min]</th><th>creep over the session [ms]</th>"
       "<th>no creep (&lt; d/5)</th><th>late states</th></tr>\n";
  const auto jitter_row = [&](const std::string& label, const nlohmann::json& session) {
    const nlohmann::json& op = session.contains("operator") ? session["operator"] : nlohmann::json();
    if (!op.is_object() || !op.contains("jitter_buffer")) return;
    const nlohmann::json& jb = op["jitter_buffer"];
    const double d = num_of(jb, "length_s"), trend = num_of(jb, "added_trend");
    const double elapsed = session.contains("robot") ? num_of(session["robot"], "elapsed_s") : kNaN;
    const double creep = trend * elapsed;
    h << "<tr><td>" << esc(label) << "</td><td>" << fixed(1e3 * d, 0) << "</td><td>"
      << fixed(1e3 * num_of(jb, "added_latency_mean_s"), 1) << " &plusmn; " << fixed(1e3 * num_of(jb, "added_latency_std_s"), 1)
      << "</td><td>" << fixed(6e4 * trend, 3) << "</td><td>" << fixed(1e3 * creep, 2) << "</td><td>"
      << check(std::abs(creep) < 0.2 * d) << "</td><td>" << jb.value("late", 0) << "</td></tr>\n";
  };
  for (const nlohmann::json& d : summary["datasets"])
    for (const char* cond : {"compensated", "delayed"}) jitter_row(d.value("name", "") + " " + cond, d["sessions"][cond]);
  if (summary.contains("fault")) jitter_row("fault run", summary["fault"]);
  h << "</table>\n";

  // latency per stage of the first dataset's compensated session
  if (!summary["datasets"].empty()) {
    const nlohmann::json& op = summary["datasets"][0]["sessions"]["compensated"]["operator"];
    if (op.is_object() && op.contains("latency_s")) {
      h << "<h2>Latency per stage (" << esc(summary["datasets"][0].value("title", "")) << ", compensated)</h2>\n"
           "<table><tr><th>stage</th><th>count</th><th>mean [ms]</th><th>p50 [ms]</th><th>p95 [ms]</th><th>max [ms]</th></tr>\n";
      for (const auto& [stage, v] : op["latency_s"].items()) {
        h << "<tr><td>" << esc(stage) << "</td><td>" << v.value("count", 0) << "</td><td>" << fixed(1e3 * num_of(v, "mean"), 2)
          << "</td><td>" << fixed(1e3 * num_of(v, "p50"), 2) << "</td><td>" << fixed(1e3 * num_of(v, "p95"), 2) << "</td><td>"
          << fixed(1e3 * num_of(v, "max"), 2) << "</td></tr>\n";
      }
      h << "</table>\n";
      if (op.contains("jitter_buffer")) {
        const nlohmann::json& jb = op["jitter_buffer"];
        h << "<p>Jitter buffer: <code>" << esc(jb.dump()) << "</code></p>\n";
      }
      if (op.contains("clock_sync")) h << "<p>Clock sync: <code>" << esc(op["clock_sync"].dump()) << "</code></p>\n";
    }
  }

  if (summary.contains("fault")) {
    const nlohmann::json& f = summary["fault"];
    const nlohmann::json& robot = f["robot"];
    h << "<h2>Fault run</h2>\n<p>Relay: 20 % forward loss, 300 ms jitter, a 3 s outage in the middle, forged packets "
         "(HMAC under random keys). </p><table><tr><th>check</th><th>value</th><th>ok</th></tr>\n";
    h << "<tr><td>robot standing at the end</td><td>" << (f.value("standing", false) ? "standing" : "fell") << "</td><td>"
      << check(f.value("standing", false)) << "</td></tr>\n";
    h << "<tr><td>non-finite references executed</td><td>" << f.value("non_finite_commands", 0ull) << "</td><td>"
      << check(f.value("non_finite_commands", 1ull) == 0) << "</td></tr>\n";
    h << "<tr><td>forged packets sent / rejected</td><td>" << f.value("forged_sent", 0ull) << " / " << f.value("forged_rejected", 0ull)
      << "</td><td>" << check(f.value("forged_sent", 0ull) > 0 && f.value("forged_sent", 0ull) == f.value("forged_rejected", 1ull))
      << "</td></tr>\n";
    if (robot.is_object()) {
      h << "<tr><td>safety (time per state)</td><td><code>" << esc(robot.value("safety_time_s", nlohmann::json()).dump())
        << "</code></td><td></td></tr>\n<tr><td>safety counters</td><td><code>" << esc(robot.value("safety", nlohmann::json()).dump())
        << "</code></td><td></td></tr>\n<tr><td>commands rejected</td><td><code>"
        << esc(robot.value("commands_rejected", nlohmann::json()).dump()) << "</code></td><td></td></tr>\n";
    }
    if (f["relay"].is_object() && f["relay"].contains("forward"))
      h << "<tr><td>relay, forward</td><td><code>" << esc(f["relay"]["forward"].dump()) << "</code></td><td></td></tr>\n";
    h << "</table>\n<p><video controls preload='metadata' src='fault/operator_view.webm'></video></p>\n";
  }
  h << "<p>Everything above comes from <code>report.json</code> in this folder; each session's folder holds the "
       "operator's log (<code>operator_log.csv</code>), the robot's (<code>robot_log.csv</code>) and every "
       "process's report and console output.</p></body></html>\n";
  return h.str();
}

}  // namespace

nlohmann::json run_demo(const DemoConfig& cfg_in, const std::function<void(const std::string&)>& progress) {
  DemoConfig cfg = cfg_in;
  if (cfg.executable.empty()) cfg.executable = self_executable();
  if (cfg.data_dir.empty()) cfg.data_dir = PRESCIENT_DATA_DIR;
  if (!(cfg.round_trip_s > 2 * cfg.jitter_buffer_s) || cfg.round_trip_s > 20.0)
    throw core::InputError("--round-trip", "the round trip must exceed twice the jitter buffer and be at most 20 s");
  const fs::path out = cfg.out_dir;
  fs::create_directories(out);
  const auto wall0 = std::chrono::steady_clock::now();

  // the link: tau_f,D = tau / 2, sigma = 2/15 tau_f,D (S6), tau_b = tau_b,D + d = tau / 2
  LinkSettings link;
  link.tau_f_s = cfg.round_trip_s / 2.0;
  link.sigma_s = cfg.forward_jitter_s >= 0.0 ? cfg.forward_jitter_s : 2.0 / 15.0 * link.tau_f_s;
  link.jitter_buffer_s = cfg.jitter_buffer_s;
  link.tau_b_s = cfg.round_trip_s / 2.0 - cfg.jitter_buffer_s;
  link.seed = cfg.seed;

  // the pre-shared key of every session: 32 random bytes
  const fs::path key = out / "link.key";
  {
    std::random_device rd;
    std::ofstream f(key, std::ios::binary);
    for (int i = 0; i < 32; ++i) f.put(static_cast<char>(rd() & 0xFF));
  }

  // the datasets
  std::vector<DatasetRun> datasets;
  if (cfg.generated) {
    DatasetRun d{"generated", "generated Multiple tasks", {}, {}};
    d.train = io::load_dataset(fs::path(cfg.data_dir) / "generated/multiple_tasks/train/robot");
    d.test = first_per_task(select_motions(io::load_dataset(fs::path(cfg.data_dir) / "generated/multiple_tasks/test/robot"),
                                           cfg.generated_motions, 0),
                            cfg.max_motions_per_task, cfg.max_motions);
    datasets.push_back(std::move(d));
  }
  if (cfg.putaside) {
    const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
    std::vector<core::Motion> all = retarget::load_retargeted_dataset(model, fs::path(cfg.data_dir) / "putaside_box");
    DatasetRun d{"putaside", "PutasideBox (real, retargeted)", {}, {}};
    for (core::Motion& m : all) {
      if (std::find(cfg.putaside_train.begin(), cfg.putaside_train.end(), m.id) != cfg.putaside_train.end()) d.train.push_back(m);
      else if (std::find(cfg.putaside_test.begin(), cfg.putaside_test.end(), m.id) != cfg.putaside_test.end()) d.test.push_back(m);
    }
    d.test = first_per_task(d.test, cfg.max_motions_per_task, cfg.max_motions);
    if (d.train.empty() || d.test.empty()) throw core::InputError("putaside_box", "the train/test split selects no recording");
    datasets.push_back(std::move(d));
  }

  nlohmann::json summary;
  summary["round_trip_s"] = cfg.round_trip_s;
  summary["link"] = {{"tau_f_s", link.tau_f_s}, {"sigma_s", link.sigma_s}, {"tau_b_delay_s", link.tau_b_s},
                     {"jitter_buffer_s", link.jitter_buffer_s}};
  summary["datasets"] = nlohmann::json::array();
  int step = 0;
  const int steps = static_cast<int>(datasets.size()) * 2 + (cfg.fault ? 1 : 0);

  for (const DatasetRun& d : datasets) {
    const fs::path dir = out / d.name;
    fs::create_directories(dir);
    progress("[" + d.name + "] training the task library on " + std::to_string(d.train.size()) + " motions");
    const promp::TaskLibrary library = promp::train(d.train, promp::TrainOptions{});
    promp::save_library(dir / "library.json", library);
    write_motions(d.test, dir / "test");
    // what the operator plays must be what the library knows: the same columns in the same order
    if (d.test.front().trajectory.names != library.tasks.front().signals)
      throw core::InputError(d.name, "the test motions' signals differ from the library's");

    progress("[" + d.name + "] offline replay of the same motions (eval compensation) and the robot's own tracking");
    eval::CompensationOptions offline_options;
    offline_options.round_trips_s = {cfg.round_trip_s};
    offline_options.table_jitter_std_s = link.sigma_s;
    offline_options.seed = cfg.seed;
    // the right hand's errors of an offline report: compensated all, delayed all, compensated after, delayed after
    const auto right_hand = [](const eval::CompensationReport& report) {
      std::array<double, 4> e{kNaN, kNaN, kNaN, kNaN};
      for (const eval::CompensationRecord& r : report.records) {
        if (r.signal != "right_hand") continue;
        e[r.with_transition ? 0 : 2] = r.compensated_error;
        e[r.with_transition ? 1 : 3] = r.delayed_error;
      }
      return e;
    };
    const auto [off_c_all, off_d_all, off_c_after, off_d_after] =
        right_hand(eval::evaluate_compensation(d.train, d.test, offline_options));
    // and with the robot in the loop (eval compensation --on-robot): the measured states' offline counterpart
    offline_options.on_robot = robot_in_the_loop(false);
    const auto [rob_c_all, rob_d_all, rob_c_after, rob_d_after] =
        right_hand(eval::evaluate_compensation(d.train, d.test, offline_options));
    const nlohmann::json ideal = ideal_tracking(d.test);

    std::map<std::string, SessionMetrics> metrics;
    std::vector<double> transition_end;
    for (const bool compensated : {true, false}) {
      Session s;
      s.name = d.name + (compensated ? "_compensated" : "_delayed");
      s.dir = dir / (compensated ? "compensated" : "delayed");
      s.library = dir / "library.json";
      s.motions = dir / "test";
      s.compensate = compensated;
      s.link = link;
      s.expected_s = expected_duration(d.test, 0);
      progress("[" + std::to_string(++step) + "/" + std::to_string(steps) + "] " + s.name + ": " +
               std::to_string(d.test.size()) + " motions through the link, about " + fixed(s.expected_s, 0) + " s");
      const int code = run_session(cfg, s, key, progress);
      if (code != 0)
        throw std::runtime_error("the operator of " + s.name + " exited with " + std::to_string(code) + " (see " +
                                 (s.dir / "operator.log").string() + ")");
      const SessionMetrics m = session_metrics((s.dir / "operator_log.csv").string(), transition_end);
      if (compensated) transition_end = m.transition_end_s;
      metrics[compensated ? "compensated" : "delayed"] = m;
      // the same on the reference the arrived state says the robot was tracking: the offline replay's quantity
      metrics[compensated ? "compensated_ref" : "delayed_ref"] =
          session_metrics((s.dir / "operator_log.csv").string(), transition_end, "ref_");
      write_text(s.dir / "metrics.json", metrics_json(m).dump(2) + "\n");
    }
    const SessionMetrics& mc = metrics["compensated"];
    const SessionMetrics& md = metrics["delayed"];
    nlohmann::json dj;
    dj["name"] = d.name;
    dj["title"] = d.title;
    dj["motions"] = static_cast<int>(d.test.size());
    dj["train_motions"] = static_cast<int>(d.train.size());
    auto cm = [](double v) { return std::isfinite(v) ? nlohmann::json(100.0 * v) : nlohmann::json(nullptr); };
    auto ratio = [](double a, double b) { return std::isfinite(a / b) ? nlohmann::json(a / b) : nlohmann::json(nullptr); };
    // the right hand's four figures under a key prefix: compensated / delayed, all ticks / after the transition, ratios
    const auto put = [&](const std::string& prefix, double c_all, double d_all, double c_after, double d_after) {
      dj[prefix + "compensated_all_cm"] = cm(c_all);
      dj[prefix + "compensated_after_cm"] = cm(c_after);
      dj[prefix + "delayed_all_cm"] = cm(d_all);
      dj[prefix + "delayed_after_cm"] = cm(d_after);
      dj[prefix + "ratio_all"] = ratio(c_all, d_all);
      dj[prefix + "ratio_after"] = ratio(c_after, d_after);
    };
    const auto right_hand_of = [&](const SessionMetrics& c, const SessionMetrics& dl) {
      return std::array<double, 4>{metric(c, "right_hand", false), metric(dl, "right_hand", false),
                                   metric(c, "right_hand", true), metric(dl, "right_hand", true)};
    };
    const std::array<double, 4> measured = right_hand_of(mc, md);
    const std::array<double, 4> arrived = right_hand_of(metrics["compensated_ref"], metrics["delayed_ref"]);
    put("", measured[0], measured[1], measured[2], measured[3]);
    put("reference_", arrived[0], arrived[1], arrived[2], arrived[3]);
    put("offline_", off_c_all, off_d_all, off_c_after, off_d_after);
    put("offline_robot_", rob_c_all, rob_d_all, rob_c_after, rob_d_after);
    dj["ideal_cm"] = cm(ideal.value("right_hand_m", kNaN));
    dj["ideal"] = ideal;
    dj["motions_after"] = mc.motions_after;
    nlohmann::json per_signal = nlohmann::json::array();
    for (std::size_t s = 0; s < mc.signals.size(); ++s)
      per_signal.push_back({{"signal", mc.signals[s]},
                            {"compensated_all", cm(mc.all[s])}, {"delayed_all", cm(metric(md, mc.signals[s], false))},
                            {"compensated_after", cm(mc.after[s])}, {"delayed_after", cm(metric(md, mc.signals[s], true))}});
    dj["signals"] = per_signal;
    for (const char* cond : {"compensated", "delayed"}) {
      dj["sessions"][cond]["robot"] = read_json(dir / cond / "robot_report.json");
      dj["sessions"][cond]["relay"] = read_json(dir / cond / "relay_report.json");
      dj["sessions"][cond]["operator"] = read_json(dir / cond / "operator_summary.json");
      // the video's own stage: each frame from the robot's physics step to the operator's display
      const nlohmann::json view = read_json(dir / cond / "operator_view.json");
      nlohmann::json& op = dj["sessions"][cond]["operator"];
      if (op.is_object() && op.contains("latency_s") && view.is_object() && view.contains("capture_to_shown_s"))
        op["latency_s"]["video_frame_capture_to_shown"] = view["capture_to_shown_s"];
    }
    // Fig. 6 style: the motion with the median after-transition error
    int example = 0;
    {
      std::vector<std::pair<double, int>> v;
      for (int k = 0; k < static_cast<int>(mc.per_motion_after.size()); ++k)
        if (std::isfinite(mc.per_motion_after[static_cast<std::size_t>(k)])) v.push_back({mc.per_motion_after[static_cast<std::size_t>(k)], k});
      if (!v.empty()) {
        std::sort(v.begin(), v.end());
        example = v[v.size() / 2].second;
      }
    }
    nlohmann::json plot;
    plot["compensated"] = (dir / "compensated" / "operator_log.csv").string();
    plot["delayed"] = (dir / "delayed" / "operator_log.csv").string();
    plot["motion"] = example;
    const double te = example < static_cast<int>(mc.transition_end_s.size()) ? mc.transition_end_s[static_cast<std::size_t>(example)] : kNaN;
    if (std::isfinite(te)) plot["transition_end_s"] = te;
    plot["title"] = d.title + ", motion " + d.test[static_cast<std::size_t>(example)].task + "/" +
                    d.test[static_cast<std::size_t>(example)].id + ": what the operator did and saw";
    try {
      eval::run_plot_script(kSessionPlotScript, plot.dump(), out / (d.name + "_fig6.png"));
      dj["fig6"] = d.name + "_fig6.png";
    } catch (const std::exception& e) {
      progress(std::string("  (no Fig. 6 plot: ") + e.what() + ")");
    }
    summary["datasets"].push_back(dj);
  }

  if (cfg.fault && !datasets.empty()) {
    const DatasetRun& d = datasets.front();
    Session s;
    s.name = "fault";
    s.dir = out / "fault";
    s.library = out / d.name / "library.json";
    s.motions = out / d.name / "test";
    s.compensate = true;
    s.link = link;
    s.max_motions = std::min<int>(4, static_cast<int>(d.test.size()));
    s.expected_s = expected_duration(d.test, s.max_motions);
    s.link.loss = 0.2;
    s.link.sigma_s = 0.3;
    const double middle = s.expected_s / 2.0;
    s.link.outage = fixed(middle, 1) + ":3";
    s.link.forge_rate_hz = 1000.0 / std::max(1.0, s.expected_s - 2.0);
    progress("[" + std::to_string(++step) + "/" + std::to_string(steps) + "] fault run: 20 % loss, 300 ms jitter, a 3 s " +
             "outage at " + fixed(middle, 0) + " s, about 1000 forged packets, " + std::to_string(s.max_motions) + " motions");
    const int code = run_session(cfg, s, key, progress);
    nlohmann::json fj;
    fj["operator_exit"] = code;
    fj["robot"] = read_json(s.dir / "robot_report.json");
    fj["relay"] = read_json(s.dir / "relay_report.json");
    fj["operator"] = read_json(s.dir / "operator_summary.json");
    const std::uint64_t forged = fj["relay"].contains("forward") ? fj["relay"]["forward"].value("forged", 0ull) : 0ull;
    const std::uint64_t rejected = fj["robot"].contains("commands_rejected") ? fj["robot"]["commands_rejected"].value("bad_hmac", 0ull) : 0ull;
    fj["forged_sent"] = forged;
    fj["forged_rejected"] = rejected;
    fj["standing"] = fj["robot"].is_object() && !fj["robot"].value("fell", true);
    fj["non_finite_commands"] = fj["robot"].is_object() ? fj["robot"].value("non_finite_commands", 0ull) : 0ull;
    summary["fault"] = fj;
  }

  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  try {
    eval::run_plot_script(kSummaryPlotScript, summary.dump(), out / "fig7_summary.png");
    summary["fig7"] = "fig7_summary.png";
  } catch (const std::exception& e) {
    progress(std::string("  (no summary plot: ") + e.what() + ")");
  }
  write_text(out / "report.json", summary.dump(2) + "\n");
  write_text(out / "report.html", html_report(summary));
  return summary;
}

}  // namespace prescient::runtime
