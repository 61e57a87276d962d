#include "tools/plotlib/csv_trace.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

namespace pliant::plot {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

/// The cell as a number; an empty cell is NaN. False when it is not a number.
bool parse_number(const std::string& raw, double* out) {
  const std::string cell = trim(raw);
  if (cell.empty()) {
    *out = std::nan("");
    return true;
  }
  char* end = nullptr;
  *out = std::strtod(cell.c_str(), &end);
  return end != cell.c_str() && *end == '\0';
}

std::ifstream open(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CsvError(fmt::format("cannot read {}: {}", path, std::strerror(errno)));
  return in;
}

struct Drops {
  std::size_t* count;
  std::string* first;
  bool strict;
  void operator()(const std::string& where) const {
    if (strict) throw CsvError(where);
    if ((*count)++ == 0) *first = where;
  }
};

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

std::size_t CsvTable::require(const std::string& name) const {
  const int c = column(name);
  if (c < 0) {
    std::string have;
    for (const auto& col : columns) have += (have.empty() ? "" : ", ") + col;
    throw CsvError(fmt::format("{}: no column '{}' (columns: {})", path, name, have));
  }
  return static_cast<std::size_t>(c);
}

std::vector<double> CsvTable::values(const std::string& name) const { return values(name, 1.0); }

std::vector<double> CsvTable::values(const std::string& name, double scale) const {
  const std::size_t c = require(name);
  std::vector<double> v;
  v.reserve(rows.size());
  for (const auto& r : rows) v.push_back(r[c] * scale);
  return v;
}

CsvTable read_csv_table(const std::string& path, const CsvReadOptions& options) {
  CsvTable t;
  t.path = path;
  auto in = open(path);
  std::string line;
  if (!std::getline(in, line) || trim(line).empty()) throw CsvError(fmt::format("{}:1: no header line", path));
  for (const auto& c : split(trim(line))) t.columns.push_back(trim(c));
  const Drops drop{&t.dropped_rows, &t.first_drop, options.strict};
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    line = trim(line);
    if (line.empty()) continue;
    const auto cells = split(line);
    if (cells.size() != t.columns.size()) {
      drop(fmt::format("{}:{}: {} cells, the header has {}", path, n, cells.size(), t.columns.size()));
      continue;
    }
    std::vector<double> row(cells.size());
    bool ok = true;
    for (std::size_t i = 0; i < cells.size() && ok; ++i) {
      if (!parse_number(cells[i], &row[i])) {
        drop(fmt::format("{}:{}: column '{}': '{}' is not a number", path, n, t.columns[i], trim(cells[i])));
        ok = false;
      }
    }
    if (ok) t.rows.push_back(std::move(row));
  }
  return t;
}

LabelledRows read_labelled_rows(const std::string& path, const CsvReadOptions& options) {
  LabelledRows out;
  out.path = path;
  auto in = open(path);
  const Drops drop{&out.dropped_rows, &out.first_drop, options.strict};
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    line = trim(line);
    if (line.empty()) continue;
    const auto cells = split(line);
    LabelledRow r;
    r.label = trim(cells[0]);
    bool ok = !r.label.empty();
    if (!ok) drop(fmt::format("{}:{}: no label in the first cell", path, n));
    for (std::size_t i = 1; i < cells.size() && ok; ++i) {
      double v = 0;
      if (!parse_number(cells[i], &v)) {
        drop(fmt::format("{}:{}: cell {}: '{}' is not a number", path, n, i + 1, trim(cells[i])));
        ok = false;
      }
      r.values.push_back(v);
    }
    if (ok) out.rows.push_back(std::move(r));
  }
  return out;
}

CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> columns, int significant_digits,
                     bool flush_rows)
    : path_(path), columns_(columns.size()), digits_(significant_digits), flush_rows_(flush_rows) {
  if (columns.empty()) throw CsvError(fmt::format("{}: a CSV table needs at least one column", path));
  if (digits_ < 1 || digits_ > 17)
    throw CsvError(fmt::format("{}: significant digits {} outside [1, 17]", path, digits_));
  std::string header;
  for (const auto& c : columns) {
    if (c.find_first_of(",\r\n") != std::string::npos)
      throw CsvError(fmt::format("{}: column name '{}' holds a comma or a line break", path, c));
    header += (header.empty() ? "" : ",") + c;
  }
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw CsvError(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
  if (std::fprintf(file_, "%s\n", header.c_str()) < 0)
    throw CsvError(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
}

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);
}

void CsvWriter::row(const std::vector<double>& values) {
  if (!file_) throw CsvError(fmt::format("{}: row after close()", path_));
  if (values.size() != columns_)
    throw CsvError(fmt::format("{}: row {} has {} values for {} columns", path_, rows_ + 1, values.size(), columns_));
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) line += ',';
    const double v = values[i];
    line += std::isnan(v) ? "nan" : std::isinf(v) ? (v > 0 ? "inf" : "-inf") : fmt::format("{:.{}g}", v, digits_);
  }
  line += '\n';
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || (flush_rows_ && std::fflush(file_) != 0))
    throw CsvError(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
  ++rows_;
}

void CsvWriter::close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  const int e = errno;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) throw CsvError(fmt::format("cannot write {}: {}", path_, std::strerror(e)));
}

}  // namespace pliant::plot
