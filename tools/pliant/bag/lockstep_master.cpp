#include "tools/pliant/bag/lockstep_master.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace pliant::bag {

namespace dds = eprosima::fastdds::dds;
using Steady = std::chrono::steady_clock;

namespace {
// The protocol's figures and busy-note marker (clock.hpp, runtime::lockstep).
constexpr auto kResend = std::chrono::nanoseconds(runtime::lockstep::kResendNs);
constexpr auto kTimeout = std::chrono::nanoseconds(runtime::lockstep::kTimeoutNs);
constexpr auto kBusyFresh = std::chrono::nanoseconds(runtime::lockstep::kBusyFreshNs);
constexpr std::uint32_t kBusyNoteBit = runtime::lockstep::kBusyRoundFlag;
}  // namespace

std::int64_t next_grant_ns(std::int64_t granted_ns, std::int64_t followers_due_ns, std::int64_t pending_ns,
                           std::int64_t horizon_ns) {
  std::int64_t t = granted_ns + horizon_ns;
  t = std::min(t, followers_due_ns);
  t = std::min(t, pending_ns);
  return std::max(t, granted_ns + 1);
}

class LockstepMaster::Listener : public dds::DataReaderListener {
 public:
  explicit Listener(LockstepMaster& m) : m_(m) {}
  void on_data_available(dds::DataReader* reader) override {
    pliant::system::ClockDone d;
    dds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&d, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || d.name().empty()) continue;
      if (!m_.options_.run_id.empty() && d.run_id() != m_.options_.run_id) continue;
      std::lock_guard<std::mutex> lock(m_.mutex_);
      Follower& f = m_.followers_[d.name()];
      f.active = d.active();
      if (d.round() & kBusyNoteBit) {
        // Still inside a round of a declared long-running activity: the master keeps waiting.
        // A note wakes nobody; the grant loop looks at least once per resend period.
        if (d.epoch() == m_.epoch_ && d.grant() == m_.grant_ && (d.round() & ~kBusyNoteBit) == m_.round_) {
          f.busy_at = Steady::now();
          ++m_.totals_.busy_notes;
        }
        continue;
      }
      f.next_due_ns = d.next_due_ns();
      if (d.epoch() == m_.epoch_) {
        f.epoch = d.epoch();
        f.grant = d.grant();
        f.round = d.round();
        f.delivered = d.delivered();
        if (f.excluded) std::fprintf(stderr, "pliant play: lockstep: '%s' answers again\n", d.name().c_str());
        f.excluded = false;
      }
      any = true;
    }
    if (any) m_.changed_.notify_all();
  }

 private:
  LockstepMaster& m_;
};

LockstepMaster::LockstepMaster(runtime::DdsContext& dds, Options options)
    : dds_(dds), options_(std::move(options)), epoch_(static_cast<std::uint64_t>(runtime::Clock::wall_ns())) {
  // The runtime's profiles: grants best effort (a lost round is resent), replies latched (a
  // follower that joined before this master exists is seen).
  clock_writer_ = dds_.create_writer(dds_.topic<pliant::system::Clock>(runtime::topics::kClock), "sensor");
  listener_ = std::make_unique<Listener>(*this);
  done_reader_ = dds_.create_reader(dds_.topic<pliant::system::ClockDone>(runtime::topics::kClockDone), "latched",
                                    listener_.get(), dds::StatusMask::data_available());
}

LockstepMaster::~LockstepMaster() {
  dds_.delete_reader(done_reader_);
  dds_.delete_writer(clock_writer_);
}

int LockstepMaster::wait_for_followers(double timeout_s, double settle_s, bool (*stop)()) {
  const auto until = Steady::now() + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(timeout_s));
  int active = 0;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      active = static_cast<int>(
          std::count_if(followers_.begin(), followers_.end(), [](const auto& kv) { return kv.second.active; }));
    }
    dds::PublicationMatchedStatus st;
    clock_writer_->get_publication_matched_status(st);
    if (active > 0 && st.current_count >= active) break;
    if (Steady::now() >= until || (stop && stop())) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (active > 0) std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
  return active;
}

