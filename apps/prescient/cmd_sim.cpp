// apps/prescient/cmd_sim.cpp: `prescient sim` — robot references through the whole-body controller and MuJoCo.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/sim/camera.hpp"
#include "prescient/wbc/qp_json.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::cli {
namespace {

namespace fs = std::filesystem;

struct SimArgs {
  std::string references;
  std::string out;
  bool video = false;
  std::string dump_qp;
  std::vector<std::string> all;
  std::string json;
  double rate_hz = 60.0;
  int width_px = 320;
  int height_px = 240;
};

// a named reference trajectory
struct NamedReference {
  std::string name;
  core::Trajectory trajectory;
};

bool is_recording_stem(const std::string& stem, char prefix) {
  return stem.size() > 1 && stem[0] == prefix &&
         std::all_of(stem.begin() + 1, stem.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool first_line_starts_with_time(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line.rfind("time", 0) == 0;
}

// the pN.csv Xsens recordings of a folder, retarget's numeric order
std::vector<NamedReference> retarget_folder(const fs::path& folder, const std::string& label, double rate_hz) {
  const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
  std::vector<std::pair<int, fs::path>> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() == ".csv" && is_recording_stem(stem, 'p')) files.emplace_back(std::stoi(stem.substr(1)), entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<NamedReference> out;
  for (const auto& [id, path] : files) {
    out.push_back({label + "/" + std::to_string(id),
                   retarget::retarget_trajectory(model, io::read_xsens_segments(path, rate_hz))});
  }
  return out;
}

// every motion under a path: a 'time,...' CSV file, a paper-layout or Xsens file (its folder is read), or a folder of
// either layout or of task folders (Xsens recordings are retargeted first)
std::vector<NamedReference> load_references(const fs::path& path, double rate_hz) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    if (first_line_starts_with_time(path)) return {{path.stem().string(), io::read_csv(path)}};
    const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
    const std::string stem = path.stem().string();
    const io::DatasetFormat format = io::detect_format(folder);
    if (format == io::DatasetFormat::kXsens) {
      if (!is_recording_stem(stem, 'p')) throw core::InputError(path.string(), "an Xsens recording is a pN.csv file");
      const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
      return {{stem, retarget::retarget_trajectory(model, io::read_xsens_segments(path, rate_hz))}};
    }
    if (format == io::DatasetFormat::kPaper) {
      // N.csv, pN.csv or cN.csv of one recording
      std::string id = stem;
      if (is_recording_stem(stem, 'p') || is_recording_stem(stem, 'c')) id = stem.substr(1);
      io::LoadOptions options;
      options.format = io::DatasetFormat::kPaper;
      for (core::Motion& m : io::load_task_folder(folder, options)) {
        if (m.id == id) return {{m.task + "/" + m.id, std::move(m.trajectory)}};
      }
      throw core::InputError(path.string(), "no recording " + id + " of the paper layout in its folder");
    }
    throw core::InputError(path.string(), "not a reference: neither a 'time,...' CSV nor a paper-layout or Xsens file");
  }
  if (!fs::is_directory(path, ec)) throw core::InputError(path.string(), "not found");
  bool holds_csv = false;
  std::vector<fs::path> subfolders;
  for (const auto& entry : fs::directory_iterator(path)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") holds_csv = true;
    if (entry.is_directory() && entry.path().filename().string().front() != '.') subfolders.push_back(entry.path());
  }
  std::sort(subfolders.begin(), subfolders.end());
  std::vector<NamedReference> out;
  if (holds_csv) {
    if (io::detect_format(path) == io::DatasetFormat::kXsens) return retarget_folder(path, path.filename().string(), rate_hz);
    io::LoadOptions options;
    for (core::Motion& m : io::load_task_folder(path, options)) out.push_back({m.task + "/" + m.id, std::move(m.trajectory)});
    return out;
  }
  for (const fs::path& sub : subfolders) {
    for (NamedReference& r : load_references(sub, rate_hz)) out.push_back(std::move(r));
  }
  if (out.empty()) throw core::InputError(path.string(), "no reference CSV, recording or task folder");
  return out;
}

// raw RGB frames piped into gst-launch, encoded as VP8 in WebM
class VideoWriter {
 public:
  VideoWriter(const fs::path& file, int width_px, int height_px, double fps) : file_(file) {
    const std::string command = "gst-launch-1.0 -q fdsrc fd=0 ! rawvideoparse width=" + std::to_string(width_px) +
                                " height=" + std::to_string(height_px) + " format=rgb framerate=" +
                                std::to_string(static_cast<int>(std::lround(fps))) +
                                "/1 ! videoconvert ! vp8enc deadline=1 cpu-used=8 ! webmmux ! filesink location='" +
                                file.string() + "'";
    pipe_ = popen(command.c_str(), "w");
    if (pipe_ == nullptr) throw core::InputError(file.string(), "cannot start gst-launch-1.0 (gstreamer1.0-tools)");
  }
  ~VideoWriter() {
    if (pipe_ != nullptr) pclose(pipe_);
  }
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  void write(const sim::RgbImage& image) {
    if (std::fwrite(image.rgb.data(), 1, image.rgb.size(), pipe_) != image.rgb.size()) {
      throw core::InputError(file_.string(), "gst-launch-1.0 stopped taking frames");
    }
    ++frames_;
  }
  // waits for the encoder; throws when it failed
  int close() {
    const int status = pclose(pipe_);
    pipe_ = nullptr;
    if (status != 0) throw core::InputError(file_.string(), "gst-launch-1.0 failed (exit status " + std::to_string(status) + ")");
    return frames_;
  }

