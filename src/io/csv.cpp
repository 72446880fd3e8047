// io/csv.cpp: the strict numeric-table parser and plain CSV trajectories.
#include "prescient/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <utility>

#include <fmt/format.h>

#include "prescient/core/error.hpp"

namespace prescient::io {

using core::InputError;
using core::Motion;
using core::Trajectory;

namespace {

constexpr std::size_t kMaxQuotedChars = 40;

bool is_blank_char(char c) { return c == ' ' || c == '\t'; }

// text without leading and trailing spaces and tabs
std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank_char(text.front())) {
    text.remove_prefix(1);
  }
  while (!text.empty() && is_blank_char(text.back())) {
    text.remove_suffix(1);
  }
  return text;
}

bool is_blank(std::string_view line) { return trim(line).empty(); }

// a cell quoted for an error message, shortened when long
std::string quote(std::string_view text) {
  if (text.size() > kMaxQuotedChars) {
    return "'" + std::string(text.substr(0, kMaxQuotedChars)) + "...'";
  }
  return "'" + std::string(text) + "'";
}

// the whole content of a file; throws InputError when it cannot be read
std::string read_text(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    throw InputError(path.string(), "file not found");
  }
  if (std::filesystem::is_directory(status)) {
    throw InputError(path.string(), "is a folder, not a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string(), "cannot open file for reading");
  }
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw InputError(path.string(), "read error");
  }
  return text;
}

// the lines of a text, each without its '\n' and one trailing '\r'; a UTF-8 byte-order mark is dropped
std::vector<std::string_view> split_lines(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") {
    text.remove_prefix(3);
  }
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      end = text.size();
    }
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

// the number of lines before the blank ones at the end (accepted); throws on a file that has none
std::size_t content_lines(const std::string& file, const std::vector<std::string_view>& lines) {
  std::size_t n_lines = lines.size();
  while (n_lines > 0 && is_blank(lines[n_lines - 1])) {
    --n_lines;
  }
  if (n_lines == 0) {
    throw InputError(file, 1, 1, "empty file");
  }
  return n_lines;
}

// splits a line into cells; comma cells are trimmed, whitespace cells are the non-blank runs
void split_cells(std::string_view line, bool comma, std::vector<std::string_view>& cells) {
  cells.clear();
  if (comma) {
    std::size_t start = 0;
    while (true) {
      const std::size_t end = line.find(',', start);
      if (end == std::string_view::npos) {
        cells.push_back(trim(line.substr(start)));
        return;
      }
      cells.push_back(trim(line.substr(start, end - start)));
      start = end + 1;
    }
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank_char(line[i])) {
      ++i;
    }
    const std::size_t start = i;
    while (i < line.size() && !is_blank_char(line[i])) {
      ++i;
    }
    if (i > start) {
      cells.push_back(line.substr(start, i - start));
    }
  }
}

// parses one cell as a finite double, or throws InputError at (line, column)
double parse_number(std::string_view cell, const std::string& file, int line, int column) {
  if (cell.empty()) {
    throw InputError(file, line, column, "empty cell");
  }
  // from_chars rejects a leading '+', which other writers emit: accept exactly one
  std::string_view digits = cell;
  if (digits.front() == '+') {
    digits.remove_prefix(1);
    if (digits.empty() || digits.front() == '+' || digits.front() == '-') {
      throw InputError(file, line, column, "not a number: " + quote(cell));
    }
  }
  double value = 0.0;
  const char* first = digits.data();
  const char* last = first + digits.size();
  const auto [ptr, ec] = std::from_chars(first, last, value, std::chars_format::general);
  if (ec == std::errc::invalid_argument) {
    throw InputError(file, line, column, "not a number: " + quote(cell));
  }
  if (ec == std::errc::result_out_of_range) {
    throw InputError(file, line, column, "number out of the range of a double: " + quote(cell));
  }
  if (ptr != last) {
    throw InputError(file, line, column, "trailing characters after the number: " + quote(cell));
  }
  if (!std::isfinite(value)) {
    throw InputError(file, line, column, "not a finite number: " + quote(cell));
  }
  return value;
}

// the message for a row with the wrong number of cells, located at the first missing or extra cell
[[noreturn]] void throw_column_count(const std::string& file, int line, int found, int expected) {
  const int column = found < expected ? found + 1 : expected + 1;
  throw InputError(file, line, column,
                   "expected " + std::to_string(expected) + " columns, found " + std::to_string(found));
}

