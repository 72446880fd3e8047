// apps/prescient/options.cpp: shared command-line options.
#include "options.hpp"

#include <cmath>

#include "prescient/core/error.hpp"

namespace prescient::cli {

namespace {

// a validator of numbers within [lo, hi] (and 0 when zero_too), described as `what`
CLI::Validator number_in(double lo, double hi, bool zero_too, bool integer, const std::string& what) {
  return CLI::Validator(
      [=](std::string& input) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(input, value) || !std::isfinite(value)) return "not a number: " + input;
        if (integer && value != std::floor(value)) return "not an integer: " + input;
        if (zero_too && value == 0.0) return std::string();
        if (!(value >= lo && value <= hi)) return input + " is outside " + what;
        return std::string();
      },
      what, "");
}

std::string shortest_number(double value) {
  std::string text = std::to_string(value);
  while (text.find('.') != std::string::npos && (text.back() == '0' || text.back() == '.')) {
    const bool dot = text.back() == '.';
    text.pop_back();
    if (dot) break;
  }
  return text;
}

}  // namespace

CLI::Validator motion_seconds() {
  return number_in(0.0, core::kMaxMotionDurationS, false, false,
                   "[0, " + shortest_number(core::kMaxMotionDurationS) + "] s (a motion lasts at most an hour)");
}

CLI::Validator link_seconds() {
  return number_in(0.0, kMaxLinkDelayS, false, false, "[0, " + shortest_number(kMaxLinkDelayS) + "] s");
}

CLI::Validator rate_hz(bool or_default) {
  return number_in(core::kMinRateHz, core::kMaxRateHz, or_default, false,
                   "[" + shortest_number(core::kMinRateHz) + ", " + shortest_number(core::kMaxRateHz) + "] Hz" +
                       (or_default ? " (0: the layout's default)" : ""));
}

CLI::Validator count(int lo, int hi) {
  return number_in(lo, hi, false, true, "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

io::LoadOptions DatasetArgs::load_options() const {
  io::LoadOptions o;
  o.rate_hz = rate_hz;
  if (format == "auto") o.format = io::DatasetFormat::kAuto;
  else if (format == "xsens") o.format = io::DatasetFormat::kXsens;
  else if (format == "paper") o.format = io::DatasetFormat::kPaper;
  else if (format == "csv") o.format = io::DatasetFormat::kCsv;
  return o;
}

void add_dataset_options(CLI::App& cmd, DatasetArgs& args) {
  cmd.add_option("--format", args.format,
                 "dataset layout: auto, xsens (Xsens MVN pN.csv exports), paper (the paper's published robot\n"
                 "layout N.csv/pN.csv/cN.csv), csv (time,<name>,... files)")
      ->check(CLI::IsMember({"auto", "xsens", "paper", "csv"}))
      ->capture_default_str();
  cmd.add_option("--rate-hz", args.rate_hz,
                 "sampling rate of headerless recordings; 0 = the layout's default (Xsens 60 Hz, paper 100 Hz)")
      ->check(rate_hz(true))
      ->capture_default_str();
}

std::vector<core::Motion> load_all(const std::vector<std::string>& paths, const DatasetArgs& args) {
  std::vector<core::Motion> all;
  for (const std::string& p : paths) {
    std::vector<core::Motion> m = io::load_dataset(p, args.load_options());
    all.insert(all.end(), std::make_move_iterator(m.begin()), std::make_move_iterator(m.end()));
  }
  if (all.empty()) throw core::InputError(paths.empty() ? "" : paths.front(), "no motions found");
  return all;
}

void add_train_options(CLI::App& cmd, promp::TrainOptions& train) {
  cmd.add_option("--basis", train.basis.n_basis, "number K of basis functions per ProMP (S13)")
      ->check(CLI::Range(2, promp::kMaxBasis))
      ->capture_default_str();
  cmd.add_option("--width", train.basis.width, "width h of each Gaussian basis function, in phase units")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--noise", train.obs_noise_rel,
                 "observation noise std of conditioning (S19), as a fraction of each signal's spread")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void add_recognition_options(CLI::App& cmd, promp::RecognitionOptions& recognition) {
  cmd.add_option("--alpha-min", recognition.alpha_min, "lower end of the continuous speed-factor search")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--alpha-max", recognition.alpha_max, "upper end of the continuous speed-factor search")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--alpha-noise", recognition.likelihood_noise_scale,
                 "observation noise of the speed search's likelihood, times the conditioning noise")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--alpha-prior", recognition.alpha_prior_scale,
                 "width of the speed search's log-normal prior on alpha, times the spread of the demonstrations' "
                 "speed factors (0: flat prior, maximum likelihood)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--alpha-prior-weight", recognition.alpha_prior_weight,
                 "weight of that prior against the likelihood, in scored observations")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("!--discrete-alpha", recognition.continuous_alpha,
               "the paper's S18 only: speed factors among the demonstrations'");
}

std::string default_dataset() { return std::string(PRESCIENT_DATA_DIR) + "/putaside_box"; }

net::Endpoint endpoint_option(const std::string& option, const std::string& text, bool port_required) {
  const std::optional<net::Endpoint> e = net::parse_endpoint(text);
  if (!e || (port_required && e->port == 0)) {
    throw core::InputError(option, "expected an IPv4 address and port a.b.c.d:PORT" +
                                       std::string(port_required ? " (port 1..65535)" : "") + ", got '" + text + "'");
  }
  return *e;
}

net::Endpoint listen_option(const std::string& option, const std::string& text) {
  if (text.find(':') != std::string::npos) {
    if (const std::optional<net::Endpoint> e = net::parse_endpoint(text)) return *e;
  } else if (const std::optional<net::Endpoint> e = net::parse_endpoint("127.0.0.1:" + text)) {
    return *e;
  }
  throw core::InputError(option, "expected PORT or a.b.c.d:PORT, got '" + text + "'");
}

}  // namespace prescient::cli
