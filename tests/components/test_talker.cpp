// test_talker: publishes a counter at a rate (a test component, not shipped in deployments).
#include <unistd.h>

#include "pliant/runtime/main.hpp"

namespace pliant::test {

class TestTalker : public runtime::Component {
 public:
  TestTalker() {
    out_ = &declare_output<common::VectorStamped>("out", "chatter", "data = [count, send time s]");
    rate_ = declare_parameter("rate", 20.0, "publish rate").range(0.1, 10000.0).unit("Hz");
    count_ = declare_parameter("count", 0, "samples to publish; 0 = unlimited").min(0);
    fail_on_configure_ = declare_parameter("fail_on_configure", false, "throw from on_configure (tests)");
    ignore_stop_ = declare_parameter("hang_on_shutdown", false, "block in on_finalize (shutdown-ladder tests)");
    add_periodic("publish", rate_, [this] { publish(); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(!*fail_on_configure_, runtime::ConfigureError, "fail_on_configure is set");
  }
  void on_finalize() override {
    if (*ignore_stop_) {
      for (;;) pause();
    }
  }
  void publish() {
    if (*count_ > 0 && sent_ >= static_cast<std::uint64_t>(*count_)) return;
    common::VectorStamped s;
    s.header(make_header("test"));
    s.data({static_cast<double>(sent_), now_s()});
    out_->write(s);
    ++sent_;
  }

  runtime::OutputPort<common::VectorStamped>* out_;
  runtime::Param<double> rate_;
  runtime::Param<std::int64_t> count_;
  runtime::Param<bool> fail_on_configure_;
  runtime::Param<bool> ignore_stop_;
  std::uint64_t sent_ = 0;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestTalker, "test_talker", "Publishes a counter (test component)")
