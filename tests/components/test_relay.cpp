// test_relay: republishes every input sample unchanged (latency benchmarks, multi-hop tests).
#include "pliant/runtime/main.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"

namespace pliant::test {

class TestRelay : public runtime::Component {
 public:
  TestRelay() {
    in_ = &declare_input<test::Payload>("in", "ping", "samples to echo");
    out_ = &declare_output<test::Payload>("out", "pong", "the same samples");
    add_on_sample("echo", *in_, [this](const test::Payload& s) {
      echo_ = s;
      out_->write(echo_);
    });
  }

 private:
  runtime::InputPort<test::Payload>* in_;
  runtime::OutputPort<test::Payload>* out_;
  test::Payload echo_;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestRelay, "test_relay", "Echoes test payloads (test component)")
