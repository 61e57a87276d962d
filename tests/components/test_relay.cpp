// test_relay: republishes every input sample unchanged (latency benchmarks, multi-hop tests).
#include <cstdlib>
#include <string>

#include "pliant/runtime/main.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "test_payload.hpp"

namespace pliant::test {

class TestRelay : public runtime::Component {
 public:
  TestRelay() {
    in_ = &declare_input<test::Payload>("in", "ping", "samples to echo");
    out_ = &declare_output<test::Payload>("out", "pong", "the same samples").set_max_sample_bytes(kMaxPayloadSampleBytes);
    // PLIANT_TEST_RELAY_COPY=1: copies the sample before writing it, as the relay did before
    // OutputPort::write(const T&) (runtime_rtt_bench's before/after probe at 64 KiB).
    const char* copy = std::getenv("PLIANT_TEST_RELAY_COPY");
    copy_ = copy && std::string(copy) == "1";
    add_on_sample("echo", *in_, [this](const test::Payload& s) {
      if (!copy_) {
        out_->write(s);
        return;
      }
      echo_ = s;
      out_->write(echo_);
    });
  }

 private:
  runtime::InputPort<test::Payload>* in_;
  runtime::OutputPort<test::Payload>* out_;
  test::Payload echo_;
  bool copy_ = false;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestRelay, "test_relay", "Echoes test payloads (test component)")
