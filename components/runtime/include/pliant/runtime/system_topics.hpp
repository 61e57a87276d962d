#pragma once
// Names of the framework's own topics (pliant::system types). Not remappable: every
// component and tool of a deployment's domain meets on them.

namespace pliant::runtime::topics {
inline constexpr const char* kStatus = "pliant/status";          // system::ComponentStatus, latched, keyed
inline constexpr const char* kLifecycle = "pliant/lifecycle";    // system::LifecycleCommand, reliable
inline constexpr const char* kClock = "pliant/clock";            // system::Clock, best effort (sensor)
inline constexpr const char* kClockDone = "pliant/clock_done";   // system::ClockDone, latched
inline constexpr const char* kStop = "pliant/stop";              // system::Stop, latched
inline constexpr const char* kTaskResult = "pliant/task_result"; // system::TaskResult, latched
inline constexpr const char* kLaunch = "pliant/launch";           // system::LaunchAnnouncement, latched, keyed
inline constexpr const char* kParameterRequest = "pliant/parameter_request";  // system::ParameterRequest, reliable
inline constexpr const char* kParameterReply = "pliant/parameter_reply";      // system::ParameterReply, reliable

// Parameter service (`pliant param`), served by every component's runner:
//  - a request is for the component whose instance name is `target` (and whose deployment is
//    `deployment`, unless that is ""); others ignore it;
//  - the reply carries the request's `request_id`, `source` = the instance name, `ok`, `error`
//    (why not, naming parameter and value) and `parameters`: every parameter for LIST, the one
//    named for GET and SET (for SET its value after the request, i.e. the old one if refused);
//  - both topics are reliable and volatile: a requester creates its reply reader before it
//    writes, and writes once its request writer has matched the component's reader. The runner
//    waits up to 1 s for a matched reply reader before it answers. A requester that gets no
//    reply may resend the same request (same request_id): the component answers it again
//    without applying a SET twice.
}  // namespace pliant::runtime::topics