std::int64_t LockstepMaster::followers_due_ns(std::int64_t after_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::int64_t t = kNone;
  for (const auto& [name, f] : followers_) {
    if (f.active && !f.excluded && f.next_due_ns > after_ns) t = std::min(t, f.next_due_ns);
  }
  return t;
}

void LockstepMaster::publish(std::int64_t t_ns, std::uint32_t round) {
  pliant::system::Clock c;
  c.ns(t_ns);
  c.real_time_factor(options_.real_time_factor);
  c.mode(pliant::system::ClockMode::CLOCK_LOCKSTEP);
  c.epoch(epoch_);
  c.grant(grant_);
  c.round(round);
  c.run_id(options_.run_id);
  clock_writer_->write(&c);
}

std::uint64_t LockstepMaster::grant(std::int64_t t_ns, bool (*stop)(), bool* stopped) {
  *stopped = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++grant_;
  }
  ++totals_.grants;
  granted_ns_ = t_ns;
  std::uint64_t delivered = 0;
  for (std::uint32_t round = 0;; ++round) {
    ++totals_.rounds;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      round_ = round;
      for (auto& [name, f] : followers_) {
        f.busy_at = Steady::time_point::min();
        f.busy_logged = false;
      }
    }
    publish(t_ns, round);
    const auto started = Steady::now();
    auto sent = started;
    std::uint64_t in_round = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      bool all = true, resend = false;
      in_round = 0;
      const auto now = Steady::now();
      auto deadline = Steady::time_point::max();  // the earliest instant a follower may be excluded
      for (auto& [name, f] : followers_) {
        if (!f.active || f.excluded) continue;
        if (f.epoch == epoch_ && f.grant == grant_ && f.round == round) {
          in_round += f.delivered;
          continue;
        }
        // A busy note for this round restarts the timeout: a killed or stopped follower sends
        // none and is excluded 5 s after its last one.
        const bool noted = f.busy_at > started;
        const auto heard = noted ? f.busy_at : started;
        if (now - heard > kTimeout) {
          f.excluded = true;
          ++totals_.exclusions;
          if (options_.log_exclusions)
            std::fprintf(stderr,
                         "pliant play: lockstep: '%s' did not answer grant %llu (t = %.3f s) round %u within 5 s%s: "
                         "going on without it until it answers\n",
                         name.c_str(), static_cast<unsigned long long>(grant_), static_cast<double>(t_ns) * 1e-9, round,
                         noted ? " of its last busy note" : "");
          continue;
        }
        if (noted && now - started > kTimeout && !f.busy_logged) {
          f.busy_logged = true;
          ++totals_.busy_holds;
          if (options_.log_exclusions)
            std::fprintf(stderr,
                         "pliant play: lockstep: waiting for '%s' past 5 s on grant %llu (t = %.3f s) round %u: it is "
                         "busy in a declared long-running activity (busy notes)\n",
                         name.c_str(), static_cast<unsigned long long>(grant_), static_cast<double>(t_ns) * 1e-9, round);
        }
        // Only a follower that may not have the round (no fresh note) needs it resent.
        if (!noted || now - f.busy_at > kBusyFresh) resend = true;
        deadline = std::min(deadline, heard + kTimeout);
        all = false;
      }
      if (all) break;
      if (stop && stop()) {
        *stopped = true;
        return delivered;
      }
      if (resend && now - sent >= kResend) {
        lock.unlock();
        publish(t_ns, round);
        lock.lock();
        sent = now;
        ++totals_.resends;
      }
      // Notes do not wake this loop: look again at least once per resend period.
      changed_.wait_until(lock, std::min(now + kResend, deadline + std::chrono::milliseconds(1)));  // all false: finite
    }
    delivered += in_round;
    if (round > 0 && in_round == 0) return delivered;  // quiet: everything up to t reached its callback
  }
}

}  // namespace pliant::bag
