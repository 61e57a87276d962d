// test_pinger: ping-pong round-trip timer (benchmarks). Sends a payload, waits for its echo,
// records the round trip on the steady clock, sends the next; after `count` round trips it
// publishes p50/p99 (µs) as a task result.
#include <algorithm>

#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/main.hpp"
#include "test_payload.hpp"

namespace pliant::test {

class TestPinger : public runtime::Component {
 public:
  TestPinger() {
    out_ = &declare_output<test::Payload>("out", "ping", "payloads to echo").set_max_sample_bytes(kMaxPayloadSampleBytes);
    in_ = &declare_input<test::Payload>("in", "pong", "echoed payloads");
    size_ = declare_parameter("size", 16, "payload bytes").range(0, static_cast<std::int64_t>(kMaxPayloadBytes)).unit("B");
    count_ = declare_parameter("count", 2000, "round trips to time").min(10);
    warmup_ = declare_parameter("warmup", 100, "round trips discarded first").min(0);
    add_on_sample("pong", *in_, [this](const test::Payload& p) { on_pong(p); });
    add_periodic("kick", 20.0, [this] { kick(); });
  }

 private:
  void on_configure() override {
    ping_.data().assign(static_cast<std::size_t>(*size_), 0x5a);
    rtts_us_.reserve(static_cast<std::size_t>(*count_));
  }
  // Starts the exchange once the echo is matched, and restarts it if a sample was lost.
  void kick() {
    if (done_ || in_->matched() == 0 || out_->matched() == 0) return;
    const std::int64_t now = runtime::Clock::steady_ns();
    if (in_flight_ && now - ping_.sent_ns() < 1'000'000'000) return;
    send();
  }
  void send() {
    ping_.id(next_id_++);
    ping_.sent_ns(runtime::Clock::steady_ns());
    in_flight_ = true;
    out_->write(ping_);
  }
  void on_pong(const test::Payload& p) {
    if (done_ || p.id() + 1 != next_id_) return;  // a late echo of a re-sent ping
    const double rtt_us = static_cast<double>(runtime::Clock::steady_ns() - p.sent_ns()) * 1e-3;
    in_flight_ = false;
    if (++answered_ > static_cast<std::uint64_t>(*warmup_)) rtts_us_.push_back(rtt_us);
    if (rtts_us_.size() >= static_cast<std::size_t>(*count_)) return finish();
    send();
  }
  void finish() {
    done_ = true;
    std::sort(rtts_us_.begin(), rtts_us_.end());
    auto pct = [&](double q) { return rtts_us_[static_cast<std::size_t>(q * (rtts_us_.size() - 1))]; };
    publish_result(true, {{"p50_us", pct(0.5), "us"}, {"p99_us", pct(0.99), "us"}, {"size_b", double(*size_), "B"}},
                   "round trips timed");
  }

  runtime::OutputPort<test::Payload>* out_;
  runtime::InputPort<test::Payload>* in_;
  runtime::Param<std::int64_t> size_, count_, warmup_;
  test::Payload ping_;
  std::vector<double> rtts_us_;
  std::uint64_t next_id_ = 0, answered_ = 0;
  bool in_flight_ = false, done_ = false;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestPinger, "test_pinger", "Times ping-pong round trips (benchmarks)")
