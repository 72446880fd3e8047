// runtime/demo_parts.hpp: what the demo's three files share (private to src/runtime): demo.cpp runs the steps
// (datasets, offline experiments, sessions), demo_metrics.cpp reads the operator logs, demo_report.cpp writes
// report.json's entries and report.html from the shipped files under data/demo.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prescient/core/trajectory.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/runtime/demo.hpp"

namespace prescient::runtime::demo_detail {

using Progress = std::function<void(const std::string&)>;

// ------------------------------------------------------------------------------------------------ the steps' data

// one dataset of the demo: what the library is trained on and what the operator plays
struct DatasetRun {
  std::string name, title;
  std::vector<core::Motion> train, test;
};

// the right hand's four figures of one experiment [m]: compensated / delayed, all ticks / after the transition
struct RightHandErrors {
  double compensated_all = core::kNaN, delayed_all = core::kNaN;
  double compensated_after = core::kNaN, delayed_after = core::kNaN;
};

// what one dataset's steps measured
struct DatasetResults {
  RightHandErrors offline, offline_robot;          // eval compensation, on the references and --on-robot
  nlohmann::json ideal;                            // the robot's own tracking without delay
  SessionMetrics compensated, delayed;             // live: operator vs the measured state that arrived
  SessionMetrics compensated_ref, delayed_ref;     // live: operator vs the reference that state carried
};

// ------------------------------------------------------------------------------------------------ demo_metrics.cpp

nlohmann::json metrics_json(const SessionMetrics& m);
// the mean over motions of one signal's RMS (after the transition or over all), NaN when absent
double metric(const SessionMetrics& m, const std::string& signal, bool after);
RightHandErrors right_hand(const SessionMetrics& compensated, const SessionMetrics& delayed);

// ------------------------------------------------------------------------------------------------ demo_report.cpp

// the shipped files of the report: data_dir/demo/report.html.in, session_plot.py, summary_plot.py
struct DemoFiles {
  std::string report_template, session_plot, summary_plot;
};
// reads and checks them (the template's placeholders are those html_report fills); core::InputError naming the
// file when one is missing, unreadable or empty, or the template lacks or adds a placeholder
DemoFiles load_demo_files(const std::filesystem::path& data_dir);

// report.html: the template with its placeholders filled from the summary (report.json)
std::string html_report(const std::string& report_template, const nlohmann::json& summary);
// the template filled: "@NAME@" by values.at(NAME); a line holding only a placeholder is replaced with its newline
// (such values end with their own). core::InputError naming `file` on an unknown or missing placeholder.
std::string fill_template(const std::string& text, const std::vector<std::pair<std::string, std::string>>& values,
                          const std::string& file);

// report.json's entry of a dataset (the session reports read from dir/<condition>/)
nlohmann::json dataset_json(const DatasetRun& d, const DatasetResults& r, const std::filesystem::path& dir);
// the Fig. 6 style plot's input: the motion of the median after-transition error, both operator logs of dir
nlohmann::json session_plot_json(const DatasetRun& d, const SessionMetrics& compensated,
                                 const std::filesystem::path& dir);
// report.json's entry of the fault run (the reports read from dir)
nlohmann::json fault_json(int operator_exit, const std::filesystem::path& dir);

// writes through a temporary file and a rename; core::InputError naming the file when it cannot
void write_text(const std::filesystem::path& path, const std::string& text);
// "%.*f", "-" when not finite
std::string fixed(double v, int digits);

}  // namespace prescient::runtime::demo_detail
