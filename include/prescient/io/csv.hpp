// io/csv.hpp: plain CSV trajectories ("time,<name>[unit],...") and the numeric-table parser all readers share.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "prescient/core/file.hpp"
#include "prescient/core/trajectory.hpp"

namespace prescient::io {

// a table of finite numbers read from a text file; rows all have the same number of columns
struct NumericTable {
  std::vector<std::string> header;  // empty when the file has no header row
  Eigen::MatrixXd values;           // (n_rows x n_columns)
};

// how the cells of a row are separated
enum class Delimiter {
  kComma,       // "1.0,2.0" (spaces and tabs around a cell are ignored)
  kWhitespace,  // "1.0 2.0" (any run of spaces and tabs)
  kAuto,        // comma when the first line holds a comma, whitespace otherwise
};

// reads a table of numbers. has_header: the first line is a header of names. expected_columns > 0 enforces that
// count. Every fault (missing file, empty file, a row with the wrong column count, an empty cell, a cell that is
// not a number or has trailing characters, NaN or infinity, a blank line before the last row, an empty header
// name) throws core::InputError with the file, line and column (column = 1-based field index); no partial table is ever
// returned. A trailing '\r' per line (CRLF files) and blank lines at the end are accepted. Data row r (0-based)
// is line r + 1 of the file, or r + 2 with a header.
NumericTable read_numeric_table(const std::filesystem::path& path, bool has_header, int expected_columns = 0,
                                Delimiter delimiter = Delimiter::kComma);

// one non-blank line of a text table: its 1-based line number and its trimmed comma-separated cells
struct TextRow {
  int line = 0;
  std::vector<std::string> cells;
};

// reads a comma-separated table of text cells (an index, a list of names) with the line rules of
// read_numeric_table: CRLF accepted, blank lines at the end skipped, a blank line before the end or an empty file
// is an core::InputError. Cell contents are not checked.
std::vector<TextRow> read_text_rows(const std::filesystem::path& path);

// reads "time,<name>,..." (a name may carry its unit as "name[unit]"; the first column may be "time" or
// "time[s]"); names must be unique valid UTF-8, time strictly increasing and spanning at most
// core::kMaxMotionDurationS (the first stamp past it is refused at its line, column 1)
core::Trajectory read_csv(const std::filesystem::path& path);

// throws core::InputError naming `source` unless rate_hz is within [core::kMinRateHz, core::kMaxRateHz]
void check_rate_hz(const std::string& source, double rate_hz);

// the time stamps i / rate_hz of the n rows of a headerless file whose row 0 is line first_line; throws
// core::InputError at the line of the first row past core::kMaxMotionDurationS
Eigen::VectorXd uniform_time_stamps(const std::string& file, Eigen::Index n, double rate_hz, int first_line = 1);

// writes "time,<name>[unit],..." with full double precision; writes to a temporary file then renames it, so a
// failure never leaves a half-written file
void write_csv(const std::filesystem::path& path, const core::Trajectory& trajectory);

}  // namespace prescient::io
