#pragma once
// What a component type says about itself (`<type> --describe`, JSON; contract in
// deployments/README.md) and where `pliant check` gets it from.
//
// The provider is an interface so that the checker can be tested with fixed descriptions
// and used in production with the real executables.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

// The component's own parameter type: `pliant check` validates values with exactly the code
// the component will use at configure time, so the two cannot disagree.
#include "pliant/runtime/parameters.hpp"

namespace pliant::deployment {

struct PortDescription {
  std::string name;
  bool input = false;       ///< "direction": "input" (else "output")
  std::string type;         ///< fully qualified IDL type, e.g. pliant::common::VectorStamped
  std::string topic;        ///< default topic, relative to the instance's group; may be empty
  std::string qos;          ///< default QoS profile; empty: the profiles file's default
  std::string description;
};

struct ComponentDescription {
  std::string type;
  std::string description;
  /// "role": "scorer" (may read truth/* topics), "bench" (owns the physics truth and
  /// publishes it) or "none" (every other component; also when the key is absent).
  std::string role = "none";
  std::vector<PortDescription> ports;
  std::vector<pliant::runtime::ParameterSpec> parameters;

  const PortDescription* find_port(const std::string& name) const;
  const pliant::runtime::ParameterSpec* find_parameter(const std::string& name) const;
};

/// Parses --describe output; nullopt with `error` set when it does not follow the contract.
std::optional<ComponentDescription> parse_description(const std::string& json_text, std::string* error);

struct DescribeResult {
  std::optional<ComponentDescription> description;
  bool unknown_type = false;  ///< no such component type at all (as opposed to a broken one)
  std::string error;          ///< why description is empty
};

class DescribeProvider {
 public:
  virtual ~DescribeProvider() = default;
  virtual DescribeResult describe(const std::string& type) = 0;
  /// Types this provider could describe, for "did you mean" suggestions.
  virtual std::vector<std::string> known_types() const = 0;
  /// Told every type a check is about to describe, so that a provider may describe them ahead,
  /// all at once (check_deployment calls it first). Default: nothing.
  virtual void prefetch(const std::vector<std::string>& types) {}
};

/// Runs `<dir>/<type> --describe` for the first search directory holding an executable
/// named `type`. A describe that takes longer than `timeout_s` is killed and reported.
class ExecutableDescribeProvider : public DescribeProvider {
 public:
  explicit ExecutableDescribeProvider(std::vector<std::string> search_dirs, double timeout_s = 10.0);
  /// A prefetched type's result, else runs its --describe now.
  DescribeResult describe(const std::string& type) override;
  std::vector<std::string> known_types() const override;
  const std::vector<std::string>& search_dirs() const { return dirs_; }
  /// Runs the --describe of every distinct type in `types` at the same time (at most
  /// kParallelDescribes at once) and keeps the results for describe(): a launch of a deployment
  /// of k types waits for about one describe, not k in a row (each is a process start with
  /// the Fast DDS libraries: 40-70 ms here).
  void prefetch(const std::vector<std::string>& types) override;
  static constexpr std::size_t kParallelDescribes = 8;

  /// The directory of the running executable (build/bin/ for `pliant`), then the entries of
  /// $PLIANT_COMPONENT_PATH (':'-separated), in that order.
  static std::vector<std::string> default_search_dirs();

 private:
  DescribeResult run(const std::string& type) const;
  std::vector<std::string> dirs_;
  double timeout_s_;
  std::map<std::string, DescribeResult> prefetched_;
};

/// Fixed descriptions: type -> --describe JSON text.
class MapDescribeProvider : public DescribeProvider {
 public:
  explicit MapDescribeProvider(std::map<std::string, std::string> json_by_type)
      : json_(std::move(json_by_type)) {}
  DescribeResult describe(const std::string& type) override;
  std::vector<std::string> known_types() const override;

 private:
  std::map<std::string, std::string> json_;
};

}  // namespace pliant::deployment
