// wbc/qp_json.cpp: reading and writing QPs as JSON Lines, with file:line:column errors.
#include "prescient/wbc/qp_json.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <system_error>

#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"

namespace prescient::wbc {

namespace {

using nlohmann::json;

// the largest n or m a file may declare
constexpr std::int64_t kMaxDimension = 100000;

// parses one line and reports faults at its position
class LineParser {
 public:
  LineParser(std::string_view text, const std::string& file, int line_number)
      : text_(text), file_(file), line_(line_number) {}

  [[noreturn]] void fail(int column, const std::string& reason) const {
    throw core::InputError(file_, line_, column, reason);
  }

  // 1-based column of a field's key in the line, 0 when it is not found
  int key_column(const char* key) const {
    const std::string quoted = std::string("\"") + key + "\"";
    const std::size_t at = text_.find(quoted);
    return at == std::string_view::npos ? 0 : static_cast<int>(at) + 1;
  }

  const json* find(const json& object, const char* key, bool required) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      if (required) {
        fail(0, std::string("missing field \"") + key + "\"");
      }
      return nullptr;
    }
    return &*it;
  }

  int dimension(const json& object, const char* key, std::int64_t minimum) const {
    const json& value = *find(object, key, true);
    if (!value.is_number_integer()) {
      fail(key_column(key), std::string("field \"") + key + "\" must be an integer");
    }
    const auto count = value.get<std::int64_t>();
    if (count < minimum || count > kMaxDimension) {
      fail(key_column(key), std::string("field \"") + key + "\" is " + std::to_string(count) + ", must be in [" +
                                std::to_string(minimum) + ", " + std::to_string(kMaxDimension) + "]");
    }
    return static_cast<int>(count);
  }

  double number(const json& value, const char* key) const {
    if (!value.is_number()) {
      fail(key_column(key), std::string("field \"") + key + "\" must be a number");
    }
    return value.get<double>();
  }

  // an array of exactly `size` numbers; bound fields clamp |v| >= 1e20 to ±kQpInfinity (an absent side)
  void numbers(const json& object, const char* key, std::size_t size, double* out, bool bound) const {
    const json& value = *find(object, key, true);
    if (!value.is_array()) {
      fail(key_column(key), std::string("field \"") + key + "\" must be an array of numbers");
    }
    if (value.size() != size) {
      fail(key_column(key), std::string("field \"") + key + "\" has " + std::to_string(value.size()) +
                                " numbers, expected " + std::to_string(size));
    }
    for (std::size_t i = 0; i < size; ++i) {
      const json& element = value[i];
      if (!element.is_number()) {
        fail(key_column(key), std::string("field \"") + key + "\" element " + std::to_string(i) + " is not a number");
      }
      double v = element.get<double>();
      if (bound && std::abs(v) >= kQpInfinity) {
        v = v > 0.0 ? kQpInfinity : -kQpInfinity;
      }
      out[i] = v;
    }
  }

 private:
  std::string_view text_;
  const std::string& file_;
  int line_;
};

// a row-major flat array of a (rows x cols) matrix
json row_major(const Eigen::MatrixXd& matrix) {
  json out = json::array();
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
    for (Eigen::Index c = 0; c < matrix.cols(); ++c) {
      out.push_back(matrix(r, c));
    }
  }
  return out;
}

json vector_json(const Eigen::VectorXd& vector, bool bound) {
  json out = json::array();
  for (Eigen::Index i = 0; i < vector.size(); ++i) {
    double v = vector(i);
    if (bound && std::abs(v) >= kQpInfinity) {
      v = v > 0.0 ? kQpInfinity : -kQpInfinity;
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

std::string format_qp_json_line(const QpRecord& record) {
  const QpProblem& p = record.problem;
  json out = json::object();
  out["n"] = p.n;
  out["m"] = p.m;
  out["H"] = row_major(p.H);
  out["g"] = vector_json(p.g, false);
  out["A"] = row_major(p.A);
  out["lbA"] = vector_json(p.lbA, true);
  out["ubA"] = vector_json(p.ubA, true);
  out["lb"] = vector_json(p.lb, true);
  out["ub"] = vector_json(p.ub, true);
  if (record.x) {
    out["x"] = vector_json(*record.x, false);
  }
  if (record.solve_us) {
    out["solve_us"] = *record.solve_us;
  }
  return out.dump();
}

QpRecord parse_qp_json_line(std::string_view text, const std::string& file, int line_number) {
  const LineParser parser(text, file, line_number);
  json object;
  try {
    object = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    parser.fail(static_cast<int>(std::max<std::size_t>(e.byte, 1)), std::string("malformed JSON: ") + e.what());
  }
  if (!object.is_object()) {
    parser.fail(1, "a QP line must be a JSON object");
  }
  QpRecord record;
  QpProblem& p = record.problem;
  const int n = parser.dimension(object, "n", 1);
  const int m = parser.dimension(object, "m", 0);
  p = make_qp_problem(n, m);
  const auto nn = static_cast<std::size_t>(n);
  const auto mm = static_cast<std::size_t>(m);
  // H and A are row-major in the file; read them into row-major maps of the column-major matrices' transposes
  Eigen::MatrixXd h_transposed(n, n);
  parser.numbers(object, "H", nn * nn, h_transposed.data(), false);
  p.H = h_transposed.transpose();
  Eigen::MatrixXd a_transposed(n, m);
  parser.numbers(object, "A", mm * nn, a_transposed.data(), false);
  p.A = a_transposed.transpose();
  parser.numbers(object, "g", nn, p.g.data(), false);
  parser.numbers(object, "lbA", mm, p.lbA.data(), true);
  parser.numbers(object, "ubA", mm, p.ubA.data(), true);
  parser.numbers(object, "lb", nn, p.lb.data(), true);
  parser.numbers(object, "ub", nn, p.ub.data(), true);
  if (parser.find(object, "x", false) != nullptr) {
    Eigen::VectorXd x(n);
    parser.numbers(object, "x", nn, x.data(), false);
    record.x = std::move(x);
  }
  if (const json* solve_us = parser.find(object, "solve_us", false)) {
    record.solve_us = parser.number(*solve_us, "solve_us");
  }
  return record;
}

std::vector<QpRecord> read_qp_jsonl(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw core::InputError(file, "file not found");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw core::InputError(file, "is a folder, not a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw core::InputError(file, "cannot open file for reading");
  }
  std::vector<QpRecord> records;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.find_first_not_of(" \t") == std::string::npos) {
      continue;
    }
    records.push_back(parse_qp_json_line(line, file, line_number));
  }
  if (in.bad()) {
    throw core::InputError(file, "read error");
  }
  return records;
}

void write_qp_jsonl(const std::filesystem::path& path, const std::vector<QpRecord>& records) {
  std::string contents;
  for (const QpRecord& record : records) {
    contents += format_qp_json_line(record);
    contents += '\n';
  }
  core::write_file_atomic(path, contents);
}

}  // namespace prescient::wbc