 private:
  fs::path file_;
  FILE* pipe_ = nullptr;
  int frames_ = 0;
};

nlohmann::json report_json(const std::string& name, const wbc::SimulationReport& r) {
  return {{"motion", name},
          {"samples", r.reference.n_samples()},
          {"right_hand_rms_cm", 100.0 * r.right_hand_rms_m},
          {"left_hand_rms_cm", 100.0 * r.left_hand_rms_m},
          {"right_hand_max_cm", 100.0 * r.right_hand_max_m},
          {"left_hand_max_cm", 100.0 * r.left_hand_max_m},
          {"min_com_margin_mm", 1e3 * r.min_com_margin_m},
          {"min_zmp_margin_mm", 1e3 * r.min_cop_margin_m},
          {"max_foot_slide_mm", 1e3 * r.max_foot_slide_m},
          {"max_foot_lift_mm", 1e3 * r.max_foot_lift_m},
          {"fell", r.fell},
          {"control_ticks", r.control_ticks},
          {"qp_failures", r.counters.qp_failures},
          {"rejected_references", r.counters.rejected_references},
          {"plant_unstable_steps", r.plant_unstable_steps},
          {"simulated_s", r.simulated_s},
          {"real_time_factor", r.simulated_s / std::max(r.wall_s, 1e-9)}};
}

void print_line(const std::string& name, const wbc::SimulationReport& r) {
  std::printf("%-28s %7.2f %7.2f %9.1f %9.1f %9.2f %5s %6lld %7.1fx\n", name.c_str(), 100.0 * r.right_hand_rms_m,
              100.0 * r.left_hand_rms_m, 1e3 * r.min_com_margin_m, 1e3 * r.min_cop_margin_m, 1e3 * r.max_foot_slide_m,
              r.fell ? "FELL" : "no",
              static_cast<long long>(r.counters.qp_failures), r.simulated_s / std::max(r.wall_s, 1e-9));
}

void print_header() {
  std::printf("%-28s %7s %7s %9s %9s %9s %5s %6s %8s\n", "motion", "rh[cm]", "lh[cm]", "CoM[mm]", "ZMP[mm]",
              "slide[mm]", "fell", "qpfail", "speed");
}

void run_one(const SimArgs& a) {
  std::vector<NamedReference> refs = load_references(a.references, a.rate_hz);
  if (refs.size() != 1) throw core::InputError(a.references, "--references takes one motion (use --all for many)");
  const NamedReference& ref = refs.front();
  const fs::path out = a.out;
  fs::create_directories(out);
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model());

