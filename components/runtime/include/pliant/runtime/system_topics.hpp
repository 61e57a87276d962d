#pragma once
// Names of the framework's own topics (pliant::system types). Not remappable: every
// component and tool of a deployment's domain meets on them.

namespace pliant::runtime::topics {
inline constexpr const char* kStatus = "pliant/status";          // system::ComponentStatus, latched, keyed
inline constexpr const char* kLifecycle = "pliant/lifecycle";    // system::LifecycleCommand, reliable
inline constexpr const char* kClock = "pliant/clock";            // system::Clock, reliable
inline constexpr const char* kStop = "pliant/stop";              // system::Stop, latched
inline constexpr const char* kTaskResult = "pliant/task_result"; // system::TaskResult, latched
inline constexpr const char* kLaunch = "pliant/launch";           // system::LaunchAnnouncement, latched, keyed
inline constexpr const char* kParameterRequest = "pliant/parameter_request";  // system::ParameterRequest, reliable
inline constexpr const char* kParameterReply = "pliant/parameter_reply";      // system::ParameterReply, reliable
}  // namespace pliant::runtime::topics
