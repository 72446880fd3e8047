// runtime/demo.cpp: the end-to-end demo as a script of steps — the datasets, per dataset the library, the offline
// experiments and two live sessions of three processes, the fault run, the report (demo_report.cpp writes it,
// demo_metrics.cpp reads the operator logs).
#include "prescient/runtime/demo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

#include "demo_parts.hpp"
#include "prescient/core/error.hpp"
#include "prescient/eval/compensation.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/promp/model_io.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/offline_robot.hpp"
#include "prescient/runtime/operator_node.hpp"
#include "prescient/runtime/process.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::runtime {

namespace fs = std::filesystem;

namespace demo_detail {
namespace {

// ------------------------------------------------------------------------------------------------ sessions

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

// the steps' numbering in the progress lines: "[k/n] "
struct StepCounter {
  int done = 0, total = 0;
  std::string next() { return "[" + std::to_string(++done) + "/" + std::to_string(total) + "] "; }
};

std::string arg(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

// the three processes' command lines (ports base .. base + 3: operator, relay operator side, relay robot side, robot)
struct SessionCommands {
  std::vector<std::string> relay, robot, op;
};

SessionCommands session_commands(const DemoConfig& cfg, const Session& s, const fs::path& key) {
  const auto at = [&](int k) { return "127.0.0.1:" + std::to_string(cfg.base_port + k); };
  SessionCommands c;
  c.relay = {"prescient", "relay", "--listen-op", at(1), "--to-robot", at(3), "--listen-robot", at(2), "--to-op", at(0),
             "--tau-f", arg(s.link.tau_f_s), "--sigma", arg(s.link.sigma_s), "--tau-b", arg(s.link.tau_b_s), "--seed",
             std::to_string(s.link.seed), "--report", (s.dir / "relay_report.json").string(), "--quiet"};
  if (s.link.loss > 0.0) c.relay.insert(c.relay.end(), {"--loss", arg(s.link.loss)});
  if (!s.link.outage.empty()) c.relay.insert(c.relay.end(), {"--outage", s.link.outage});
  if (s.link.forge_rate_hz > 0.0) c.relay.insert(c.relay.end(), {"--forge-rate", arg(s.link.forge_rate_hz)});
  c.robot = {"prescient", "robot", "--library", s.library.string(), "--key", key.string(), "--listen", at(3), "--peer",
             at(2), "--backward-delay", arg(s.link.tau_b_s), "--jitter-buffer", arg(s.link.jitter_buffer_s), "--out",
             s.dir.string()};
  if (!s.compensate) c.robot.push_back("--delayed");
  if (!cfg.video) c.robot.push_back("--no-render");
  c.op = {"prescient", "operator", s.motions.string(), "--key-file", key.string(), "--listen", at(0), "--relay", at(1),
          "--jitter-buffer-s", arg(s.link.jitter_buffer_s), "--backward-delay-s", arg(s.link.tau_b_s), "--rest-before-s",
          "3", "--out", s.dir.string()};
  if (s.max_motions > 0) c.op.insert(c.op.end(), {"--max-motions", std::to_string(s.max_motions)});
  if (cfg.video) c.op.insert(c.op.end(), {"--video-out", (s.dir / "operator_view.webm").string()});
  return c;
}

// plays one session: relay, robot, operator; returns the operator's exit code (0: its outputs are there)
int run_session(const DemoConfig& cfg, const Session& s, const fs::path& key, const Progress& progress) {
  fs::create_directories(s.dir);
  const SessionCommands c = session_commands(cfg, s, key);
  ChildProcess relay_p(cfg.executable, c.relay, (s.dir / "relay.log").string());
  ChildProcess robot_p(cfg.executable, c.robot, (s.dir / "robot.log").string());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the robot loads its model and library
  ChildProcess op_p(cfg.executable, c.op, (s.dir / "operator.log").string());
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

// a session playing the test motions of d (dataset_dir/test, at most max_motions; 0: all) to its library
// (dataset_dir/library.json), its logs and reports in dir
Session dataset_session(std::string name, fs::path dir, const fs::path& dataset_dir, const DatasetRun& d,
                        bool compensate, const LinkSettings& link, int max_motions) {
  Session s;
  s.name = std::move(name);
  s.dir = std::move(dir);
  s.library = dataset_dir / "library.json";
  s.motions = dataset_dir / "test";
  s.compensate = compensate;
  s.link = link;
  s.max_motions = max_motions;
  s.expected_s = expected_duration(d.test, max_motions);
  return s;
}

// ------------------------------------------------------------------------------------------------ the datasets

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

// generated Multiple tasks: train/ -> test/ (robot space), the selected test motions
DatasetRun generated_dataset(const DemoConfig& cfg) {
  const fs::path base = fs::path(cfg.data_dir) / "generated/multiple_tasks";
  DatasetRun d{"generated", "generated Multiple tasks", {}, {}};
  d.train = io::load_dataset(base / "train/robot");
  d.test = first_per_task(select_motions(io::load_dataset(base / "test/robot"), cfg.generated_motions, 0),
                          cfg.max_motions_per_task, cfg.max_motions);
  return d;
}

// PutasideBox: the recordings retargeted, a fixed split by recording id
DatasetRun putaside_dataset(const DemoConfig& cfg) {
  const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
  std::vector<core::Motion> all = retarget::load_retargeted_dataset(model, fs::path(cfg.data_dir) / "putaside_box");
  const auto in = [](const std::vector<std::string>& ids, const std::string& id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  DatasetRun d{"putaside", "PutasideBox (real, retargeted)", {}, {}};
  for (core::Motion& m : all) {
    if (in(cfg.putaside_train, m.id)) d.train.push_back(m);
    else if (in(cfg.putaside_test, m.id)) d.test.push_back(m);
  }
  d.test = first_per_task(d.test, cfg.max_motions_per_task, cfg.max_motions);
  if (d.train.empty() || d.test.empty()) throw core::InputError("putaside_box", "the train/test split selects no recording");
  return d;
}

// trains the library and writes what the sessions read: dir/library.json, dir/test/<task>/<id>.csv
void prepare_dataset(const DatasetRun& d, const fs::path& dir, const Progress& progress) {
  fs::create_directories(dir);
  progress("[" + d.name + "] training the task library on " + std::to_string(d.train.size()) + " motions");
  const promp::TaskLibrary library = promp::train(d.train, promp::TrainOptions{});
  promp::save_library(dir / "library.json", library);
  write_motions(d.test, dir / "test");
  // what the operator plays must be what the library knows: the same columns in the same order
  if (d.test.front().trajectory.names != library.tasks.front().signals)
    throw core::InputError(d.name, "the test motions' signals differ from the library's");
}

// ------------------------------------------------------------------------------------------------ offline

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
  return {{"right_hand_m", n ? r / n : core::kNaN}, {"left_hand_m", n ? l / n : core::kNaN}, {"motions", n}, {"fell", fell}};
}

// the right hand's errors of an offline report
RightHandErrors offline_right_hand(const eval::CompensationReport& report) {
  RightHandErrors e;
  for (const eval::CompensationRecord& r : report.records) {
    if (r.signal != "right_hand") continue;
    (r.with_transition ? e.compensated_all : e.compensated_after) = r.compensated_error;
    (r.with_transition ? e.delayed_all : e.delayed_after) = r.delayed_error;
  }
  return e;
}

// what the live sessions must match: eval compensation on the same motions and delays, on the references and with
// the robot in the loop (--on-robot: the measured states' offline counterpart), and the robot's own tracking
void run_offline(const DemoConfig& cfg, const LinkSettings& link, const DatasetRun& d, DatasetResults& r,
                 const Progress& progress) {
  progress("[" + d.name + "] offline replay of the same motions (eval compensation) and the robot's own tracking");
  eval::CompensationOptions options;
  options.round_trips_s = {cfg.round_trip_s};
  options.table_jitter_std_s = link.sigma_s;
  options.seed = cfg.seed;
  r.offline = offline_right_hand(eval::evaluate_compensation(d.train, d.test, options));
  options.on_robot = robot_in_the_loop(false);
  r.offline_robot = offline_right_hand(eval::evaluate_compensation(d.train, d.test, options));
  r.ideal = ideal_tracking(d.test);
}

// ------------------------------------------------------------------------------------------------ live

// one live session of a dataset, compensated or not, and its metrics: on the measured state and on the reference it
// carried, both over the window `transition_end` (empty: the session's own, from the compensated mode)
void run_live(const DemoConfig& cfg, const LinkSettings& link, const fs::path& key, const DatasetRun& d,
              const fs::path& dir, bool compensated, StepCounter& steps, const Progress& progress, DatasetResults& r) {
  const Session s = dataset_session(d.name + (compensated ? "_compensated" : "_delayed"),
                                    dir / (compensated ? "compensated" : "delayed"), dir, d, compensated, link, 0);
  progress(steps.next() + s.name + ": " + std::to_string(d.test.size()) + " motions through the link, about " +
           fixed(s.expected_s, 0) + " s");
  const int code = run_session(cfg, s, key, progress);
  if (code != 0)
    throw std::runtime_error("the operator of " + s.name + " exited with " + std::to_string(code) + " (see " +
                             (s.dir / "operator.log").string() + ")");
  const std::string log = (s.dir / "operator_log.csv").string();
  // the delayed run is measured over the compensated run's window
  const std::vector<double> window = compensated ? std::vector<double>{} : r.compensated.transition_end_s;
  SessionMetrics& measured = compensated ? r.compensated : r.delayed;
  measured = session_metrics(log, window);
  (compensated ? r.compensated_ref : r.delayed_ref) = session_metrics(log, measured.transition_end_s, "ref_");
  write_text(s.dir / "metrics.json", metrics_json(measured).dump(2) + "\n");
}

// ------------------------------------------------------------------------------------------------ the steps

struct DemoContext {
  DemoConfig cfg;
  DemoFiles files;
  LinkSettings link;
  fs::path out, key;
  StepCounter steps;
  Progress progress;
};

// the Fig. 6 style plot of a dataset (out/<name>_fig6.png); a plot that fails is noted, not fatal
void plot_session(DemoContext& c, const DatasetRun& d, const DatasetResults& r, nlohmann::json& dj) {
  try {
    eval::run_plot_script(c.files.session_plot, session_plot_json(d, r.compensated, c.out / d.name).dump(),
                          c.out / (d.name + "_fig6.png"));
    dj["fig6"] = d.name + "_fig6.png";
  } catch (const std::exception& e) {
    c.progress(std::string("  (no Fig. 6 plot: ") + e.what() + ")");
  }
}

// a dataset's steps: library, offline experiments, the compensated then the delayed session; its report entry
nlohmann::json run_dataset(DemoContext& c, const DatasetRun& d) {
  const fs::path dir = c.out / d.name;
  prepare_dataset(d, dir, c.progress);
  DatasetResults r;
  run_offline(c.cfg, c.link, d, r, c.progress);
  for (const bool compensated : {true, false}) run_live(c.cfg, c.link, c.key, d, dir, compensated, c.steps, c.progress, r);
  nlohmann::json dj = dataset_json(d, r, dir);
  plot_session(c, d, r, dj);
  return dj;
}

// compensated, through a relay with 20 % loss, 300 ms jitter, a 3 s outage in the middle and about 1000 forged
// packets, on at most 4 motions of dataset d
nlohmann::json run_fault(DemoContext& c, const DatasetRun& d) {
  Session s = dataset_session("fault", c.out / "fault", c.out / d.name, d, true, c.link,
                              std::min<int>(4, static_cast<int>(d.test.size())));
  s.link.loss = 0.2;
  s.link.sigma_s = 0.3;
  const double middle = s.expected_s / 2.0;
  s.link.outage = fixed(middle, 1) + ":3";
  s.link.forge_rate_hz = 1000.0 / std::max(1.0, s.expected_s - 2.0);
  c.progress(c.steps.next() + "fault run: 20 % loss, 300 ms jitter, a 3 s outage at " + fixed(middle, 0) +
             " s, about 1000 forged packets, " + std::to_string(s.max_motions) + " motions");
  return fault_json(run_session(c.cfg, s, c.key, c.progress), s.dir);
}

// the defaults filled in and checked
DemoConfig resolved(const DemoConfig& in) {
  DemoConfig cfg = in;
  if (cfg.executable.empty()) cfg.executable = self_executable();
  if (cfg.data_dir.empty()) cfg.data_dir = PRESCIENT_DATA_DIR;
  if (!(cfg.round_trip_s > 2 * cfg.jitter_buffer_s) || cfg.round_trip_s > 20.0)
    throw core::InputError("--round-trip", "the round trip must exceed twice the jitter buffer and be at most 20 s");
  return cfg;
}

// the link: tau_f,D = tau / 2, sigma = 2/15 tau_f,D (S6), tau_b = tau_b,D + d = tau / 2
LinkSettings link_settings(const DemoConfig& cfg) {
  LinkSettings link;
  link.tau_f_s = cfg.round_trip_s / 2.0;
  link.sigma_s = cfg.forward_jitter_s >= 0.0 ? cfg.forward_jitter_s : 2.0 / 15.0 * link.tau_f_s;
  link.jitter_buffer_s = cfg.jitter_buffer_s;
  link.tau_b_s = cfg.round_trip_s / 2.0 - cfg.jitter_buffer_s;
  link.seed = cfg.seed;
  return link;
}

// the pre-shared key of every session: 32 random bytes
fs::path write_key(const fs::path& out) {
  const fs::path key = out / "link.key";
  std::random_device rd;
  std::ofstream f(key, std::ios::binary);
  for (int i = 0; i < 32; ++i) f.put(static_cast<char>(rd() & 0xFF));
  return key;
}

nlohmann::json summary_header(const DemoConfig& cfg, const LinkSettings& link) {
  nlohmann::json summary;
  summary["round_trip_s"] = cfg.round_trip_s;
  summary["link"] = {{"tau_f_s", link.tau_f_s}, {"sigma_s", link.sigma_s}, {"tau_b_delay_s", link.tau_b_s},
                     {"jitter_buffer_s", link.jitter_buffer_s}};
  summary["datasets"] = nlohmann::json::array();
  return summary;
}

// the summary plot (fig7_summary.png), report.json and report.html
void write_report(DemoContext& c, nlohmann::json& summary) {
  try {
    eval::run_plot_script(c.files.summary_plot, summary.dump(), c.out / "fig7_summary.png");
    summary["fig7"] = "fig7_summary.png";
  } catch (const std::exception& e) {
    c.progress(std::string("  (no summary plot: ") + e.what() + ")");
  }
  write_text(c.out / "report.json", summary.dump(2) + "\n");
  write_text(c.out / "report.html", html_report(c.files.report_template, summary));
}

}  // namespace
}  // namespace demo_detail

nlohmann::json run_demo(const DemoConfig& config, const std::function<void(const std::string&)>& progress) {
  using namespace demo_detail;  // the steps above
  DemoContext c;
  c.cfg = resolved(config);
  c.files = load_demo_files(c.cfg.data_dir);  // before anything runs: a missing template fails now, not at the end
  c.progress = progress;
  c.out = c.cfg.out_dir;
  fs::create_directories(c.out);
  const auto wall0 = std::chrono::steady_clock::now();
  c.link = link_settings(c.cfg);
  c.key = write_key(c.out);

  std::vector<DatasetRun> datasets;
  if (c.cfg.generated) datasets.push_back(generated_dataset(c.cfg));
  if (c.cfg.putaside) datasets.push_back(putaside_dataset(c.cfg));
  c.steps.total = static_cast<int>(datasets.size()) * 2 + (c.cfg.fault ? 1 : 0);

  nlohmann::json summary = summary_header(c.cfg, c.link);
  for (const DatasetRun& d : datasets) summary["datasets"].push_back(run_dataset(c, d));
  if (c.cfg.fault && !datasets.empty()) summary["fault"] = run_fault(c, datasets.front());
  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  write_report(c, summary);
  return summary;
}

}  // namespace prescient::runtime