// a trajectory name split as "name[unit]"; throws InputError at (line, column) when malformed
std::pair<std::string, std::string> split_unit(std::string_view cell, const std::string& file, int line, int column) {
  std::string_view name = cell;
  std::string_view unit;
  const std::size_t open = cell.find('[');
  if (open != std::string_view::npos) {
    if (cell.back() != ']' || cell.find(']') != cell.size() - 1 || cell.find('[', open + 1) != std::string_view::npos) {
      throw InputError(file, line, column, "malformed unit in column name " + quote(cell) + " (expected name[unit])");
    }
    name = trim(cell.substr(0, open));
    unit = trim(cell.substr(open + 1, cell.size() - open - 2));
  } else if (cell.find(']') != std::string_view::npos) {
    throw InputError(file, line, column, "malformed unit in column name " + quote(cell) + " (expected name[unit])");
  }
  if (name.empty()) {
    throw InputError(file, line, column, "empty column name in " + quote(cell));
  }
  return {std::string(name), std::string(unit)};
}

// throws InputError when a name or unit cannot be written to a CSV header and read back
void check_writable(const std::string& source, std::string_view text, const char* what, bool allow_empty) {
  if (text.empty() && !allow_empty) {
    throw InputError(source, std::string("cannot write an empty ") + what);
  }
  if (text.find_first_of(",[]\r\n\"") != std::string_view::npos || trim(text) != text) {
    throw InputError(source, std::string("cannot write the ") + what + " " + quote(text) +
                                 " to CSV (it holds a comma, bracket, quote, line break or outer blank)");
  }
}

// true when text is well-formed UTF-8 (no stray continuation byte, truncated or overlong sequence, surrogate or
// code point above U+10FFFF): what a model file's JSON can hold
bool is_utf8(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    int extra = 0;
    char32_t code = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1, code = c & 0x1Fu;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, code = c & 0x0Fu;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, code = c & 0x07u;
    } else {
      return false;
    }
    if (i + static_cast<std::size_t>(extra) >= text.size()) {
      return false;
    }
    for (int k = 1; k <= extra; ++k) {
      const auto next = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      if ((next & 0xC0) != 0x80) {
        return false;
      }
      code = (code << 6) | (next & 0x3Fu);
    }
    constexpr char32_t kSmallest[] = {0, 0x80, 0x800, 0x10000};
    if (code < kSmallest[extra] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
      return false;
    }
    i += static_cast<std::size_t>(extra) + 1;
  }
  return true;
}

}  // namespace

void check_rate_hz(const std::string& source, double rate_hz) {
  if (!(rate_hz >= core::kMinRateHz && rate_hz <= core::kMaxRateHz)) {
    throw InputError(source, fmt::format("sampling rate must be within [{}, {}] Hz, got {}", core::kMinRateHz,
                                         core::kMaxRateHz, rate_hz));
  }
}

Eigen::VectorXd uniform_time_stamps(const std::string& file, Eigen::Index n, double rate_hz, int first_line) {
  check_rate_hz(file, rate_hz);
  Eigen::VectorXd time_s(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    time_s(i) = static_cast<double>(i) / rate_hz;
    if (time_s(i) > core::kMaxMotionDurationS) {
      throw InputError(file, static_cast<int>(i) + first_line, 1,
                       fmt::format("row {} at {} Hz is {} s after the first, more than a motion's {} s (too many "
                                   "rows, or the wrong rate)",
                                   i + 1, rate_hz, time_s(i), core::kMaxMotionDurationS));
    }
  }
  return time_s;
}

// reads a table of finite numbers with file:line:column errors
NumericTable read_numeric_table(const std::filesystem::path& path, bool has_header, int expected_columns,
                                Delimiter delimiter) {
  const std::string file = path.string();
  const std::string text = read_text(path);
  const std::vector<std::string_view> lines = split_lines(text);

  const std::size_t n_lines = content_lines(file, lines);
  bool comma = delimiter == Delimiter::kComma;
  if (delimiter == Delimiter::kAuto) {
    comma = lines[0].find(',') != std::string_view::npos;
  }

  NumericTable table;
  std::vector<std::string_view> cells;
  int n_columns = expected_columns > 0 ? expected_columns : 0;
  std::size_t first_data = 0;
  if (has_header) {
    if (is_blank(lines[0])) {
      throw InputError(file, 1, 1, "blank header line");
    }
    split_cells(lines[0], comma, cells);
    const int found = static_cast<int>(cells.size());
    if (n_columns > 0 && found != n_columns) {
      throw_column_count(file, 1, found, n_columns);
    }
    n_columns = found;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (cells[c].empty()) {
        throw InputError(file, 1, static_cast<int>(c) + 1, "empty column name");
      }
      table.header.emplace_back(cells[c]);
    }
    first_data = 1;
    if (n_lines == 1) {
      throw InputError(file, 2, 1, "no data rows after the header");
    }
  }

  std::vector<double> data;
  const std::size_t n_rows = n_lines - first_data;
  for (std::size_t i = first_data; i < n_lines; ++i) {
    const int line = static_cast<int>(i) + 1;
    if (is_blank(lines[i])) {
      throw InputError(file, line, 1, "blank line before the end of the data");
    }
    split_cells(lines[i], comma, cells);
    const int found = static_cast<int>(cells.size());
    if (n_columns == 0) {
      n_columns = found;
    } else if (found != n_columns) {
      throw_column_count(file, line, found, n_columns);
    }
    if (data.empty()) {
      data.reserve(n_rows * static_cast<std::size_t>(n_columns));
    }
    for (int c = 0; c < found; ++c) {
      data.push_back(parse_number(cells[c], file, line, c + 1));
    }
  }

  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  table.values = Eigen::Map<const RowMajor>(data.data(), static_cast<Eigen::Index>(n_rows), n_columns);
  return table;
}

