#pragma once
// What `pliant stop`, `pliant lifecycle` and `pliant param` share: the option parsing and
// error-to-exit-code frame, the DDS session (live graph + component status), and waiting for
// a writer to reach the components' readers before a volatile command is sent.

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>

#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/status_watch.hpp"

namespace pliant::control {

using topic::CommonOptions;
using topic::ParsedArgs;
using topic::UsageError;

/// Parses argv[1..] with `spec` plus the common options and --help, then runs `body`.
/// --help prints `usage` (exit 0); UsageError prints the message and `usage` (exit 64);
/// any other exception (DDS refusals: bad domain, profile file) prints it (exit 1).
int run_command(const char* command, const char* usage, int argc, char** argv, std::vector<topic::OptionSpec> spec,
                const std::function<int(const ParsedArgs&)>& body);

/// Prints "pliant <command>: <message>" on stderr and returns `code`.
int fail(const char* command, int code, const std::string& message);

/// Who sends a command, for the components' logs: "pliant stop (pid 123 on host)".
std::string source_text(const char* command);

std::chrono::nanoseconds seconds(double s);

/// One tool participant on the domain with the component instances' status.
class Session {
 public:
  Session(const char* command, const CommonOptions& common);
  topic::GraphMonitor& graph() { return graph_; }
  runtime::DdsContext& dds() { return graph_.dds(); }
  topic::StatusWatch& status() { return status_; }
  const CommonOptions& common() const { return common_; }
  /// Collects the instances' status for --wait (StatusWatch::collect).
  void collect() { status_.collect(seconds(common_.wait_s)); }
  /// Names of the live instances, ", "-separated ("none" if there are none).
  std::string live_names() const;
  /// Waits (--wait) for the status of component `name` (of `deployment` when given). Returns
  /// it, or nullopt after printing "no component ..." naming the live ones (exit kExitNotFound).
  std::optional<pliant::system::ComponentStatus> find_component(const std::string& name,
                                                                 const std::optional<std::string>& deployment);

 private:
  const char* command_;
  CommonOptions common_;
  topic::GraphMonitor graph_;
  topic::StatusWatch status_;
};

/// Polls (every 20 ms) until `writer` has matched at least as many readers as the graph
/// shows on its topic (at least one), or `timeout`. Returns the matched count.
int wait_writer_matched(topic::GraphMonitor& graph, eprosima::fastdds::dds::DataWriter* writer,
                        std::chrono::nanoseconds timeout);
/// Same for a reader and the writers on its topic.
int wait_reader_matched(topic::GraphMonitor& graph, eprosima::fastdds::dds::DataReader* reader,
                        std::chrono::nanoseconds timeout);

}  // namespace pliant::control
