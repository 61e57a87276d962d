#include "pliant/runtime/component.hpp"

#include "construction.hpp"
#include "execution.hpp"

namespace pliant::runtime {

const char* to_string(Role role) {
  switch (role) {
    case Role::kNone: return "none";
    case Role::kScorer: return "scorer";
    case Role::kBench: return "bench";
  }
  return "none";
}

Component::Component() {
  const auto& ctx = detail::construction_context();
  name_ = ctx.name;
  clock_ = ctx.clock;
  logger_ = std::make_unique<Logger>(name_, clock_);
}

Component::~Component() = default;

void Component::check_new_port(const std::string& name) const {
  for (const auto& p : ports_) {
    if (p->name() == name) throw std::logic_error(fmt::format("port '{}' declared twice", name));
  }
}

void Component::check_new_activity(const std::string& name) const {
  for (const auto& a : activities_) {
    if (a.name == name) throw std::logic_error(fmt::format("activity '{}' declared twice", name));
  }
}

ParameterSlot* Component::add_parameter(ParameterSpec spec) {
  for (const auto& p : parameters_) {
    if (p.spec.name == spec.name) throw std::logic_error(fmt::format("parameter '{}' declared twice", spec.name));
  }
  ParameterValue value = spec.default_value;
  parameters_.push_back(ParameterSlot{std::move(spec), std::move(value), {}});
  return &parameters_.back();
}

namespace {
ParameterSpec make_spec(const std::string& name, ParameterType type, ParameterValue def, const std::string& desc) {
  ParameterSpec s;
  s.name = name;
  s.type = type;
  s.default_value = std::move(def);
  s.description = desc;
  return s;
}
}  // namespace

ParamBuilder<bool> Component::declare_parameter(const std::string& name, bool v, const std::string& d) {
  return ParamBuilder<bool>(add_parameter(make_spec(name, ParameterType::kBool, v, d)));
}
ParamBuilder<std::int64_t> Component::declare_parameter(const std::string& name, int v, const std::string& d) {
  return declare_parameter(name, static_cast<std::int64_t>(v), d);
}
ParamBuilder<std::int64_t> Component::declare_parameter(const std::string& name, std::int64_t v, const std::string& d) {
  return ParamBuilder<std::int64_t>(add_parameter(make_spec(name, ParameterType::kInteger, v, d)));
}
ParamBuilder<double> Component::declare_parameter(const std::string& name, double v, const std::string& d) {
  return ParamBuilder<double>(add_parameter(make_spec(name, ParameterType::kReal, v, d)));
}
ParamBuilder<std::string> Component::declare_parameter(const std::string& name, const char* v, const std::string& d) {
  return declare_parameter(name, std::string(v), d);
}
ParamBuilder<std::string> Component::declare_parameter(const std::string& name, const std::string& v,
                                                       const std::string& d) {
  return ParamBuilder<std::string>(add_parameter(make_spec(name, ParameterType::kString, v, d)));
}
ParamBuilder<std::vector<double>> Component::declare_parameter(const std::string& name, const std::vector<double>& v,
                                                               const std::string& d) {
  auto spec = make_spec(name, ParameterType::kRealVector, v, d);
  spec.size = v.size();
  return ParamBuilder<std::vector<double>>(add_parameter(std::move(spec)));
}
ParamBuilder<std::string> Component::declare_path_parameter(const std::string& name, const std::string& v,
                                                            const std::string& d) {
  return ParamBuilder<std::string>(add_parameter(make_spec(name, ParameterType::kPath, v, d)));
}

void Component::add_periodic(const std::string& name, double rate_hz, std::function<void()> fn) {
  if (!(rate_hz > 0)) throw std::logic_error(fmt::format("activity '{}': rate must be > 0 Hz", name));
  check_new_activity(name);
  Activity a;
  a.name = name;
  a.rate_hz = rate_hz;
  a.fn = std::move(fn);
  activities_.push_back(std::move(a));
}

void Component::add_periodic(const std::string& name, const Param<double>& rate_hz, std::function<void()> fn) {
  if (!rate_hz.declared()) throw std::logic_error(fmt::format("activity '{}': rate parameter not declared", name));
  check_new_activity(name);
  Activity a;
  a.name = name;
  a.rate_value = rate_hz.value_;
  a.rate_parameter = rate_hz.name();
  a.rate_hz = std::get<double>(*rate_hz.value_);
  a.fn = std::move(fn);
  activities_.push_back(std::move(a));
}

void Component::publish_result(bool success, const std::vector<Figure>& figures, const std::string& message) {
  if (!host_) throw std::logic_error("publish_result called outside a running component");
  host_->publish_result(success, figures, message);
}

void Component::request_shutdown() {
  if (host_) host_->request_shutdown("requested by the component");
}

pliant::common::Header Component::make_header(const std::string& frame_id) const {
  // The IDL bounds frame_id (fixed_string<64>), which would silently cut a longer one.
  PLIANT_THROW_UNLESS(frame_id.size() <= pliant::common::FRAME_ID_MAX_LENGTH, ParameterError,
                      "frame_id '{}' is {} characters, over the {} of common::Header (idl/common.idl)", frame_id,
                      frame_id.size(), pliant::common::FRAME_ID_MAX_LENGTH);
  pliant::common::Header h;
  h.stamp_ns(now_ns());
  h.frame_id(frame_id);
  return h;
}

}  // namespace pliant::runtime
