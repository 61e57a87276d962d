#pragma once
// Integration-test support: a reader on a running deployment's topic, so that a test acts
// when the deployment has reached a state (a sample says so), not after a guessed sleep.
//
//   pliant::testing::TopicProbe<pliant::actuation::InsertionUnitState> unit(148, "needle/unit_state");
//   auto s = unit.wait_for([](const auto& u, const auto&) { return u.insertion_depth() >= 0.025; }, 60.0);
//   ASSERT_TRUE(s) << "the insertion never reached 25 mm";
//
// The probe is an ordinary participant on the deployment's domain (transports from
// $PLIANT_TRANSPORT, QoS from the shipped profiles): create it before the deployment starts
// to see its first samples. Every pliant IDL registry is linked in and registered at static
// initialisation (see respawn_stress.cpp for why a participant must know the types it meets).
// Link pliant_test_probe. Thread-safety: one probe is used from one thread.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "pliant/idl/pliant_idl_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace pliant::testing {

template <class T>
class TopicProbe {
 public:
  using Predicate = std::function<bool(const T&, const eprosima::fastdds::dds::SampleInfo&)>;

  /// Joins domain and reads topic with the named reader profile (pliant_qos.xml).
  /// Throws runtime::DdsError naming the topic or profile when DDS refuses them.
  TopicProbe(int domain, const std::string& topic, const std::string& profile = "reliable") : topic_(topic) {
    runtime::DdsOptions o;
    o.domain = domain;
    o.participant_name = "test-probe " + topic;
    dds_ = std::make_unique<runtime::DdsContext>(o);
    reader_ = dds_->create_reader(dds_->topic<T>(topic), profile);
  }
  ~TopicProbe() { dds_->delete_reader(reader_); }
  TopicProbe(const TopicProbe&) = delete;
  TopicProbe& operator=(const TopicProbe&) = delete;

  /// Takes samples as they arrive until one satisfies pred (it is returned) or timeout_s
  /// wall seconds pass (nullopt). Samples taken before the match are dropped.
  std::optional<T> wait_for(const Predicate& pred, double timeout_s) {
    using Clock = std::chrono::steady_clock;
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    for (;;) {
      while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++taken_;
        last_info_ = info;
        if (pred(sample, info)) return sample;
      }
      const auto left = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left <= 0) return std::nullopt;
      // Wakes on the next sample (or at the deadline): no polling interval to tune.
      const double wait_s = std::min(left, 1.0);
      reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(wait_s));
    }
  }
  /// Takes every sample that has arrived, without waiting; calls f on each. Returns how many.
  std::size_t take_available(const std::function<void(const T&, const eprosima::fastdds::dds::SampleInfo&)>& f) {
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    std::size_t n = 0;
    while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++taken_;
      ++n;
      last_info_ = info;
      f(sample, info);
    }
    return n;
  }
  /// Any next sample.
  std::optional<T> next(double timeout_s) {
    return wait_for([](const T&, const eprosima::fastdds::dds::SampleInfo&) { return true; }, timeout_s);
  }
  /// SampleInfo of the last sample taken (its publication_handle names the writer).
  const eprosima::fastdds::dds::SampleInfo& last_info() const { return last_info_; }
  /// Samples taken so far.
  std::uint64_t taken() const { return taken_; }
  const std::string& topic() const { return topic_; }

 private:
  std::string topic_;
  std::unique_ptr<runtime::DdsContext> dds_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  eprosima::fastdds::dds::SampleInfo last_info_;
  std::uint64_t taken_ = 0;
};

}  // namespace pliant::testing
