// pliant_container's clock hub (clock_hub.hpp): one follower of the sim clock for all the
// container's members.
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "clock_hub.hpp"
#include "lockstep_trace.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace pliant::runtime::hub {
namespace {

namespace dds = eprosima::fastdds::dds;

// A fresh round's members run on the hub's thread and, from kHelperMinMembers of them on, half
// of them on one helper thread (the rest of the deployment waits for the round meanwhile: on 2
// cores the other one is free then). One helper whatever the core count: the members' writes
// share the participant's send path, and two threads already halve the round.
constexpr std::size_t kHelperMinMembers = 4;

/// The helper thread: runs ClockMember::run_here for a batch of members and hands back those
/// it could not run (to be woken instead).
class RoundHelper {
 public:
  RoundHelper() : thread_([this] { loop(); }) {}
  ~RoundHelper() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void start(const ClockSample& s, std::vector<ClockMember*> batch) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sample_ = s;
      batch_ = std::move(batch);
      left_.clear();
      ran_ = 0;
      busy_ = true;
    }
    cv_.notify_all();
  }
  /// Waits for the batch; returns the members not run (`*ran`: those run).
  std::vector<ClockMember*> finish(std::uint64_t* ran) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return !busy_; });
    *ran = ran_;
    return std::move(left_);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [&] { return stop_ || busy_; });
      if (stop_) return;
      const ClockSample s = sample_;
      std::vector<ClockMember*> batch = std::move(batch_);
      lock.unlock();
      std::vector<ClockMember*> left;
      std::uint64_t ran = 0;
      for (ClockMember* m : batch) {
        if (m->run_here(s)) ++ran;
        else left.push_back(m);
      }
      lock.lock();
      left_ = std::move(left);
      ran_ = ran;
      busy_ = false;
      cv_.notify_all();
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  ClockSample sample_;
  std::vector<ClockMember*> batch_, left_;
  std::uint64_t ran_ = 0;
  bool busy_ = false, stop_ = false;
  std::thread thread_;  // last: starts after the state above exists
};

struct Key {
  std::uint64_t epoch = 0, grant = 0;
  std::uint32_t round = 0;
  bool operator==(const Key& o) const { return epoch == o.epoch && grant == o.grant && round == o.round; }
  bool operator!=(const Key& o) const { return !(*this == o); }
};

class ContainerClockHub final : public ClockHub, private dds::DataReaderListener {
 public:
  ContainerClockHub(DdsContext& dds, std::string name, std::string run_id)
      : dds_(dds), name_(std::move(name)), run_id_(std::move(run_id)) {
    started_steady_ns_ = Clock::steady_ns();
    // PLIANT_LOCKSTEP_COMPAT (runner.cpp): every member's executor is woken, as before.
    if (const char* compat = std::getenv("PLIANT_LOCKSTEP_COMPAT"); compat && *compat && std::string(compat) != "0")
      run_here_ = false;
    // The same QoS as a follower process's own endpoints (runner.cpp, open_system_endpoints).
    writer_ = dds_.create_writer(dds_.topic<pliant::system::ClockDone>(topics::kClockDone), "latched");
    reader_ = dds_.create_reader(dds_.topic<pliant::system::Clock>(topics::kClock), "sensor", this,
                                 dds::StatusMask::data_available());
  }
  ~ContainerClockHub() override {
    dds_.delete_reader(reader_);  // no callback runs after this
    std::lock_guard<std::mutex> lock(mutex_);
    if (received_ > 0) {
      const double wall_s = static_cast<double>(Clock::steady_ns() - started_steady_ns_) * 1e-9;
      // Read by tests/bench (the clock's traffic per process): the container's own line.
      std::fprintf(stderr,
                   "[%s] clock hub: received %llu clock samples over %.2f s wall (%.1f/s), sent %llu replies for "
                   "%zu members (%llu member replies, %llu member rounds answered without waking the member, %llu "
                   "run on the hub's thread, %llu by a woken member; %llu busy notes)\n",
                   name_.c_str(), static_cast<unsigned long long>(received_), wall_s,
                   wall_s > 0 ? static_cast<double>(received_) / wall_s : 0.0, static_cast<unsigned long long>(sent_),
                   joined_, static_cast<unsigned long long>(member_reports_), static_cast<unsigned long long>(skipped_),
                   static_cast<unsigned long long>(ran_here_), static_cast<unsigned long long>(woken_),
                   static_cast<unsigned long long>(busy_notes_));
    }
    dds_.delete_writer(writer_);
  }

