// apps/prescient/options.hpp: command-line options shared by several subcommands (datasets, ProMP training).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/net/udp_socket.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::cli {

// the ranges of the options' physical quantities, one place for each (a validator's failure names the option):
// a time span within a motion [s]: [0, core::kMaxMotionDurationS]
CLI::Validator motion_seconds();
// a delay of the link [s] (round trip, jitter): [0, kMaxLinkDelayS]
inline constexpr double kMaxLinkDelayS = 20.0;
CLI::Validator link_seconds();
// a sampling rate [Hz] within [core::kMinRateHz, core::kMaxRateHz]; or_default: 0 (the layout's default) too
CLI::Validator rate_hz(bool or_default);
// an integer count within [lo, hi] (sizes of what is allocated: variables, rows, samples)
CLI::Validator count(int lo, int hi);

// how datasets are read
struct DatasetArgs {
  std::string format = "auto";
  double rate_hz = 0.0;
  io::LoadOptions load_options() const;
};
void add_dataset_options(CLI::App& cmd, DatasetArgs& args);

// loads and concatenates the motions of several dataset folders
std::vector<core::Motion> load_all(const std::vector<std::string>& paths, const DatasetArgs& args);

// ProMP learning and recognition parameters
void add_train_options(CLI::App& cmd, promp::TrainOptions& train);
void add_recognition_options(CLI::App& cmd, promp::RecognitionOptions& recognition);

// the shipped PutasideBox recordings
std::string default_dataset();

// an address option, "a.b.c.d:PORT"; port_required: port 0 (ephemeral) refused. Throws core::InputError naming
// the option.
net::Endpoint endpoint_option(const std::string& option, const std::string& text, bool port_required = false);
// a listening address, "PORT" (on 127.0.0.1) or "a.b.c.d:PORT"; port 0 asks for an ephemeral port
net::Endpoint listen_option(const std::string& option, const std::string& text);

}  // namespace prescient::cli

namespace prescient::compensate {
struct CompensatorConfig;
}
namespace prescient::cli {
// the compensator's options shared by `replay` and `eval compensation`
void add_compensator_options(CLI::App& cmd, compensate::CompensatorConfig& config, std::string& blend);
}  // namespace prescient::cli
