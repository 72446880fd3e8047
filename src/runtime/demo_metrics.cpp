// runtime/demo_metrics.cpp: the demo's metrics of an operator log (session_metrics) and their JSON.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include "demo_parts.hpp"
#include "prescient/compensate/compensator.hpp"
#include "prescient/core/error.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/runtime/demo.hpp"

namespace prescient::runtime {

namespace {

using core::kNaN;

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


// per motion and error signal, the sums of squared errors over all the motion's played states and over those
// after its transition, with their counts
struct MotionSums {
  std::vector<std::vector<double>> all, after;  // [motion][signal]
  std::vector<int> n_all, n_after;              // [motion]
};

// the motion count of a log (its largest motion index + 1 over the "motion" segment)
int motion_count(const LogTable& t, int c_motion) {
  int n = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.segment[r] == "motion") n = std::max(n, static_cast<int>(t.rows[r][static_cast<std::size_t>(c_motion)]) + 1);
  return n;
}

// the transition's end per motion: given, or the first played state of the motion sampled in kCompensated
std::vector<double> transition_ends(const LogTable& t, int n_motions, const std::vector<double>& given,
                                    int c_motion, int c_mt, int c_mode) {
  std::vector<double> te(static_cast<std::size_t>(n_motions), kNaN);
  if (!given.empty()) {
    for (int k = 0; k < n_motions && k < static_cast<int>(given.size()); ++k)
      te[static_cast<std::size_t>(k)] = given[static_cast<std::size_t>(k)];
    return te;
  }
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.segment[r] != "motion") continue;
    const auto k = static_cast<std::size_t>(t.rows[r][static_cast<std::size_t>(c_motion)]);
    const auto mode = static_cast<compensate::Mode>(static_cast<int>(t.rows[r][static_cast<std::size_t>(c_mode)]));
    if (mode == compensate::Mode::kCompensated && std::isnan(te[k])) te[k] = t.rows[r][static_cast<std::size_t>(c_mt)];
  }
  return te;
}

MotionSums motion_sums(const LogTable& t, const std::vector<ErrorSignal>& signals, const std::vector<double>& te,
                       const std::string& seen_prefix, const std::string& path, int c_motion, int c_mt) {
  const std::size_t ns = signals.size(), nm = te.size();
  MotionSums sums{std::vector<std::vector<double>>(nm, std::vector<double>(ns, 0.0)), {}, std::vector<int>(nm, 0), {}};
  sums.after = sums.all;
  sums.n_after = sums.n_all;
  std::vector<std::vector<std::pair<int, int>>> cols(ns);
  for (std::size_t s = 0; s < ns; ++s)
    for (const std::string& p : signals[s].parts) cols[s].push_back({t.column("op_" + p, path), t.column(seen_prefix + p, path)});
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.segment[r] != "motion") continue;
    const std::vector<double>& row = t.rows[r];
    const auto k = static_cast<std::size_t>(row[static_cast<std::size_t>(c_motion)]);
    const bool after = !std::isnan(te[k]) && row[static_cast<std::size_t>(c_mt)] >= te[k];
    ++sums.n_all[k];
    if (after) ++sums.n_after[k];
    for (std::size_t s = 0; s < ns; ++s) {
      double sq = 0.0;
      for (const auto& [op, seen] : cols[s]) {
        const double d = row[static_cast<std::size_t>(op)] - row[static_cast<std::size_t>(seen)];
        sq += d * d;
      }
      sums.all[k][s] += sq;
      if (after) sums.after[k][s] += sq;
    }
  }
  return sums;
}

// per signal, the mean over motions of the per-motion RMS; per motion, the right hand's (signal 0) RMS
void motion_means(const MotionSums& sums, SessionMetrics& m) {
  const std::size_t ns = m.signals.size();
  m.all.assign(ns, 0.0);
  m.after.assign(ns, 0.0);
  std::vector<int> count_all(ns, 0), count_after(ns, 0);
  for (std::size_t k = 0; k < sums.n_all.size(); ++k) {
    const int n_all = sums.n_all[k], n_after = sums.n_after[k];
    for (std::size_t s = 0; s < ns; ++s) {
      if (n_all > 0) {
        m.all[s] += std::sqrt(sums.all[k][s] / n_all);
        ++count_all[s];
      }
      if (n_after > 0) {
        m.after[s] += std::sqrt(sums.after[k][s] / n_after);
        ++count_after[s];
      }
    }
    m.per_motion_all.push_back(n_all > 0 ? std::sqrt(sums.all[k][0] / n_all) : kNaN);
    m.per_motion_after.push_back(n_after > 0 ? std::sqrt(sums.after[k][0] / n_after) : kNaN);
    if (n_after > 0) ++m.motions_after;
  }
  for (std::size_t s = 0; s < ns; ++s) {
    m.all[s] = count_all[s] > 0 ? m.all[s] / count_all[s] : kNaN;
    m.after[s] = count_after[s] > 0 ? m.after[s] / count_after[s] : kNaN;
  }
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
  m.motions = motion_count(t, c_motion);
  m.rows = t.rows.size();
  m.transition_end_s = transition_ends(t, m.motions, transition_end_in, c_motion, c_mt, c_mode);
  motion_means(motion_sums(t, signals, m.transition_end_s, seen_prefix, path, c_motion, c_mt), m);
  return m;
}

namespace demo_detail {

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

RightHandErrors right_hand(const SessionMetrics& compensated, const SessionMetrics& delayed) {
  return {metric(compensated, "right_hand", false), metric(delayed, "right_hand", false),
          metric(compensated, "right_hand", true), metric(delayed, "right_hand", true)};
}

}  // namespace demo_detail

}  // namespace prescient::runtime
