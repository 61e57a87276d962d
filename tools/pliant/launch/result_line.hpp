#pragma once
// The launcher's last line, `result: success|failure name=value ...`: how `pliant launch`
// writes it and how scripts, evaluators and tests read it back. One place for both, so the
// format cannot drift between the writer and its readers. No DDS, no launcher: a reader links
// only pliant_result_line.

#include <map>
#include <string>
#include <vector>

namespace pliant::launch {

/// "result: success name=value ..." with values printed %g-style; whitespace and '=' in a
/// figure name become '_' so that the line stays splittable.
struct FigureValue {
  std::string name;
  double value = 0;
};
std::string format_result_line(bool success, const std::vector<FigureValue>& figures);

struct ResultLine {
  bool found = false;    ///< a `result: success` or `result: failure` line was seen
  bool success = false;  ///< it said success
  std::map<std::string, double> figures;  ///< name -> value (strtod: "nan", "inf" allowed)
  std::string line;      ///< the line itself, from "result:" on; empty if none
};

/// The last result line of a launcher's output (a whole log). Component log lines
/// ("name | ...") may quote a result and are skipped; `result: timeout ...` and
/// `error: ...` endings leave found = false.
ResultLine parse_result_line(const std::string& launcher_output);
/// The same for a log file holding the launcher's output; found = false if it cannot be read.
ResultLine parse_result_file(const std::string& log_path);

/// The launcher's `started <instance> (pid N...)` lines, one per process start (respawns
/// included; a container's members each get one with the container's pid), in order.
struct StartedProcess {
  std::string instance;
  long pid = 0;
};
std::vector<StartedProcess> parse_started_lines(const std::string& launcher_output);
/// The pids `instance` was started with, in order (the last one is the current process).
std::vector<long> started_pids(const std::string& launcher_output, const std::string& instance);

}  // namespace pliant::launch
