// control_test_pacer: publishes a counter at a rate that `pliant param set` may change while
// it runs (control_test.cpp), beside a static parameter that must be refused.
#include "pliant/runtime/main.hpp"

namespace pliant::test {

class ControlTestPacer : public runtime::Component {
 public:
  ControlTestPacer() {
    out_ = &declare_output<common::VectorStamped>("out", "chatter", "data = [count, send time s]");
    rate_ = declare_parameter("rate", 50.0, "publish rate, changeable while running").range(0.5, 1000.0).unit("Hz").dynamic();
    label_ = declare_parameter("label", std::string("pacer"), "frame id of the samples (static)");
    add_periodic("publish", rate_, [this] {
      common::VectorStamped s;
      s.header(make_header(*label_));
      s.data({static_cast<double>(sent_++), now_s()});
      out_->write(s);
    });
  }

 private:
  runtime::OutputPort<common::VectorStamped>* out_;
  runtime::Param<double> rate_;
  runtime::Param<std::string> label_;
  std::uint64_t sent_ = 0;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::ControlTestPacer, "control_test_pacer",
                          "Publishes a counter at a dynamic rate (control test component)")