  bool join(ClockMember* member, const char* name, const char* run_id) override {
    if (run_id_ != (run_id ? run_id : "")) return false;
    std::lock_guard<std::mutex> fan(fanout_mutex_);
    std::lock_guard<std::mutex> lock(mutex_);
    Entry e;
    e.member = member;
    e.name = name ? name : "";
    // By name: the hub runs members' rounds in this order (run_here), whatever order they joined in.
    const auto at = std::upper_bound(entries_.begin(), entries_.end(), e.name,
                                     [](const std::string& n, const Entry& x) { return n < x.name; });
    entries_.insert(at, e);
    ++joined_;
    return true;
  }

  void leave(ClockMember* member) override {
    std::lock_guard<std::mutex> fan(fanout_mutex_);  // no fan-out calls it after this returns
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.member == member; });
    if (it == entries_.end()) return;
    const bool was_active = it->active;
    entries_.erase(it);
    if (was_active) settle_locked(true);
  }

  void done(ClockMember* member, const DoneReport& report) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ++member_reports_;
    const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.member == member; });
    if (it == entries_.end()) return;
    trace_.add("hdone", report.grant, report.round, it - entries_.begin());
    const bool joined = report.active && !it->active;
    const bool changed = report.active != it->active;
    it->active = report.active;
    it->last = report;
    it->answered = Key{report.epoch, report.grant, report.round};
    if (report.epoch != 0) it->ran_epoch = report.epoch;
    if (joined && have_current_ && !answered_current_) {
      // A member that joins while a round is under way runs it too: the container's reply
      // to that round then covers it (a follower process joining is waited for the same way).
      it->member->on_clock(current_sample_);
    }
    settle_locked(changed);
  }

  void busy(ClockMember* member, const DoneReport& report) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const Key key{report.epoch, report.grant, report.round};
    if (!have_current_ || answered_current_ || key != current_) return;  // answered, or a stale note
    const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.member == member; });
    if (it == entries_.end() || !it->active || it->answered == current_) return;
    pliant::system::ClockDone d = reply_locked(key);
    d.round(key.round | kBusyRoundFlag);
    d.delivered(0);  // not a reply: nothing is owed yet
    // Not last_: a resend of the round is answered with the container's reply, never a note.
    if (!writer_->write(&d) && (++write_failures_ == 1 || write_failures_ % 1000 == 0)) {
      std::fprintf(stderr, "[%s] clock hub: busy note write failed on %s (%llu so far)\n", name_.c_str(),
                   topics::kClockDone, static_cast<unsigned long long>(write_failures_));
    }
    ++busy_notes_;
    trace_.add("hbusy", key.grant, key.round, it - entries_.begin());
  }

 private:
  struct Entry {
    ClockMember* member = nullptr;
    std::string name;
    bool active = false;
    Key answered;
    DoneReport last;
    std::uint64_t ran_epoch = 0;  // the master's epoch of the last round the member ran itself
  };

  bool any_active_locked() const {
    return std::any_of(entries_.begin(), entries_.end(), [](const Entry& e) { return e.active; });
  }

  /// Answers the current round once every active member has; otherwise, when the set of
  /// active members changed (`membership`), tells the master (its next due instant, whether
  /// the container follows at all). Holds mutex_.
  void settle_locked(bool membership) {
    const bool active = any_active_locked();
    if (have_current_ && !answered_current_ && active) {
      const bool all = std::all_of(entries_.begin(), entries_.end(),
                                   [&](const Entry& e) { return !e.active || e.answered == current_; });
      if (!all) return;
      answered_current_ = true;
      publish_locked(current_);
      return;
    }
    if (!membership) return;
    // Between rounds (or none yet): a joining member is waited for from the next round on; its
    // reply key is the container's last answered round, or none.
    publish_locked(have_current_ && answered_current_ ? current_ : Key{});
  }

  void publish_locked(const Key& key) {
    pliant::system::ClockDone d = reply_locked(key);
    // Under the hub's lock: replies leave in the order the rounds completed. A write refused by
    // DDS is recovered by the master's resend of the round (answered again from last_).
    if (!writer_->write(&d) && (++write_failures_ == 1 || write_failures_ % 1000 == 0)) {
      std::fprintf(stderr, "[%s] clock hub: reply write failed on %s (%llu so far): the master resends the round\n",
                   name_.c_str(), topics::kClockDone, static_cast<unsigned long long>(write_failures_));
    }
    last_ = d;
    have_last_ = true;
    ++sent_;
    trace_.add("hpub", key.grant, key.round, static_cast<std::int64_t>(d.delivered()));
  }

  /// The container's reply to round `key`: its members' largest clock, their earliest due time,
  /// what those that answered `key` still owe, and whether any is active. Holds mutex_.
  pliant::system::ClockDone reply_locked(const Key& key) const {
    pliant::system::ClockDone d;
    d.name(name_);
    d.run_id(run_id_);
    d.epoch(key.epoch);
    d.grant(key.grant);
    d.round(key.round);
    std::int64_t ns = 0, next_due = std::numeric_limits<std::int64_t>::max();
    std::uint64_t delivered = 0;
    bool active = false;
    for (const Entry& e : entries_) {
      ns = std::max(ns, e.last.ns);
      if (!e.active) continue;
      active = true;
      next_due = std::min(next_due, e.last.next_due_ns);
      if (e.answered == key) delivered += e.last.outstanding;
    }
    d.ns(ns);
    d.next_due_ns(next_due);
    d.delivered(delivered);  // ClockDone::delivered carries the outstanding count (clock.hpp)
    d.active(active);
    return d;
  }

  void on_data_available(dds::DataReader* reader) override {
    pliant::system::Clock sample;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (!sample.run_id().empty() && !run_id_.empty() && sample.run_id() != run_id_) continue;
      const ClockSample s = clock_sample_of(sample);
      // Members are woken with only the fan-out lock held: a woken member that reports at once
      // (done() takes mutex_) does not queue behind the rest of the fan-out, nor behind this
      // thread when the wake-up preempted it (a convoy of 36 members on 2 cores otherwise).
      std::lock_guard<std::mutex> fan(fanout_mutex_);
      std::vector<ClockMember*> wake;
      bool fresh = false;  // a lockstep round seen for the first time (not a resend)
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++received_;
        if (sample.mode() != pliant::system::ClockMode::CLOCK_LOCKSTEP) {
          for (const Entry& e : entries_) wake.push_back(e.member);
        } else {
          trace_.add("hrx", s.grant, s.round, info.source_timestamp.to_ns(), info.reception_timestamp.to_ns());
          fresh = fan_out_locked(s, wake);
        }
      }
      // A fresh round's members run here, one after the other (half of them on the helper
      // thread when there are enough), where their executors are idle (ClockMember::run_here);
      // the others are woken. mutex_ is not held: each member's report takes it (done()), and
      // the last one answers the round. The fan-out lock stays held until all have run, so
      // leave() still waits for every call into a member to end.
      std::uint64_t here = 0, woken = 0;
      if (fresh && run_here_) {
        std::vector<ClockMember*> mine, theirs, left;
        const bool split = wake.size() >= kHelperMinMembers;
        if (split && !helper_) helper_ = std::make_unique<RoundHelper>();
        for (std::size_t i = 0; i < wake.size(); ++i) (split && i % 2 == 1 ? theirs : mine).push_back(wake[i]);
        if (split) helper_->start(s, std::move(theirs));
        for (ClockMember* m : mine) {
          if (m->run_here(s)) ++here;
          else left.push_back(m);
        }
        if (split) {
          std::uint64_t ran = 0;
          for (ClockMember* m : helper_->finish(&ran)) left.push_back(m);
          here += ran;
        }
        wake = std::move(left);
      }
      for (ClockMember* m : wake) {
        m->on_clock(s);
        ++woken;
      }
      if (fresh) {
        std::lock_guard<std::mutex> lock(mutex_);
        ran_here_ += here;
        woken_ += woken;
        trace_.add("hhere", s.grant, s.round, static_cast<std::int64_t>(here), static_cast<std::int64_t>(woken));
      }
    }
  }

  /// A lockstep round arrived: answers it (again) or marks who runs it, in `wake`. Holds mutex_.
  /// Returns whether the round is new (not a resend).
  bool fan_out_locked(const ClockSample& s, std::vector<ClockMember*>& wake) {
    const Key key{s.epoch, s.grant, s.round};
    if (have_current_ && key == current_) {
      // A resend: the master did not get our reply (or matched us late): answer it again;
      // or members are still at it: hand it again to those who have not answered.
      if (answered_current_ && have_last_) {
        writer_->write(&last_);
      } else {
        for (const Entry& e : entries_)
          if (e.answered != key) wake.push_back(e.member);
      }
      return false;
    }
    current_ = key;
    current_sample_ = s;
    have_current_ = true;
    answered_current_ = false;
    for (Entry& e : entries_) {
      // A member that ran a round of this master itself (not just joined) and for which
      // this round is a no-op is answered here, without a wake-up (ClockMember::skip_round).
      std::uint64_t outstanding = 0;
      if (e.active && e.ran_epoch == key.epoch && e.member->skip_round(s, e.last.next_due_ns, &outstanding)) {
        e.answered = key;
        e.last.epoch = key.epoch;
        e.last.grant = key.grant;
        e.last.round = key.round;
        e.last.outstanding = outstanding;
        e.last.ns = std::max(e.last.ns, s.ns);
        ++skipped_;
        continue;
      }
      wake.push_back(e.member);
    }
    trace_.add("hwoke", s.grant, s.round, static_cast<std::int64_t>(wake.size()));
    settle_locked(false);  // every member skipped: the round is answered now
    return true;
  }

  DdsContext& dds_;
  const std::string name_, run_id_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  std::int64_t started_steady_ns_ = 0;

  // Lock order: fanout_mutex_ (the clock reader's thread, join, leave), then mutex_ (state;
  // done() takes only this one).
  std::mutex fanout_mutex_;
  std::mutex mutex_;
  std::vector<Entry> entries_;
  Key current_;
  ClockSample current_sample_;
  bool have_current_ = false, answered_current_ = false;
  pliant::system::ClockDone last_;
  bool have_last_ = false;
  std::uint64_t received_ = 0, sent_ = 0, member_reports_ = 0, write_failures_ = 0, skipped_ = 0;
  std::uint64_t ran_here_ = 0, woken_ = 0;  // member rounds run on this thread / by a woken member
  std::uint64_t busy_notes_ = 0;            // busy notes sent for members (ClockHub::busy)
  bool run_here_ = true;                    // ClockMember::run_here (off: PLIANT_LOCKSTEP_COMPAT)
  std::unique_ptr<RoundHelper> helper_;     // fan-out thread only (under fanout_mutex_)
  std::size_t joined_ = 0;
  trace::LockstepTrace trace_{name_ + ".hub"};
};

}  // namespace

std::unique_ptr<ClockHub> make_container_clock_hub(DdsContext& dds, const std::string& name,
                                                   const std::string& run_id) {
  return std::make_unique<ContainerClockHub>(dds, name, run_id);
}

}  // namespace pliant::runtime::hub
