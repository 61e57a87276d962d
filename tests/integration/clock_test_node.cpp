// clock_test_node: a node of the sim-clock tests (integration/clock_test.cpp). A periodic
// activity writes {seq, seq + gain * last input, now} on `out`; each input sample is traced
// (stamp, values, the clock when it arrived) and, with relay=true, written on at once as
// {seq, value * gain + now, now}. With a feedback loop through several nodes every output
// depends on when each input reached its callback, so two runs give identical traces only if
// the clock protocol delivers every sample at the same sim instant both times.
// After `expect` inputs it reports: received, backwards (input stamps lower than the previous
// one: a clock that restarted), max_gap_s (largest gap between input stamps), digest (FNV-1a
// of the trace, 48 bits), sim_s and wall_s since activation, and rtf (sim s per wall s from the
// first input to the last).
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include "pliant/runtime/main.hpp"

namespace pliant::test {

class ClockTestNode : public runtime::Component {
 public:
  ClockTestNode() {
    in_ = &declare_input<common::VectorStamped>("in", "clock_test/in", "samples to trace (and relay)");
    out_ = &declare_output<common::VectorStamped>("out", "clock_test/out", "timer or relayed samples");
    rate_ = declare_parameter("rate", 10.0, "timer rate").range(0.01, 5000.0).unit("Hz");
    timer_ = declare_parameter("timer", true, "write on the timer");
    relay_ = declare_parameter("relay", false, "write each input on at once");
    gain_ = declare_parameter("gain", 0.5, "feedback / relay gain");
    expect_ = declare_parameter("expect", 0, "inputs after which the task result is published (0: never)").min(0);
    trace_file_ = declare_parameter("trace_file", "", "trace of inputs and outputs (empty: none)");
    busy_at_ = declare_parameter("busy_at", 0.0, "the first timer run at or after this sim time spends busy_wall_s "
                                                 "of wall time first (0: never)").min(0.0).unit("s");
    busy_wall_s_ = declare_parameter("busy_wall_s", 0.0, "wall time of that run").range(0.0, 60.0).unit("s");
    busy_marker_ = declare_parameter("busy_marker", "", "file created when that wall-time wait begins (empty: none)");
    busy_declared_s_ = declare_parameter("busy_declared_s", 0.0, "> 0: the timer activity is declared long-running "
                                                                 "for this long (0: not declared)").min(0.0).unit("s");
    configure_wall_s_ = declare_parameter("configure_wall_s", 0.0, "wall time on_configure takes (a slow start-up: its "
                                                                   "inputs match and receive before it is active)")
                            .range(0.0, 60.0)
                            .unit("s");
    add_on_sample("trace", *in_, [this](const common::VectorStamped& s) { on_input(s); });
    add_periodic("tick", rate_, [this] { tick(); });
  }

 private:
  void on_configure() override {
    std::this_thread::sleep_for(std::chrono::duration<double>(*configure_wall_s_));
    if (*busy_declared_s_ > 0) declare_long_running("tick", *busy_declared_s_);  // a bound from a parameter
    if (trace_file_->empty()) return;
    trace_.open(*trace_file_, std::ios::trunc);
    PLIANT_THROW_UNLESS(trace_.good(), runtime::ConfigureError, "trace_file '{}': cannot write", *trace_file_);
  }
  void on_activate() override {
    activated_sim_s_ = now_s();
    activated_wall_ns_ = runtime::Clock::steady_ns();
  }
  void on_finalize() override { trace_.flush(); }

  void record(const std::string& line) {
    for (unsigned char c : line) digest_ = (digest_ ^ c) * 1099511628211ull;
    if (trace_.is_open()) trace_ << line << '\n';
  }
  void write(double seq, double value, const char* what) {
    common::VectorStamped out;
    out.header(make_header("clock_test"));
    out.data({seq, value, now_s()});
    out_->write(out);
    char line[160];
    std::snprintf(line, sizeof line, "%s %" PRId64 " %a %a", what, now_ns(), seq, value);
    record(line);
  }
  void tick() {
    if (*busy_at_ > 0 && !busy_done_ && now_s() >= *busy_at_) {
      // A computation that takes wall time inside a lockstep round (the clock stands meanwhile).
      busy_done_ = true;
      if (!busy_marker_->empty()) std::ofstream(*busy_marker_) << now_ns() << '\n';
      std::this_thread::sleep_for(std::chrono::duration<double>(*busy_wall_s_));
    }
    if (!*timer_) return;
    ++seq_;
    write(static_cast<double>(seq_), static_cast<double>(seq_) + *gain_ * last_in_, "T");
  }
  void on_input(const common::VectorStamped& s) {
    if (s.data().size() < 2) return;
    const std::int64_t stamp = s.header().stamp_ns();
    if (received_ > 0) {
      if (stamp < last_stamp_) ++backwards_;
      max_gap_s_ = std::max(max_gap_s_, static_cast<double>(stamp - last_stamp_) * 1e-9);
    }
    last_stamp_ = stamp;
    last_in_ = s.data()[1];
    if (received_++ == 0) {
      first_sim_s_ = now_s();
      first_wall_ns_ = runtime::Clock::steady_ns();
    }
    char line[200];
    std::snprintf(line, sizeof line, "R %" PRId64 " %" PRId64 " %a %a", now_ns(), stamp, s.data()[0], s.data()[1]);
    record(line);
    if (*relay_) write(s.data()[0], s.data()[1] * *gain_ + now_s(), "F");
    if (*expect_ > 0 && received_ == static_cast<std::uint64_t>(*expect_)) {
      trace_.flush();
      publish_result(true,
                     {{"received", static_cast<double>(received_), "1"},
                      {"backwards", static_cast<double>(backwards_), "1"},
                      {"max_gap_s", max_gap_s_, "s"},
                      {"digest", static_cast<double>(digest_ & ((1ull << 48) - 1)), "1"},
                      {"sim_s", now_s() - activated_sim_s_, "s"},
                      {"wall_s", static_cast<double>(runtime::Clock::steady_ns() - activated_wall_ns_) * 1e-9, "s"},
                      {"rtf", (now_s() - first_sim_s_) /
                                  (static_cast<double>(runtime::Clock::steady_ns() - first_wall_ns_) * 1e-9), "1"}},
                     "received the expected inputs");
    }
  }

  runtime::InputPort<common::VectorStamped>* in_;
  runtime::OutputPort<common::VectorStamped>* out_;
  runtime::Param<double> rate_, gain_, busy_at_, busy_wall_s_, busy_declared_s_, configure_wall_s_;
  runtime::Param<std::string> busy_marker_;
  bool busy_done_ = false;
  runtime::Param<bool> timer_, relay_;
  runtime::Param<std::int64_t> expect_;
  runtime::Param<std::string> trace_file_;
  std::ofstream trace_;
  std::uint64_t seq_ = 0, received_ = 0, backwards_ = 0;
  std::uint64_t digest_ = 1469598103934665603ull;
  std::int64_t last_stamp_ = 0, activated_wall_ns_ = 0, first_wall_ns_ = 0;
  double last_in_ = 0.0, max_gap_s_ = 0.0, activated_sim_s_ = 0.0, first_sim_s_ = 0.0;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::ClockTestNode, "clock_test_node",
                          "Sim-clock test node: timer and relayed writes, traced inputs (test component)")