  wbc::SimulationOptions options;
  std::vector<wbc::QpRecord> qps;
  if (!a.dump_qp.empty()) {
    options.on_tick = [&qps](const wbc::QpProblem& p, const wbc::QpResult& r, wbc::ControlStatus status) {
      wbc::QpRecord record{p, std::nullopt, std::nullopt};
      if (status == wbc::ControlStatus::kOk) {
        record.x = r.x;
        record.solve_us = r.solve_us;
      }
      qps.push_back(std::move(record));
    };
  }
  std::unique_ptr<sim::CameraRenderer> renderer;
  std::unique_ptr<VideoWriter> head_video, external_video;
  int head_camera = -1, external_camera = -1;
  if (a.video) {
    sim::RenderOptions render;
    render.width_px = a.width_px;
    render.height_px = a.height_px;
    renderer = std::make_unique<sim::CameraRenderer>(plant.model(), render);
    head_camera = renderer->camera_id("head_camera");
    external_camera = renderer->camera_id("external_camera");
    if (head_camera < 0 || external_camera < 0) throw core::InputError(sim::default_model_path(), "no head_camera / external_camera");
    head_video = std::make_unique<VideoWriter>(out / "head_camera.webm", a.width_px, a.height_px, options.frame_rate_hz);
    external_video = std::make_unique<VideoWriter>(out / "external_camera.webm", a.width_px, a.height_px, options.frame_rate_hz);
    options.on_frame = [&](sim::Plant& p) {
      head_video->write(renderer->render(p.data(), head_camera));
      external_video->write(renderer->render(p.data(), external_camera));
    };
  }
  options.on_progress = [&ref](double t_s, double total_s) {
    std::fprintf(stderr, "sim: %s %.0f / %.1f s\n", ref.name.c_str(), t_s, total_s);
  };
  const wbc::SimulationReport report = wbc::simulate(ref.trajectory, plant, controller, options);
  io::write_csv(out / "trajectory.csv", report.actual);
  io::write_csv(out / "reference.csv", report.reference);
  core::write_file_atomic(out / "summary.json", report_json(ref.name, report).dump(1) + "\n");
  if (a.video) {
    const int head_frames = head_video->close();
    external_video->close();
    std::fprintf(stderr, "sim: %d frames per camera -> %s, %s\n", head_frames, (out / "head_camera.webm").string().c_str(),
                 (out / "external_camera.webm").string().c_str());
  }
  if (!a.dump_qp.empty()) {
    wbc::write_qp_jsonl(a.dump_qp, qps);
    std::fprintf(stderr, "sim: %zu controller QPs -> %s\n", qps.size(), a.dump_qp.c_str());
  }
  print_header();
  print_line(ref.name, report);
  std::printf("wrote %s, %s, %s\n", (out / "trajectory.csv").string().c_str(), (out / "reference.csv").string().c_str(),
              (out / "summary.json").string().c_str());
}

