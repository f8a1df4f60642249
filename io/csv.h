// Minimal reader for numeric CSV files with a header line, as used for recordings and IMU logs.
// Errors name the file and, for data errors, the line (1-based, counting the header) and the column
// (1-based position and header name).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace cms {

// The requested columns of a CSV file, in the order they were requested.
struct CsvColumns {
  Eigen::MatrixXd values;          // rows x requested columns
  std::vector<int> line_numbers;   // file line of each row (for later error messages)
  std::vector<int> column_numbers; // 1-based position of each requested column in the header
};

// Reads `path`: the first non-blank, non-'#' line is the header (comma-separated names, surrounding
// whitespace ignored); every following non-blank, non-'#' line is a row with as many fields as the
// header. Only the requested columns are parsed; each of their fields must be a finite number.
// Throws InputError if the file is missing or empty, has no data rows, lacks a requested column,
// has a duplicated requested column, a short/long row, a non-number, NaN or Inf.
CsvColumns ReadCsvColumns(const std::string& path, const std::vector<std::string>& columns);

// Formats a double with the shortest text that reads back to the same value.
std::string FormatDouble(double value);

}  // namespace cms
