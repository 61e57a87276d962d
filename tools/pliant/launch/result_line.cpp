#include "tools/pliant/launch/result_line.hpp"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace pliant::launch {

std::string format_result_line(bool success, const std::vector<FigureValue>& figures) {
  std::string line = success ? "result: success" : "result: failure";
  for (const auto& f : figures) {
    std::string name = f.name.empty() ? std::string("unnamed") : f.name;
    for (char& c : name) {
      if (std::isspace(static_cast<unsigned char>(c)) || c == '=') c = '_';
    }
    line += fmt::format(" {}={:g}", name, f.value);
  }
  return line;
}

ResultLine parse_result_line(const std::string& launcher_output) {
  ResultLine r;
  std::istringstream in(launcher_output);
  std::string line, last;
  while (std::getline(in, line)) {
    const auto p = line.find("result: ");
    if (p != std::string::npos && line.find('|') == std::string::npos) last = line.substr(p);
  }
  if (last.rfind("result: success", 0) == 0) r.success = true;
  else if (last.rfind("result: failure", 0) != 0) return r;
  r.found = true;
  r.line = last;
  std::istringstream words(last);
  for (std::string w; words >> w;) {
    const auto eq = w.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    char* end = nullptr;
    const double v = std::strtod(w.c_str() + eq + 1, &end);
    if (end != w.c_str() + eq + 1) r.figures[w.substr(0, eq)] = v;
  }
  return r;
}

ResultLine parse_result_file(const std::string& log_path) {
  std::ifstream f(log_path);
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_result_line(ss.str());
}

std::vector<StartedProcess> parse_started_lines(const std::string& launcher_output) {
  static const std::string kStarted = "started ", kPid = " (pid ";
  std::vector<StartedProcess> out;
  std::istringstream in(launcher_output);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(kStarted, 0) != 0) continue;  // component lines ("name | ...") never start so
    const std::size_t name_end = line.find(kPid, kStarted.size());
    if (name_end == std::string::npos) continue;
    const char* digits = line.c_str() + name_end + kPid.size();
    char* end = nullptr;
    const long pid = std::strtol(digits, &end, 10);
    if (end == digits || pid <= 0) continue;
    out.push_back({line.substr(kStarted.size(), name_end - kStarted.size()), pid});
  }
  return out;
}

std::vector<long> started_pids(const std::string& launcher_output, const std::string& instance) {
  std::vector<long> out;
  for (const auto& s : parse_started_lines(launcher_output))
    if (s.instance == instance) out.push_back(s.pid);
  return out;
}

}  // namespace pliant::launch
