#pragma once
// The DDS-free half of `pliant plot`: which field of which topic a `TOPIC.FIELD` argument
// names, the number a decoded sample (SampleCodec's JSON) holds there, the unit the IDL gives
// it, and the figure of the collected series. plot_command.cpp feeds it from an MCAP file or
// from the live graph.
//
// TOPIC.FIELD: the topic is the longest known topic name followed by '.', the rest a member
// path as `pliant topic echo` prints it: `pose.position.x`, `data[3]`, `header.stamp_ns`.
// A field must end in a number (every integer width, float, double), a boolean (0/1) or
// nan/inf; a struct, a sequence without an index or a string is refused naming the path and
// what is there (the members of a struct, the length of a sequence).

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/plotlib/figure.hpp"

namespace pliant::plotcmd {

/// A field that does not exist or is not a number; what() names the field and the reason.
class FieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PathStep {
  std::string member;          ///< empty for a bare index step
  std::optional<std::size_t> index;
};

struct FieldSpec {
  std::string text;            ///< as given: "needle/tip.pose.position.x"
  std::string topic;           ///< "needle/tip"
  std::string path;            ///< "pose.position.x"
  std::vector<PathStep> steps;
};

/// Parses a member path ("a.b[2].c"); throws FieldError on empty members, bad indices.
std::vector<PathStep> parse_path(const std::string& path);

/// Splits `text` against the topics that exist (longest match). Throws FieldError when no
/// topic matches (listing them) or the path is empty/malformed.
FieldSpec resolve_field(const std::string& text, const std::vector<std::string>& topics);

/// The number at `steps` in `sample`. Throws FieldError (prefixed with `what`) when the path
/// does not lead to a number.
double field_value(const nlohmann::ordered_json& sample, const std::vector<PathStep>& steps, const std::string& what);

/// The sample's header.stamp_ns in seconds, if it has one.
std::optional<double> header_stamp_s(const nlohmann::ordered_json& sample);

/// The unit of a member path in an omgidl schema text (the recorded schema, or the one
/// compiled in from idl/): the first word of the member's trailing comment when it is an SI
/// or pixel unit (`double x; // m`), the innermost such unit along the path ("pose.position.x":
/// Pose.position's "m" when Vector3.x has none). Empty when the IDL gives none.
std::string unit_from_schema(const std::string& schema_text, const std::string& type_name,
                             const std::vector<PathStep>& steps);

/// One plotted series as it is collected: y values of a field against time or against
/// another field.
struct Collected {
  FieldSpec field;
  std::string unit;
  std::vector<double> t, y;  ///< t: s on the time axis
};

struct PlotRequest {
  std::vector<Collected> series;
  std::optional<Collected> x;  ///< --x: x-y plot of each series against it
  std::string time_label = "time";
  std::string title;
  int width = 1200, height = 600;
};

/// The figure: one axes, one series per field (against time, or against --x matched by time:
/// each y sample takes the latest x sample at or before it; samples before the first x are
/// left out), labelled with the fields and their units. Throws FieldError when a series has
/// no samples (naming it) and pliant::plot::PlotError from the library.
pliant::plot::Figure make_figure(const PlotRequest& request);

}  // namespace pliant::plotcmd
