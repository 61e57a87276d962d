// test_listener: counts samples and ends the task with a result (a test component).
#include "pliant/runtime/main.hpp"

namespace pliant::test {

class TestListener : public runtime::Component {
 public:
  TestListener() {
    in_ = &declare_input<common::VectorStamped>("in", "chatter", "samples to count");
    expect_ = declare_parameter("expect", 20, "samples after which the task succeeds").min(1);
    timeout_ = declare_parameter("timeout", 30.0, "deployment-clock seconds after activation before failing")
                   .min(0.0)
                   .unit("s");
    add_on_sample("count", *in_, [this](const common::VectorStamped& s) { on_sample(s); });
    add_periodic("watchdog", 10.0, [this] { check_timeout(); });
  }

 private:
  void on_activate() override { activated_at_ = now_s(); }
  void on_sample(const common::VectorStamped& s) {
    if (done_) return;
    if (s.data().size() != 2) {
      log().warn("dropped a sample with {} elements (expected 2)", s.data().size());
      ++dropped_;
      return;
    }
    const auto value = static_cast<std::int64_t>(s.data()[0]);
    if (received_ > 0 && value != last_ + 1) gaps_ += value - last_ - 1;
    last_ = value;
    ++received_;
    if (received_ >= *expect_) {
      done_ = true;
      publish_result(true,
                     {{"received", static_cast<double>(received_), "1"},
                      {"gaps", static_cast<double>(gaps_), "1"},
                      {"elapsed_s", now_s() - activated_at_, "s"}},
                     "received all expected samples");
    }
  }
  void check_timeout() {
    if (done_ || now_s() - activated_at_ < *timeout_) return;
    done_ = true;
    publish_result(false, {{"received", static_cast<double>(received_), "1"}}, "timed out waiting for samples");
  }

  runtime::InputPort<common::VectorStamped>* in_;
  runtime::Param<std::int64_t> expect_;
  runtime::Param<double> timeout_;
  double activated_at_ = 0;
  std::int64_t received_ = 0, last_ = -1, gaps_ = 0, dropped_ = 0;
  bool done_ = false;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestListener, "test_listener", "Counts samples, then reports a task result")
