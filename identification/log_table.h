#pragma once
// Logged data as columns: TAB/whitespace-separated numbers, with or without a '#'
// header line naming the columns (the toolkit's logs have one; older tools' logs,
// like the 9-column log of SPEC §7.3, may not). Columns are chosen by name or by
// 1-based number. Errors name the file and line: a row with the wrong number of
// fields, a field that is not a number, NaN, too few rows, time not increasing.
//
//   LogTable log = load_log_table("run.tsv");
//   const std::vector<double>& u = log.column(log.find("voltage_v"));

#include <stdexcept>
#include <string>
#include <vector>

namespace ipamacs::identification {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class LogTable {
 public:
  std::string source;
  std::vector<std::string> names;            ///< from the header; empty if none
  std::vector<std::vector<double>> columns;  ///< columns[c][row]

  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  /// Column index of a name from the header, or of a 1-based number ("3").
  /// Throws LogError naming the columns that exist.
  std::size_t find(const std::string& name_or_number) const;
  const std::vector<double>& column(std::size_t index) const { return columns.at(index); }
  /// Throws LogError unless the column increases strictly (a time column).
  void require_increasing(std::size_t index) const;
};

LogTable parse_log_table(const std::string& text, const std::string& source);
LogTable load_log_table(const std::string& path);

}  // namespace ipamacs::identification