// reads the trimmed comma cells of every line of a text table
std::vector<TextRow> read_text_rows(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string text = read_text(path);
  const std::vector<std::string_view> lines = split_lines(text);
  const std::size_t n_lines = content_lines(file, lines);
  std::vector<TextRow> rows;
  rows.reserve(n_lines);
  std::vector<std::string_view> cells;
  for (std::size_t i = 0; i < n_lines; ++i) {
    const int line = static_cast<int>(i) + 1;
    if (is_blank(lines[i])) {
      throw InputError(file, line, 1, "blank line before the end of the file");
    }
    split_cells(lines[i], true, cells);
    TextRow row;
    row.line = line;
    row.cells.assign(cells.begin(), cells.end());
    rows.push_back(std::move(row));
  }
  return rows;
}

// reads "time,<name>[unit],..." into a trajectory
Trajectory read_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  NumericTable table = read_numeric_table(path, true, 0, Delimiter::kComma);
  const std::string& first = table.header[0];
  if (first != "time" && first != "time[s]") {
    throw InputError(file, 1, 1, "the first column must be 'time' or 'time[s]', found " + quote(first));
  }
  Trajectory trajectory;
  trajectory.source = file;
  std::unordered_set<std::string> seen{"time"};
  for (std::size_t c = 1; c < table.header.size(); ++c) {
    if (!is_utf8(table.header[c])) {
      throw InputError(file, 1, static_cast<int>(c) + 1, "column name is not valid UTF-8");
    }
    auto [name, unit] = split_unit(table.header[c], file, 1, static_cast<int>(c) + 1);
    if (!seen.insert(name).second) {
      throw InputError(file, 1, static_cast<int>(c) + 1, "duplicate column name " + quote(name));
    }
    trajectory.names.push_back(std::move(name));
    trajectory.units.push_back(std::move(unit));
  }
  trajectory.time_s = table.values.col(0);
  for (Eigen::Index r = 1; r < trajectory.time_s.size(); ++r) {
    const double previous = trajectory.time_s(r - 1);
    const double current = trajectory.time_s(r);
    if (current == previous) {
      throw InputError(file, static_cast<int>(r) + 2, 1,
                       fmt::format("duplicated time {} (time must be strictly increasing)", current));
    }
    if (current < previous) {
      throw InputError(file, static_cast<int>(r) + 2, 1,
                       fmt::format("time {} goes back from {} (time must be strictly increasing)", current, previous));
    }
    if (current - trajectory.time_s(0) > core::kMaxMotionDurationS) {
      throw InputError(file, static_cast<int>(r) + 2, 1,
                       fmt::format("time {} is {} s after the first time stamp {}, more than a motion's {} s (a "
                                   "wrong time stamp, a gap, or a unit other than seconds)",
                                   current, current - trajectory.time_s(0), trajectory.time_s(0),
                                   core::kMaxMotionDurationS));
    }
  }
  trajectory.values = table.values.rightCols(table.values.cols() - 1);
  return trajectory;
}

// writes "time,<name>[unit],..." with 17 significant digits, atomically
void write_csv(const std::filesystem::path& path, const Trajectory& trajectory) {
  trajectory.validate();
  std::unordered_set<std::string_view> seen{"time"};
  for (int c = 0; c < trajectory.n_signals(); ++c) {
    check_writable(trajectory.source, trajectory.names[c], "signal name", false);
    check_writable(trajectory.source, trajectory.units[c], "unit", true);
    if (!seen.insert(trajectory.names[c]).second) {
      throw InputError(trajectory.source, "cannot write the duplicate signal name " + quote(trajectory.names[c]));
    }
  }
  std::string out = "time";
  for (int c = 0; c < trajectory.n_signals(); ++c) {
    out += ',';
    out += trajectory.names[c];
    if (!trajectory.units[c].empty()) {
      out += '[' + trajectory.units[c] + ']';
    }
  }
  out += '\n';
  out.reserve(out.size() + static_cast<std::size_t>(trajectory.n_samples()) *
                               static_cast<std::size_t>(trajectory.n_signals() + 1) * 25);
  char buffer[64];
  auto append = [&](double value) {
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 17);
    out.append(buffer, result.ptr);
  };
  for (int r = 0; r < trajectory.n_samples(); ++r) {
    append(trajectory.time_s(r));
    for (int c = 0; c < trajectory.n_signals(); ++c) {
      out += ',';
      append(trajectory.values(r, c));
    }
    out += '\n';
  }
  core::write_file_atomic(path, out);
}

}  // namespace prescient::io
