// The largest test::Payload the benchmark components exchange: test_pinger's `size` range, and
// what test_relay echoes. Their outputs declare it (OutputPort::set_max_sample_bytes), so a
// camera-frame-sized payload fits their shared-memory segment as a bounded frame type would.
#pragma once

#include <cstddef>

namespace pliant::test {

inline constexpr std::size_t kMaxPayloadBytes = std::size_t{64} << 20;
/// The serialised sample: the payload, its length, id, sent_ns and the CDR encapsulation.
inline constexpr std::size_t kMaxPayloadSampleBytes = kMaxPayloadBytes + 64;

}  // namespace pliant::test
