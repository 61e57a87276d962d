#pragma once
// CSV traces: the files the metrics components (needle_metrics, dlo_metrics,
// soft_object_metrics) write with `trace_file:=` and the evaluation tools read back, and the
// summaries the tools write. One reader and one writer for all of them.
//
// Two shapes:
//  - a table: a header line of column names, then rows of numbers (`CsvTable`);
//  - labelled rows: a text label in the first cell, then any number of numbers
//    (dlo_metrics' contour_file: `target,0,u0,v0,u1,v1,...`; `LabelledRow`).
// Numbers are parsed with strtod, so `nan`, `inf` and `-inf` (what printf writes for
// non-finite values) read back as such; an empty cell is NaN (a value that was not there).
// A row whose cell count differs from the header's, or with a cell that is not a number, is
// not silently half-read: the reader drops it and counts it (`dropped_rows`, with the first
// such line number and the reason in `first_drop`), or, with `strict`, throws CsvError naming
// file:line and the cell. A trace being written while it is read ends in a partial last line;
// that is the usual dropped row.

#include <cstddef>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::plot {

/// A file that cannot be read or written, or (strict) a row that does not parse; what()
/// names file:line and the cell.
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  ///< every row has columns.size() values
  std::size_t dropped_rows = 0;           ///< rows that did not parse (see the header comment)
  std::string first_drop;                 ///< "file:line: reason" of the first of them

  /// The index of `name`, or -1 when there is no such column.
  int column(const std::string& name) const;
  /// The index of `name`; throws CsvError naming the file and the columns it has.
  std::size_t require(const std::string& name) const;
  /// The values of column `name` (require()), one per row.
  std::vector<double> values(const std::string& name) const;
  /// The values of column `name` times `scale` (units: metres to millimetres, ...).
  std::vector<double> values(const std::string& name, double scale) const;
};

struct CsvReadOptions {
  bool strict = false;  ///< throw on a bad row instead of dropping and counting it
};

/// Reads a table. Throws CsvError when the file cannot be opened or has no header line.
CsvTable read_csv_table(const std::string& path, const CsvReadOptions& options = {});

struct LabelledRow {
  std::string label;
  std::vector<double> values;
};
struct LabelledRows {
  std::string path;
  std::vector<LabelledRow> rows;
  std::size_t dropped_rows = 0;
  std::string first_drop;
};
/// Reads label-first rows (no header). Throws CsvError when the file cannot be opened.
LabelledRows read_labelled_rows(const std::string& path, const CsvReadOptions& options = {});

/// Writes a table: the header at construction, then one row per call, flushed per row
/// when `flush_rows` (a trace that is read while it is written). Numbers are written with
/// printf's %.*g at `significant_digits` (non-finite: nan, inf, -inf).
class CsvWriter {
 public:
  /// Throws CsvError (with the OS's reason) when the file cannot be created, or on an
  /// empty column list or a column name holding a comma or a line break.
  CsvWriter(const std::string& path, std::vector<std::string> columns, int significant_digits = 9,
            bool flush_rows = false);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Throws CsvError when `values` does not have one value per column or the write fails.
  void row(const std::vector<double>& values);
  /// Flushes and closes; throws CsvError if the data did not reach the file.
  void close();
  std::size_t rows_written() const { return rows_; }

 private:
  std::string path_;
  std::size_t columns_;
  int digits_;
  bool flush_rows_;
  std::FILE* file_ = nullptr;
  std::size_t rows_ = 0;
};

}  // namespace pliant::plot
