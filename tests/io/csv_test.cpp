// core/csv_test.cpp: tests of InputError, the numeric-table parser, CSV trajectories and atomic writes.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <random>

#include "core/core_test_util.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"

namespace prescient::io {
namespace {

namespace fs = std::filesystem;
using core::InputError;
using core::Trajectory;
using core::testing::read_file;
using core::testing::TempFolder;
using core::testing::throws_input_error;

// ---- InputError

TEST(InputError, WhatIsFileLineColumnReason) {
  const InputError error("data/p1.csv", 12, 3, "not a number: 'x'");
  EXPECT_STREQ(error.what(), "data/p1.csv:12:3: not a number: 'x'");
  EXPECT_EQ(error.file(), "data/p1.csv");
  EXPECT_EQ(error.line(), 12);
  EXPECT_EQ(error.column(), 3);
  EXPECT_EQ(error.reason(), "not a number: 'x'");
}

TEST(InputError, WhatOmitsZeroPositions) {
  EXPECT_STREQ(InputError("a.csv", "file not found").what(), "a.csv: file not found");
  EXPECT_STREQ(InputError("a.csv", 0, 0, "file not found").what(), "a.csv: file not found");
  EXPECT_STREQ(InputError("a.csv", 4, 0, "blank").what(), "a.csv:4: blank");
  EXPECT_STREQ(InputError("", "bad value").what(), "bad value");
  const std::runtime_error& base = InputError("f", 1, 2, "r");
  EXPECT_STREQ(base.what(), "f:1:2: r");
}

// ---- read_numeric_table

TEST(NumericTable, ReadsHeaderAndValues) {
  TempFolder temp;
  const fs::path path = temp.write("t.csv", "a,b,c\n1,2,3\n-4.5,6e-3,+7\n");
  const NumericTable table = read_numeric_table(path, true);
  EXPECT_EQ(table.header, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(table.values.rows(), 2);
  ASSERT_EQ(table.values.cols(), 3);
  EXPECT_EQ(table.values(0, 2), 3.0);
  EXPECT_EQ(table.values(1, 0), -4.5);
  EXPECT_EQ(table.values(1, 1), 6e-3);
  EXPECT_EQ(table.values(1, 2), 7.0);
}

TEST(NumericTable, AcceptsCrlfBlanksAroundCellsBomAndTrailingBlankLines) {
  TempFolder temp;
  const fs::path path = temp.write("t.csv", "\xEF\xBB\xBF" "1, 2 ,\t3\r\n4,5,6\r\n\r\n  \n\n");
  const NumericTable table = read_numeric_table(path, false, 3);
  EXPECT_TRUE(table.header.empty());
  ASSERT_EQ(table.values.rows(), 2);
  EXPECT_EQ(table.values(0, 1), 2.0);
  EXPECT_EQ(table.values(1, 2), 6.0);
}

TEST(NumericTable, ReadsWhitespaceSeparatedTables) {
  TempFolder temp;
  const fs::path path = temp.write("t.txt", "  1 2\t\t3 \n4   5 6\n");
  const NumericTable table = read_numeric_table(path, false, 3, Delimiter::kWhitespace);
  ASSERT_EQ(table.values.rows(), 2);
  EXPECT_EQ(table.values(0, 0), 1.0);
  EXPECT_EQ(table.values(1, 2), 6.0);
  EXPECT_EQ(read_numeric_table(path, false, 3, Delimiter::kAuto).values, table.values);
  EXPECT_TRUE(throws_input_error([&] { (void)read_numeric_table(path, false, 0, Delimiter::kComma); }, path, 1, 1));
}

TEST(NumericTable, AutoDelimiterPicksCommaWhenPresent) {
  TempFolder temp;
  const fs::path path = temp.write("t.csv", "1,2\n3,4\n");
  EXPECT_EQ(read_numeric_table(path, false, 2, Delimiter::kAuto).values(1, 1), 4.0);
}

TEST(NumericTable, WhitespaceRowWithMissingCellReportsColumn) {
  TempFolder temp;
  const fs::path path = temp.write("t.txt", "1 2 3\n4 5\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_numeric_table(path, false, 0, Delimiter::kWhitespace); }, path, 2, 3));
}

TEST(NumericTable, ExpectedColumnCountIsEnforcedOnHeaderAndRows) {
  TempFolder temp;
  const fs::path rows = temp.write("rows.csv", "1,2,3\n4,5,6\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_numeric_table(rows, false, 4); }, rows, 1, 4));
  EXPECT_TRUE(throws_input_error([&] { (void)read_numeric_table(rows, false, 2); }, rows, 1, 3));
  const fs::path header = temp.write("header.csv", "a,b\n1,2\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_numeric_table(header, true, 3); }, header, 1, 3));
}

TEST(NumericTable, ParsesExtremeButFiniteNumbers) {
  TempFolder temp;
  const fs::path path = temp.write("t.csv", "1.7976931348623157e308,4.9406564584124654e-324,-0,.5,1.\n");
  const NumericTable table = read_numeric_table(path, false);
  EXPECT_EQ(table.values(0, 0), std::numeric_limits<double>::max());
  EXPECT_EQ(table.values(0, 1), std::numeric_limits<double>::denorm_min());
  EXPECT_TRUE(std::signbit(table.values(0, 2)));
  EXPECT_EQ(table.values(0, 3), 0.5);
  EXPECT_EQ(table.values(0, 4), 1.0);
}

TEST(TextRows, ReadsTrimmedCellsWithLineNumbers) {
  TempFolder temp;
  const fs::path path = temp.write("index.csv", "task,path\r\n reach , a b/c \n\n");
  const std::vector<TextRow> rows = read_text_rows(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].line, 2);
  EXPECT_EQ(rows[1].cells, (std::vector<std::string>{"reach", "a b/c"}));
  const fs::path blank = temp.write("blank.csv", "a,b\n\nc,d\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_text_rows(blank); }, blank, 2, 1));
  const fs::path empty = temp.write("empty.csv", "");
  EXPECT_TRUE(throws_input_error([&] { (void)read_text_rows(empty); }, empty, 1, 1));
}

// ---- read_csv

TEST(ReadCsv, ReadsNamesUnitsTimeAndValues) {
  TempFolder temp;
  const fs::path path = temp.write("m.csv", "time[s],x[m],y,angle [ rad ]\n0,1,2,3\n0.01,4,5,6\n");
  const Trajectory t = read_csv(path);
  EXPECT_EQ(t.source, path.string());
  EXPECT_EQ(t.names, (std::vector<std::string>{"x", "y", "angle"}));
  EXPECT_EQ(t.units, (std::vector<std::string>{"m", "", "rad"}));
  ASSERT_EQ(t.n_samples(), 2);
  EXPECT_EQ(t.time_s(1), 0.01);
  EXPECT_EQ(t.values(1, 2), 6.0);
  EXPECT_NO_THROW(t.validate());
}

TEST(ReadCsv, AnHourAndUtf8NamesAreRead) {
  TempFolder temp;
  const fs::path path = temp.write("t.csv", "time,h\xC3\xA4nd_x[m],\xE2\x82\xAC\n5,1,2\n3605,2,3\n");
  const Trajectory t = read_csv(path);
  EXPECT_EQ(t.names[0], "h\xC3\xA4nd_x");
  EXPECT_EQ(t.duration_s(), 3600.0);
}

TEST(ReadCsv, MissingFileNamesTheFile) {
  TempFolder temp;
  const fs::path path = temp.path() / "absent.csv";
  EXPECT_TRUE(throws_input_error([&] { (void)read_csv(path); }, path, 0, 0));
}

TEST(ReadCsv, FolderInsteadOfFileIsAnError) {
  TempFolder temp;
  EXPECT_TRUE(throws_input_error([&] { (void)read_csv(temp.path()); }, temp.path(), 0, 0));
}

// one malformed CSV trajectory and where its first fault is
struct BadCsv {
  const char* name;
  const char* contents;
  int line;
  int column;
};

// prints a case by its name in test listings
void PrintTo(const BadCsv& bad, std::ostream* out) { *out << bad.name; }

class ReadCsvRejects : public ::testing::TestWithParam<BadCsv> {};

TEST_P(ReadCsvRejects, WithFileLineAndColumn) {
  TempFolder temp;
  const fs::path path = temp.write(std::string(GetParam().name) + ".csv", GetParam().contents);
  EXPECT_TRUE(throws_input_error([&] { (void)read_csv(path); }, path, GetParam().line, GetParam().column));
}

INSTANTIATE_TEST_SUITE_P(
    BadInput, ReadCsvRejects,
    ::testing::Values(
        BadCsv{"EmptyFile", "", 1, 1},
        BadCsv{"OnlyBlankLines", "\n  \n\r\n", 1, 1},
        BadCsv{"HeaderWithoutRows", "time,x\n", 2, 1},
        BadCsv{"RowWithTooFewColumns", "time,x,y\n0,1,2\n1,2\n", 3, 3},
        BadCsv{"RowWithTooManyColumns", "time,x,y\n0,1,2\n1,2,3,4\n", 3, 4},
        BadCsv{"TrailingComma", "time,x\n0,1,\n", 2, 3},
        BadCsv{"CellNotANumber", "time,x,y\n0,1,2\n1,abc,3\n", 3, 2},
        BadCsv{"NaN", "time,x,y\n0,1,2\n1,2,nan\n", 3, 3},
        BadCsv{"NaNUppercase", "time,x,y\n0,1,NaN\n", 2, 3},
        BadCsv{"Infinity", "time,x,y\n0,inf,2\n", 2, 2},
        BadCsv{"NegativeInfinity", "time,x,y\n0,1,2\n1,2,3\n2,-infinity,3\n", 4, 2},
        BadCsv{"Overflow", "time,x\n0,1e999\n", 2, 2},
        BadCsv{"EmptyCell", "time,x,y\n0,,2\n", 2, 2},
        BadCsv{"BlankCell", "time,x,y\n0,1,2\n1,2,  \n", 3, 3},
        BadCsv{"TrailingGarbage", "time,x\n0,1\n1,1.0abc\n", 3, 2},
        BadCsv{"DanglingExponent", "time,x\n0,1e\n", 2, 2},
        BadCsv{"HexNumber", "time,x\n0,0x10\n", 2, 2},
        BadCsv{"TwoNumbersInACell", "time,x\n0,1 2\n", 2, 2},
        BadCsv{"DoubleSign", "time,x\n0,+-1\n", 2, 2},
        BadCsv{"CarriageReturnInsideRow", "time,x,y\n0,1\r,2\n", 2, 2},
        BadCsv{"BlankLineInTheMiddle", "time,x\n0,1\n\n1,2\n", 3, 1},
        BadCsv{"WhitespaceLineInTheMiddle", "time,x\r\n0,1\r\n \t\r\n1,2\r\n", 3, 1},
        BadCsv{"DuplicatedTime", "time,x\n0,1\n0.5,2\n0.5,3\n", 4, 1},
        BadCsv{"TimeGoingBackwards", "time,x\n0,1\n1,2\n0.5,3\n", 4, 1},
        BadCsv{"TimeNotANumber", "time,x\n0,1\nt,2\n", 3, 1},
        BadCsv{"HeaderWithEmptyName", "time,,y\n0,1,2\n", 1, 2},
        BadCsv{"HeaderWithEmptyLastName", "time,x,\n0,1,2\n", 1, 3},
        BadCsv{"HeaderWithOnlyAUnit", "time,x,[m]\n0,1,2\n", 1, 3},
        BadCsv{"HeaderWithUnclosedUnit", "time,x[m\n0,1\n", 1, 2},
        BadCsv{"HeaderWithTextAfterUnit", "time,x[m]y\n0,1\n", 1, 2},
        BadCsv{"HeaderWithDuplicateName", "time,x,y,x[m]\n0,1,2,3\n", 1, 4},
        BadCsv{"HeaderWithSignalNamedTime", "time,time\n0,1\n", 1, 2},
        BadCsv{"FirstColumnNotTime", "t,x\n0,1\n", 1, 1},
        BadCsv{"NoHeader", "0,1\n1,2\n", 1, 1},
        // issue 19: a motion spans at most an hour (one stamp of 1e300 was read; a gap of 1e5 s made sim allocate
        // until it died)
        BadCsv{"OneTimeStampOf1e300", "time,x\n0,1\n0.01,2\n1e300,3\n", 4, 1},
        BadCsv{"GapOf1e5Seconds", "time,x\n0,1\n0.01,2\n100000.01,3\n100000.02,4\n", 4, 1},
        BadCsv{"JustOverAnHour", "time,x\n-1,1\n3598.5,2\n3599.001,3\n", 4, 1},
        // issue 19: a name that is not UTF-8 reached the model's JSON writer (a raw json exception)
        BadCsv{"NonUtf8ColumnName", "time,x,y\xff\n0,1,2\n", 1, 3},
        BadCsv{"OverlongUtf8ColumnName", "time,\xC0\xAFx\n0,1\n", 1, 2},
        BadCsv{"TruncatedUtf8ColumnName", "time,x\xE2\x82\n0,1\n", 1, 2}),
    [](const ::testing::TestParamInfo<BadCsv>& param) { return std::string(param.param.name); });

// ---- write_csv

// a trajectory exercising the corners of double formatting
Trajectory awkward_trajectory() {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> step(1e-4, 0.1);
  std::normal_distribution<double> value(0.0, 1e3);
  Trajectory t;
  t.source = "awkward";
  t.names = {"x", "y", "angle"};
  t.units = {"m", "", "rad"};
  const int n = 200;
  t.time_s.resize(n);
  t.values.resize(n, 3);
  double time = -1.0 / 3.0;
  for (int i = 0; i < n; ++i) {
    t.time_s(i) = time;
    time += step(rng);
    for (int c = 0; c < 3; ++c) {
      t.values(i, c) = value(rng) * std::pow(10.0, static_cast<double>(i % 40 - 20));
    }
  }
  t.values(0, 0) = -0.0;
  t.values(1, 0) = std::numeric_limits<double>::denorm_min();
  t.values(2, 0) = std::numeric_limits<double>::max();
  t.values(3, 0) = -std::numeric_limits<double>::min();
  t.values(4, 0) = 0.1;
  t.values(5, 0) = 1.0 / 3.0;
  t.values(6, 0) = 123456789012345678.0;
  t.values(7, 0) = std::nextafter(1.0, 2.0);
  return t;
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

TEST(WriteCsv, RoundTripIsBitExact) {
  TempFolder temp;
  const Trajectory original = awkward_trajectory();
  const fs::path path = temp.path() / "round.csv";
  write_csv(path, original);
  const Trajectory back = read_csv(path);
  EXPECT_EQ(back.names, original.names);
  EXPECT_EQ(back.units, original.units);
  ASSERT_EQ(back.n_samples(), original.n_samples());
  ASSERT_EQ(back.values.cols(), original.values.cols());
  int mismatches = 0;
  for (int i = 0; i < original.n_samples(); ++i) {
    mismatches += same_bits(back.time_s(i), original.time_s(i)) ? 0 : 1;
    for (int c = 0; c < original.n_signals(); ++c) {
      mismatches += same_bits(back.values(i, c), original.values(i, c)) ? 0 : 1;
    }
  }
  EXPECT_EQ(mismatches, 0);
  // writing what was read gives the same bytes
  const fs::path again = temp.path() / "again.csv";
  write_csv(again, back);
  EXPECT_EQ(read_file(again), read_file(path));
}

TEST(WriteCsv, WritesHeaderWithUnitsAndSeventeenDigits) {
  TempFolder temp;
  Trajectory t;
  t.names = {"x", "n"};
  t.units = {"m", ""};
  t.time_s = Eigen::Vector2d(0.0, 0.1);
  t.values.resize(2, 2);
  t.values << 1.0, -0.0, 0.1, 2.5;
  const fs::path path = temp.path() / "h.csv";
  write_csv(path, t);
  EXPECT_EQ(read_file(path), "time,x[m],n\n0,1,-0\n0.10000000000000001,0.10000000000000001,2.5\n");
}

TEST(WriteCsv, ReplacesAtomicallyAndLeavesNoTemporaryFile) {
  TempFolder temp;
  const fs::path path = temp.write("out.csv", "old contents");
  write_csv(path, awkward_trajectory());
  EXPECT_EQ(read_csv(path).n_samples(), 200);
  for (const auto& entry : fs::directory_iterator(temp.path())) {
    EXPECT_EQ(entry.path().filename(), "out.csv") << "left behind: " << entry.path();
  }
}

TEST(WriteCsv, CreatesMissingParentFolders) {
  TempFolder temp;
  const fs::path path = temp.path() / "a" / "b" / "out.csv";
  write_csv(path, awkward_trajectory());
  EXPECT_EQ(read_csv(path).n_samples(), 200);
}

TEST(WriteCsv, InvalidTrajectoryWritesNothing) {
  TempFolder temp;
  const fs::path path = temp.path() / "bad.csv";
  Trajectory t = awkward_trajectory();
  t.values(10, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_input_error([&] { write_csv(path, t); }, "awkward", 0, 0));
  t = awkward_trajectory();
  t.names[1] = "a,b";
  EXPECT_TRUE(throws_input_error([&] { write_csv(path, t); }, "awkward", 0, 0));
  t.names[1] = "time";
  EXPECT_TRUE(throws_input_error([&] { write_csv(path, t); }, "awkward", 0, 0));
  t.names[1] = "x";
  EXPECT_TRUE(throws_input_error([&] { write_csv(path, t); }, "awkward", 0, 0));
  t = awkward_trajectory();
  t.units[0] = "m]";
  EXPECT_TRUE(throws_input_error([&] { write_csv(path, t); }, "awkward", 0, 0));
  EXPECT_TRUE(fs::is_empty(temp.path()));
}
}  // namespace
}  // namespace prescient::io