void run_all(const SimArgs& a) {
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model());
  nlohmann::json records = nlohmann::json::array();
  print_header();
  struct Totals {
    double r_sq = 0.0, l_sq = 0.0, worst_slide = 0.0, min_margin = 1e9, min_zmp = 1e9;
    double samples = 0.0;
    int motions = 0, falls = 0, slides_over_1mm = 0;
    long long qp_failures = 0;
  };
  Totals all;
  for (const std::string& path : a.all) {
    Totals set;
    for (const NamedReference& ref : load_references(path, a.rate_hz)) {
      wbc::SimulationOptions options;
      const wbc::SimulationReport r = wbc::simulate(ref.trajectory, plant, controller, options);
      print_line(ref.name, r);
      std::fflush(stdout);
      records.push_back(report_json(ref.name, r));
      for (Totals* t : {&set, &all}) {
        const double n = r.reference.n_samples();
        t->r_sq += n * r.right_hand_rms_m * r.right_hand_rms_m;
        t->l_sq += n * r.left_hand_rms_m * r.left_hand_rms_m;
        t->samples += n;
        t->worst_slide = std::max(t->worst_slide, r.max_foot_slide_m);
        t->min_margin = std::min(t->min_margin, r.min_com_margin_m);
        t->min_zmp = std::min(t->min_zmp, r.min_cop_margin_m);
        t->motions += 1;
        t->falls += r.fell ? 1 : 0;
        t->slides_over_1mm += r.max_foot_slide_m > 1e-3 ? 1 : 0;
        t->qp_failures += r.counters.qp_failures;
      }
    }
    std::printf("== %s: %d motions, hand RMS right %.2f cm left %.2f cm, falls %d, CoM margin min %.1f mm, "
                "ZMP margin min %.1f mm, foot slide max %.2f mm (%d > 1 mm), QP failures %lld\n",
                path.c_str(), set.motions, 100.0 * std::sqrt(set.r_sq / set.samples),
                100.0 * std::sqrt(set.l_sq / set.samples), set.falls, 1e3 * set.min_margin, 1e3 * set.min_zmp,
                1e3 * set.worst_slide,
                set.slides_over_1mm, set.qp_failures);
  }
  std::printf("== all: %d motions, hand RMS right %.2f cm left %.2f cm, falls %d, CoM margin min %.1f mm, ZMP margin "
              "min %.1f mm, foot slide max %.2f mm (%d > 1 mm), QP failures %lld\n",
              all.motions, 100.0 * std::sqrt(all.r_sq / all.samples), 100.0 * std::sqrt(all.l_sq / all.samples),
              all.falls, 1e3 * all.min_margin, 1e3 * all.min_zmp, all.worst_slide * 1e3, all.slides_over_1mm,
              all.qp_failures);
  if (!a.json.empty()) core::write_file_atomic(a.json, records.dump(1) + "\n");
}

}  // namespace

void register_sim(CLI::App& app) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "play robot references through the whole-body controller (eq. S1, 100 Hz) on the MuJoCo robot (1 kHz).\n"
      "REFERENCES: a 'time,...' CSV of `prescient retarget`, a paper-layout file (N.csv, pN.csv or cN.csv of\n"
      "data/generated/.../robot) or an Xsens pN.csv (retargeted first). Writes OUT/trajectory.csv (the robot's\n"
      "actual signals in the reference's columns, the other joints, the CoM margin and foot slides), reference.csv\n"
      "(the reference as played, 100 Hz) and summary.json; --video adds OUT/head_camera.webm and\n"
      "OUT/external_camera.webm (30 fps, VP8). --all plays every motion of dataset folders and prints the figures.");
  cmd->add_option("--references", a->references, "one motion to play");
  cmd->add_option("-o,--out", a->out, "output folder (with --references)");
  cmd->add_flag("--video", a->video, "render both cameras offscreen into WebM videos (gst-launch-1.0)");
  cmd->add_option("--dump-qp", a->dump_qp, "write every controller QP as JSON Lines (qp-solve's format)");
  cmd->add_option("--all", a->all, "dataset folders: play every motion, print per-motion and total figures")
      ->excludes("--references");
  cmd->add_option("--json", a->json, "with --all: also write the per-motion figures to this file");
  cmd->add_option("--rate-hz", a->rate_hz, "rate of Xsens recordings")->check(rate_hz(false))->capture_default_str();
  cmd->add_option("--width", a->width_px, "video width")->check(CLI::Range(16, 1280))->capture_default_str();
  cmd->add_option("--height", a->height_px, "video height")->check(CLI::Range(16, 960))->capture_default_str();
  cmd->callback([a] {
    if (!a->all.empty()) {
      run_all(*a);
      return;
    }
    if (a->references.empty() || a->out.empty()) throw CLI::ValidationError("sim", "needs --references FILE --out DIR, or --all DIR...");
    run_one(*a);
  });
}

}  // namespace prescient::cli
