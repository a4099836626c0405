#pragma once
// Logged data as columns: TAB/whitespace-separated numbers, or comma-separated (CSV: a line
// with a comma is split at its commas, blanks around a field dropped), with or without a
// header naming the columns (the toolkit's logs have a '#' one; older tools' logs, like the
// 9-column log of docs/file_formats.md#log, may not). Columns are chosen by name or by 1-based
// number. Lines that are blank or start with '#' are skipped; the first '#' line before any
// data names the columns if it has as many words as the first data row; without one, a first
// line whose fields are all words (not numbers; an empty name allowed, as pandas writes for
// its index) is the header — pandas' and spreadsheets' default. Double quotes around a
// header name are dropped. Numbers are read with std::from_chars (a leading '+' allowed).
// A UTF-8 byte-order mark at the start of the file is skipped.
//
// Bounded resources (core/input_file.h): the file must be a regular file or a pipe of at
// most LogLimits::max_bytes (2 GiB); it is read in chunks, one line at a time, each line at
// most max_line_bytes (1 MiB); at most max_values numbers (rows × columns, 2^28: 2 GiB of
// doubles) are kept.
//
// Errors (LogError) name the file line, counted from 1 like an editor does:
//   log.tsv:17: expected 9 columns (as on line 2), found 8
//   log.tsv:4: column 2 (voltage_v) is not a number: 'abc'
//   log.tsv:4: column 2 (voltage_v) is not finite: 'nan'
//   log.csv:4: column 3 (x_mm) is empty
//   log.tsv:9: line is longer than 1048576 bytes (1 MiB), the limit for a log line
//   log.tsv:12: more than 268435456 values (rows × columns), the limit for a log
//   log.tsv:31: column 1 (time_s) does not increase: 0.1 after 0.2 on line 30  (require_increasing)
//   log.tsv: no data rows
//   log.tsv: is 3000000000 bytes, above the limit of 2147483648 bytes (2048 MiB) for a log file
//
//   LogTable log = load_log_table("run.tsv");
//   const std::vector<double>& u = log.column(log.find("voltage_v"));

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ipamacs::identification {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The resource limits of the log reader (defaults as documented above; tests use small ones).
struct LogLimits {
  std::uint64_t max_bytes = std::uint64_t{2} << 30;   ///< file size [bytes]
  std::size_t max_line_bytes = std::size_t{1} << 20;  ///< one line, its '\n' excluded [bytes]
  std::uint64_t max_values = std::uint64_t{1} << 28;  ///< rows × columns kept
};

class LogTable {
 public:
  std::string source;
  std::vector<std::string> names;  ///< from the header; empty if none
  /// What made the log (docs/file_formats.md#log-metadata): every "# key: value" line (a key
  /// of letters, digits, '_' and '.', then ':'), in file order, e.g. {"axis", "z"}.
  std::vector<std::pair<std::string, std::string>> metadata;
  /// The value of metadata key `key`, or "" when the log has none.
  std::string meta(const std::string& key) const;
  std::vector<std::vector<double>> columns;  ///< columns[c][row]
  /// The 1-based file line of each data row (lines[row]); empty for a table not read
  /// from text.
  std::vector<int> lines;

  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  /// Column index of a name from the header, or of a 1-based number ("3").
  /// Throws LogError naming the columns that exist.
  std::size_t find(const std::string& name_or_number) const;
  const std::vector<double>& column(std::size_t index) const { return columns.at(index); }
  /// Throws LogError unless the column increases strictly (a time column), naming the
  /// file line where it does not.
  void require_increasing(std::size_t index) const;
  /// Where data row `row` (0-based) stands, for messages: "log.tsv:17", or
  /// "log.tsv: data row 16" when the file line is not known.
  std::string where(std::size_t row) const;
  /// "column 2 (voltage_v)", or "column 2" without a header.
  std::string column_label(std::size_t index) const;
};

/// Parses log text; `source` prefixes the messages. Throws LogError.
LogTable parse_log_table(const std::string& text, const std::string& source,
                         const LogLimits& limits = {});
/// Reads the file at `path` in chunks (never the whole text at once). Throws LogError.
LogTable load_log_table(const std::string& path, const LogLimits& limits = {});

}  // namespace ipamacs::identification
