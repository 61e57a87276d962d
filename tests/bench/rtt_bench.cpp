// Hop latency (issue 19): ping-pong round trips between two processes on this host, every mode
// in ONE run, interleaved (repeat 1: every size x every mode, repeat 2: ..., so that load
// changes hit every mode alike), reported as p50/p99 and as ratios to Cyclone DDS of the same
// repeat (median over repeats, with their min..max).
//
// Modes (each ping-pong answers from the delivering thread: listener / on-sample callback):
//   comp         test_pinger <-> test_relay, two pliant component processes (domain D+1)
//   comp_base    the same with the binaries and QoS file of --baseline DIR (DIR/bin/test_pinger,
//                DIR/bin/test_relay, DIR/pliant_qos.xml): old vs new in one run (topics *_b)
//   raw          raw Fast DDS 2.9, the project's participant and "reliable" profiles (domain D)
//   raw_default  raw Fast DDS 2.9 with its built-in defaults (builtin UDPv4 + SHM transports,
//                default QoS; the reader made RELIABLE like the writer) (domain D)
//   cyclone      Eclipse Cyclone DDS 0.10 C API, reliable, keep-last 100 (domain --cyclone-domain),
//                listener on Cyclone's receive thread (its default synchronous delivery)
//   ddsperf      Debian's `ddsperf pong` + `ddsperf -D 2 ping size S` per batch (domain
//                --cyclone-domain), Cyclone's own tool as shipped; its half round trips doubled.
//                Left out when ddsperf is not in PATH (default modes only); no frames
// Every Fast DDS process here links the runtime, so it has the runtime's thread-id cache for
// Fast DDS (components/runtime/src/dds.cpp); PLIANT_FASTDDS_TID_CACHE=off for a whole run turns
// it off. All modes carry test::Payload (unbounded: no data sharing) with the "reliable"
// semantics, frames too (the camera's own path, sensing::Image over data sharing, is
// container_bench's and dlo_latency's).
// Probes (--probes), one stage of the raw path changed each (docs/performance.md):
//   cyclone_kl1  cyclone with keep-last 1 (ddsperf's ping/pong history)
//   udp_floor    two processes on a UDP loopback socket, blocking recv: the OS's wake-up floor
//   raw_nsd0     raw with Fast DDS's default nackSupressionDuration 0 (the profile has 5 ms): the
//                reliable writer's timer fired on the event thread at every write
//   raw_tidsys   raw, the echo process with PLIANT_FASTDDS_TID_CACHE=off: Fast DDS's own
//                syscall(gettid) per WriterProxy assertion (components/runtime/src/dds.cpp)
//   raw_be       raw with the "sensor" profiles (best effort: no reliable protocol)
//   raw_nopack   raw with DisablePositiveACKs (reliable: NACKs repair, no ACK per sample)
//   raw_udp      raw on the UDP-only participant (PLIANT_TRANSPORT=udp): no SHM transport
//   raw_async    raw with ASYNCHRONOUS publish mode (a flow-controller thread per send)
//   raw_hop      raw, but each side takes and answers on a user thread woken by the listener
//                (one thread hop per delivery, what the runtime avoids)
//   raw_pose     raw with a bounded type (common::PoseStamped, ~120 B) instead of Payload
//   raw_ds       raw_pose with data-sharing delivery (bounded history: depth 16, 32 samples)
//   raw_spin     raw with one thread per side yielding in a loop (no CPU of the pair idles: the
//                cost of waking an idle CPU; burns both cores)
// Per mode the echo side's CPU time and scheduler runs per round trip (/proc/<pid>/task/*/schedstat)
// are printed: work per hop, wake-ups per hop.
//
//   build/bench/runtime_rtt_bench [--count N] [--frame-count N] [--repeats R]
//       [--sizes 16,4096,65536,frame] [--modes comp,raw,raw_default,cyclone,ddsperf] [--probes]
//       [--baseline DIR] [--domain D] [--cyclone-domain C] [--fifo P] [--smoke]
//   --fifo P: the bench and every process it starts run SCHED_FIFO P (needs CAP_SYS_NICE): on a
//   loaded machine the ratios then no longer depend on the others' load (docs/performance.md
//   "Stability of the ratios"); without it they carry the load of the moment.
//   domains D (raw), D+1 (components), C (Cyclone); defaults 53, 54, 57. "frame" is a camera
//   frame, 1936 x 1456 x 3 B. --smoke: exit 1 unless every mode timed every round trip with
//   0 < p50 <= p99 (tests/bench/CMakeLists.txt runs it for a few hundred round trips).
#include <dds/dds.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "test_types_cyclone.h"  // Cyclone's idlc output of tests/idl/test_types.idl (C)

namespace fdds = eprosima::fastdds::dds;
using pliant::runtime::Clock;
using pliant::runtime::DdsContext;
using pliant::runtime::DdsOptions;
using pliant::test::Payload;

namespace {

constexpr std::size_t kFrameBytes = 1936u * 1456u * 3u;
constexpr std::int64_t kBatchTimeoutNs = 120'000'000'000LL;

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// ---------------------------------------------------------------------------------------
// The ping side's bookkeeping, shared by every mode: one ping in flight, the next sent from
// the delivering thread as soon as its echo arrives; a ping lost (should not happen: reliable)
// is re-sent after 1 s.
class PingState {
 public:
  using Send = std::function<void(std::uint64_t id, std::int64_t sent_ns)>;
  void start(int total, int warmup, Send send) {
    std::lock_guard<std::mutex> lock(mutex_);
    total_ = total;
    warmup_ = warmup;
    send_ = std::move(send);
    rtts_.clear();
    rtts_.reserve(static_cast<std::size_t>(total));
    answered_ = 0;
    done_ = false;
    send_locked();
  }
  void on_pong(std::uint64_t id, std::int64_t sent_ns) {
    const std::int64_t now = Clock::steady_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    if (done_ || !send_ || static_cast<std::int64_t>(id) != next_id_ - 1) return;  // late echo of a re-send
    if (++answered_ > warmup_) rtts_.push_back(static_cast<double>(now - sent_ns) * 1e-3);
    if (answered_ >= total_) {
      done_ = true;
      cv_.notify_all();
      return;
    }
    send_locked();
  }
  /// Waits for the batch; returns the sorted round trips (us).
  std::vector<double> wait(const std::string& what) {
    std::unique_lock<std::mutex> lock(mutex_);
    const std::int64_t deadline = Clock::steady_ns() + kBatchTimeoutNs;
    std::int64_t seen = next_id_;
    while (!done_) {
      if (Clock::steady_ns() > deadline) throw std::runtime_error(what + ": the batch did not finish within 120 s");
      cv_.wait_for(lock, std::chrono::seconds(1), [&] { return done_; });
      if (!done_ && next_id_ == seen) {  // nothing came back for 1 s: re-send the ping in flight
        --next_id_;
        send_locked();
      }
      seen = next_id_;
    }
    send_ = nullptr;
    std::sort(rtts_.begin(), rtts_.end());
    return rtts_;
  }

 private:
  void send_locked() {
    const std::uint64_t id = static_cast<std::uint64_t>(next_id_++);
    send_(id, Clock::steady_ns());
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<double> rtts_;
  Send send_;
  std::int64_t next_id_ = 0, answered_ = 0, total_ = 0, warmup_ = 0;
  bool done_ = false;
};

// ---------------------------------------------------------------------------------------
// Raw Fast DDS: one participant with a writer and a reader, configured by a named variant.

struct FastVariant {
  const char* name;
  bool defaults;            // Fast DDS's built-in participant and endpoint QoS, no pliant profile
  const char* transport;    // pliant participant choice ("" = the default shm+udp)
  const char* profile;      // pliant writer/reader profile
  bool async;               // ASYNCHRONOUS publish mode
  bool hop;                 // take and answer on a user thread, not in the listener
  bool pose;                // a bounded type (common::PoseStamped, 120 B serialised) instead of Payload
  bool datasharing;         // data-sharing delivery (bounded types), the history bounded for its pool
  bool spin;                // a thread per side that yields in a loop, so no CPU of the pair idles
  bool no_positive_acks;    // DisablePositiveACKs on writer and reader (NACKs only)
  int nack_suppression_ms;  // >= 0: the writer's nackSupressionDuration (Fast DDS's default is 0); -1: the profile's
};

const FastVariant kFastVariants[] = {
    {"raw", false, "", "reliable", false, false, false, false, false, false, -1},
    {"raw_default", true, "", "", false, false, false, false, false, false, -1},
    {"raw_be", false, "", "sensor", false, false, false, false, false, false, -1},
    {"raw_udp", false, "udp", "reliable", false, false, false, false, false, false, -1},
    {"raw_async", false, "", "reliable", true, false, false, false, false, false, -1},
    {"raw_hop", false, "", "reliable", false, true, false, false, false, false, -1},
    {"raw_pose", false, "", "reliable", false, false, true, false, false, false, -1},
    {"raw_ds", false, "", "reliable", false, false, true, true, false, false, -1},
    {"raw_spin", false, "", "reliable", false, false, false, false, true, false, -1},
    {"raw_nopack", false, "", "reliable", false, false, false, false, false, true, -1},
    {"raw_nsd0", false, "", "reliable", false, false, false, false, false, false, 0},
};

// The fields the ping-pong uses, per sample type.
template <class T>
struct Access;
template <>
struct Access<Payload> {
  static std::uint64_t id(const Payload& p) { return p.id(); }
  static std::int64_t sent(const Payload& p) { return p.sent_ns(); }
  static void set(Payload& p, std::uint64_t id, std::int64_t t) {
    p.id(id);
    p.sent_ns(t);
  }
  static void size(Payload& p, std::size_t n) { p.data().assign(n, 0x5a); }
};
template <>
struct Access<pliant::common::PoseStamped> {
  using T = pliant::common::PoseStamped;
  static std::uint64_t id(const T& p) { return p.header().seq(); }
  static std::int64_t sent(const T& p) { return p.header().stamp_ns(); }
  static void set(T& p, std::uint64_t id, std::int64_t t) {
    p.header().seq(id);
    p.header().stamp_ns(t);
  }
  static void size(T& p, std::size_t) { p.header().frame_id("bench"); }
};

const FastVariant* fast_variant(const std::string& name) {
  for (const auto& v : kFastVariants)
    if (name == v.name) return &v;
  return nullptr;
}

class FastEndpointBase {
 public:
  virtual ~FastEndpointBase() = default;
  virtual bool matched() const = 0;
  /// Sends a ping of `size` bytes (Payload) with this id and send time.
  virtual void send(std::uint64_t id, std::int64_t t, std::size_t size) = 0;
};

/// Listener that hands each sample to `on_sample`, in the listener (or, for a hop variant, on
/// a user thread it wakes).
template <class T>
class FastEndpoint : public FastEndpointBase, public fdds::DataReaderListener {
 public:
  using OnSample = std::function<void(T&)>;
  FastEndpoint(const FastVariant& v, int domain, const std::string& out_topic, const std::string& in_topic,
               const std::string& mode, OnSample on_sample)
      : variant_(v), on_sample_(std::move(on_sample)) {
    const std::string suffix = "_" + mode;
    if (v.defaults) {
      auto* factory = fdds::DomainParticipantFactory::get_instance();
      fdds::DomainParticipantQos pq;  // constructed: Fast DDS's built-in default, not the XML default profile
      pq.name(std::string("rtt_") + v.name);
      raw_participant_ = factory->create_participant(domain, pq);
      if (!raw_participant_) throw std::runtime_error("cannot create a default participant");
      fdds::TypeSupport type(new typename pliant::idl::TypeTraits<T>::PubSubType());
      type.register_type(raw_participant_);
      publisher_ = raw_participant_->create_publisher(fdds::PublisherQos());
      subscriber_ = raw_participant_->create_subscriber(fdds::SubscriberQos());
      auto* out = raw_participant_->create_topic(out_topic + suffix, type.get_type_name(), fdds::TopicQos());
      auto* in = raw_participant_->create_topic(in_topic + suffix, type.get_type_name(), fdds::TopicQos());
      fdds::DataWriterQos wq;
      fdds::DataReaderQos rq;
      rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;  // the writer's default; the reader's is best effort
      writer_ = publisher_->create_datawriter(out, wq);
      reader_ = subscriber_->create_datareader(in, rq, this, mask());
    } else {
      DdsOptions o;
      o.domain = domain;
      o.participant_name = std::string("rtt_") + v.name;
      o.transport = v.transport;
      ctx_ = std::make_unique<DdsContext>(o);
      publisher_ = ctx_->publisher();
      subscriber_ = ctx_->subscriber();
      fdds::DataWriterQos wq;
      fdds::DataReaderQos rq;
      if (publisher_->get_datawriter_qos_from_profile(v.profile, wq) != ReturnCode_t::RETCODE_OK ||
          subscriber_->get_datareader_qos_from_profile(v.profile, rq) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error(std::string("no QoS profile '") + v.profile + "' in the profiles file");
      if (v.async) wq.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
      if (v.nack_suppression_ms >= 0)
        wq.reliable_writer_qos().times.nackSupressionDuration =
            eprosima::fastrtps::Duration_t(0, static_cast<std::uint32_t>(v.nack_suppression_ms) * 1'000'000u);
      if (v.no_positive_acks) {
        wq.reliable_writer_qos().disable_positive_acks.enabled = true;
        wq.reliable_writer_qos().disable_positive_acks.duration = eprosima::fastrtps::Duration_t(0, 100'000'000);
        rq.reliable_reader_qos().disable_positive_ACKs.enabled = true;
      }
      if (v.datasharing) {
        // The pool holds max_samples + extra_samples of the type's size: bounded history.
        for (auto* h : {&wq.history(), &rq.history()}) h->depth = 16;
        for (auto* l : {&wq.resource_limits(), &rq.resource_limits()}) {
          l->max_samples = 32;
          l->max_instances = 1;
          l->max_samples_per_instance = 32;
          l->allocated_samples = 32;
        }
        wq.resource_limits().extra_samples = 2;
        wq.data_sharing().automatic();
        rq.data_sharing().automatic();
        wq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
        rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
      }
      writer_ = publisher_->create_datawriter(ctx_->topic<T>(out_topic + suffix), wq);
      reader_ = subscriber_->create_datareader(ctx_->topic<T>(in_topic + suffix), rq, this, mask());
    }
    if (!writer_ || !reader_) throw std::runtime_error(std::string("cannot create the endpoints of ") + v.name);
    if (v.hop) hop_thread_ = std::thread([this] { hop_loop(); });
    if (v.spin)
      spin_thread_ = std::thread([this] {
        while (!spin_stop_.load(std::memory_order_relaxed)) std::this_thread::yield();
      });
  }
  ~FastEndpoint() override {
    spin_stop_ = true;
    if (spin_thread_.joinable()) spin_thread_.join();
    if (hop_thread_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(hop_mutex_);
        stopping_ = true;
      }
      hop_cv_.notify_one();
      hop_thread_.join();
    }
    subscriber_->delete_datareader(reader_);  // no listener call after this
    publisher_->delete_datawriter(writer_);
    if (raw_participant_) {
      raw_participant_->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(raw_participant_);
    }
  }
  void write(T& p) { writer_->write(&p); }
  void send(std::uint64_t id, std::int64_t t, std::size_t size) override {
    if (size != size_) {
      Access<T>::size(ping_, size);
      size_ = size;
    }
    Access<T>::set(ping_, id, t);
    writer_->write(&ping_);
  }
  bool matched() const override {
    fdds::PublicationMatchedStatus pub;
    fdds::SubscriptionMatchedStatus sub;
    writer_->get_publication_matched_status(pub);
    reader_->get_subscription_matched_status(sub);
    return pub.current_count > 0 && sub.current_count > 0;
  }

  void on_data_available(fdds::DataReader*) override {
    if (variant_.hop) {
      {
        std::lock_guard<std::mutex> lock(hop_mutex_);
        hop_pending_ = true;
      }
      hop_cv_.notify_one();
      return;
    }
    take_all();
  }

 private:
  static fdds::StatusMask mask() { return fdds::StatusMask::data_available(); }
  void take_all() {
    fdds::SampleInfo info;
    while (reader_->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) on_sample_(sample_);
  }
  void hop_loop() {
    std::unique_lock<std::mutex> lock(hop_mutex_);
    for (;;) {
      hop_cv_.wait(lock, [&] { return hop_pending_ || stopping_; });
      if (stopping_) return;
      hop_pending_ = false;
      lock.unlock();
      take_all();
      lock.lock();
    }
  }
  const FastVariant& variant_;
  OnSample on_sample_;
  std::unique_ptr<DdsContext> ctx_;
  fdds::DomainParticipant* raw_participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  T sample_, ping_;
  std::size_t size_ = static_cast<std::size_t>(-1);
  std::thread hop_thread_, spin_thread_;
  std::atomic<bool> spin_stop_{false};
  std::mutex hop_mutex_;
  std::condition_variable hop_cv_;
  bool hop_pending_ = false, stopping_ = false;
};

void wait_sigterm() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  int sig = 0;
  sigwait(&s, &sig);
}

template <class T>
int fast_echo_of(const FastVariant& v, int domain, const std::string& mode) {
  FastEndpoint<T>* self = nullptr;
  FastEndpoint<T> ep(v, domain, "pong", "ping", mode, [&self](T& p) { self->write(p); });
  self = &ep;
  wait_sigterm();
  return 0;
}
int fast_echo(const FastVariant& v, int domain, const std::string& mode) {
  return v.pose ? fast_echo_of<pliant::common::PoseStamped>(v, domain, mode) : fast_echo_of<Payload>(v, domain, mode);
}

template <class T>
std::unique_ptr<FastEndpointBase> fast_ping(const FastVariant& v, int domain, const std::string& mode, PingState* st) {
  return std::make_unique<FastEndpoint<T>>(v, domain, "ping", "pong", mode,
                                           [st](T& p) { st->on_pong(Access<T>::id(p), Access<T>::sent(p)); });
}

// ---------------------------------------------------------------------------------------
// Cyclone DDS: the same pattern with the C API (types from idlc).

dds_qos_t* cyclone_qos(int depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

/// History depth of a Cyclone mode: "cyclone" keeps 100 like the "reliable" profile,
/// "cyclone_kl1" keeps 1 like ddsperf's ping/pong endpoints.
int cyclone_depth(const std::string& mode) { return mode == "cyclone_kl1" ? 1 : 100; }

// Cyclone delivers data of a (non-builtin) proxy writer on its receive thread by default
// (Internal/SynchronousDeliveryPriorityThreshold 0, latency budget 0), so the listener and the
// answer's dds_write run there: the same pattern as the Fast DDS modes, no delivery-queue hop.
struct CycloneEndpoint {
  using OnSample = std::function<void(const pliant_test_Payload&)>;
  CycloneEndpoint(int domain, const std::string& out_topic, const std::string& in_topic, int depth,
                  OnSample on_sample)
      : on_sample(std::move(on_sample)) {
    participant = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    if (participant < 0) throw std::runtime_error(std::string("cyclone participant: ") + dds_strretcode(participant));
    dds_qos_t* q = cyclone_qos(depth);
    const dds_entity_t out =
        dds_create_topic(participant, &pliant_test_Payload_desc, out_topic.c_str(), nullptr, nullptr);
    const dds_entity_t in = dds_create_topic(participant, &pliant_test_Payload_desc, in_topic.c_str(), nullptr, nullptr);
    writer = dds_create_writer(participant, out, q, nullptr);
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &CycloneEndpoint::data_available);
    reader = dds_create_reader(participant, in, q, l);
    dds_delete_listener(l);
    dds_delete_qos(q);
    if (out < 0 || in < 0 || writer < 0 || reader < 0) throw std::runtime_error("cannot create the Cyclone endpoints");
  }
  ~CycloneEndpoint() { dds_delete(participant); }
  static void data_available(dds_entity_t rd, void* arg) {
    auto* self = static_cast<CycloneEndpoint*>(arg);
    void* buf[1] = {nullptr};
    dds_sample_info_t info;
    while (dds_take(rd, buf, &info, 1, 1) > 0) {
      if (info.valid_data) self->on_sample(*static_cast<const pliant_test_Payload*>(buf[0]));
      dds_return_loan(rd, buf, 1);
      buf[0] = nullptr;
    }
  }
  bool matched() const {
    dds_publication_matched_status_t pub;
    dds_subscription_matched_status_t sub;
    dds_get_publication_matched_status(writer, &pub);
    dds_get_subscription_matched_status(reader, &sub);
    return pub.current_count > 0 && sub.current_count > 0;
  }
  OnSample on_sample;
  dds_entity_t participant = 0, writer = 0, reader = 0;
};

int cyclone_echo(int domain, const std::string& mode) {
  dds_entity_t writer = 0;
  CycloneEndpoint ep(domain, "pong_" + mode, "ping_" + mode, cyclone_depth(mode),
                     [&writer](const pliant_test_Payload& p) { dds_write(writer, &p); });
  writer = ep.writer;
  wait_sigterm();
  return 0;
}

// ---------------------------------------------------------------------------------------
// ddsperf (Debian's cyclonedds-tools): Cyclone's own latency tool, run as it is. `ddsperf pong`
// stays up as the echo; each batch is `ddsperf -D 2 ping size S` (its first ping leaves 1 s
// after start, so the batch is ~1 s of back-to-back round trips, 20-35 thousand at 16 B). Its
// KS topic is keyed, keep-last 1, reliable, answered from a listener on the receive thread, S
// bytes including its 12-byte fixed part. ddsperf prints HALF the round trip
// ((t_receive - t_send) / 2, ddsperf.c process_pong): doubled here, so that its figures are
// round trips like every other mode's.

std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const std::string f = dir + "/" + name;
    if (!dir.empty() && ::access(f.c_str(), X_OK) == 0) return f;
  }
  return {};
}

struct DdsperfBatch {
  double p50 = 0, p99 = 0, count = 0;  // round trips (us), and how many ddsperf counted
};

/// One `ddsperf ping` run; the last statistics line it printed ("... size S mean Xus min Xus
/// 50% Xus 90% Xus 99% Xus max Xus cnt N"), halves doubled.
DdsperfBatch ddsperf_ping(const std::string& ddsperf, int domain, std::size_t size) {
  const std::string cmd = ddsperf + " -i " + std::to_string(domain) + " -D 2 ping size " + std::to_string(size) +
                          " 2>/dev/null";
  FILE* f = ::popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("cannot run " + cmd);
  DdsperfBatch b;
  char line[1024];
  while (std::fgets(line, sizeof line, f)) {
    const char* s = std::strstr(line, " 50% ");
    const char* n = std::strstr(line, " cnt ");
    const char* q = std::strstr(line, " 99% ");
    if (!s || !n || !q) continue;
    b.p50 = 2 * std::atof(s + 5);
    b.p99 = 2 * std::atof(q + 5);
    b.count = std::atof(n + 5);
  }
  const int rc = ::pclose(f);
  if (rc != 0 || b.count <= 0)
    throw std::runtime_error("'" + cmd + "' exited with status " + std::to_string(rc) + " without a latency line");
  return b;
}

// ---------------------------------------------------------------------------------------
// UDP floor: a blocking socket pair on loopback, no middleware.

int udp_echo(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return 1;
  std::vector<char> buf(70000);
  for (;;) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n > 0) ::sendto(fd, buf.data(), static_cast<std::size_t>(n), 0, reinterpret_cast<sockaddr*>(&from), len);
  }
}

std::vector<double> udp_ping(int port, std::size_t size, int count, int warmup) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{0, 200000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::vector<char> buf(std::max<std::size_t>(size, 16), 0x5a);
  std::vector<double> rtts;
  for (int i = 0; i < count + warmup;) {
    const std::int64_t t0 = Clock::steady_ns();
    ::sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    if (::recv(fd, buf.data(), buf.size(), 0) <= 0) continue;  // echo not up yet, or lost: again
    if (i++ >= warmup) rtts.push_back(static_cast<double>(Clock::steady_ns() - t0) * 1e-3);
  }
  ::close(fd);
  std::sort(rtts.begin(), rtts.end());
  return rtts;
}

// ---------------------------------------------------------------------------------------
// Processes.

pid_t spawn(const std::vector<std::string>& args, const std::string& qos_file = {},
            const std::vector<std::pair<std::string, std::string>>& env = {}, bool quiet_stdout = false) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!qos_file.empty()) ::setenv("PLIANT_QOS_FILE", qos_file.c_str(), 1);
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    if (!std::getenv("BENCH_VERBOSE")) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) ::dup2(devnull, 2);
    }
    if (quiet_stdout) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) ::dup2(devnull, 1);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
}

/// Sum over the threads of `pid`: CPU ns and scheduler runs (/proc/<pid>/task/*/schedstat).
struct CpuSample {
  double cpu_ns = 0, runs = 0;
};
CpuSample cpu_of(pid_t pid) {
  CpuSample s;
  std::error_code ec;
  for (const auto& t : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream f(t.path() / "schedstat");
    double run = 0, wait = 0, slices = 0;
    if (f >> run >> wait >> slices) {
      s.cpu_ns += run;
      s.runs += slices;
    }
  }
  return s;
}

// A component pinger/relay pair: the relay stays up, a pinger runs per batch.
struct ComponentPair {
  std::string bin, qos_file, suffix;  // suffix: topic and instance-name suffix ("" or "_b")
  pid_t relay = 0;
  void start(int domain) {
    relay = spawn({bin + "/test_relay", "--name", "relay" + suffix, "--domain", std::to_string(domain), "--autostart",
                   "--remap", "in=ping" + suffix, "--remap", "out=pong" + suffix},
                  qos_file);
  }
  std::vector<std::string> pinger_args(int domain, std::size_t size, int count, int warmup) const {
    return {bin + "/test_pinger", "--name", "pinger" + suffix, "--domain", std::to_string(domain), "--autostart",
            "--remap", "out=ping" + suffix, "--remap", "in=pong" + suffix, "--param", "size=" + std::to_string(size),
            "--param", "count=" + std::to_string(count), "--param", "warmup=" + std::to_string(warmup)};
  }
};

struct Result {
  double p50 = 0, p99 = 0, cpu_us_per_rt = 0, runs_per_rt = 0;
  std::size_t timed = 0;
};

class ResultReader {
 public:
  explicit ResultReader(DdsContext& ctx)
      : reader_(ctx.create_reader(ctx.topic<pliant::system::TaskResult>(pliant::runtime::topics::kTaskResult),
                                  "latched")) {}
  /// Waits for a task result of `source`; {p50, p99}.
  std::pair<double, double> wait(const std::string& source, pid_t pid) {
    const std::int64_t deadline = Clock::steady_ns() + kBatchTimeoutNs;
    while (Clock::steady_ns() < deadline) {
      pliant::system::TaskResult r;
      fdds::SampleInfo info;
      while (reader_->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || r.source() != source) continue;
        std::pair<double, double> out{0, 0};
        for (const auto& f : r.figures()) {
          if (f.name() == "p50_us") out.first = f.value();
          if (f.name() == "p99_us") out.second = f.value();
        }
        return out;
      }
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid)
        throw std::runtime_error(source + " exited (status " + std::to_string(status) + ") without a result");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    throw std::runtime_error(source + " did not report within 120 s");
  }

 private:
  fdds::DataReader* reader_;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) out.push_back(tok);
  return out;
}

std::string size_name(std::size_t size) { return size == kFrameBytes ? "frame" : std::to_string(size); }

double load_average() {
  std::ifstream f("/proc/loadavg");
  double l = 0;
  f >> l;
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 2000, frame_count = 30, warmup = 100, repeats = 5, domain = 53, cyclone_domain = 57;
  bool smoke = false, probes = false;
  int fifo = 0;  // --fifo P: SCHED_FIFO P for the bench and everything it starts
  std::string baseline;
  std::vector<std::size_t> sizes{16, 4096, 65536, kFrameBytes};
  std::vector<std::string> modes{"comp", "raw", "raw_default", "cyclone", "ddsperf"};
  bool modes_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--fast-echo") {
      const FastVariant* v = fast_variant(next());
      const int d = std::stoi(next());
      return v ? fast_echo(*v, d, next()) : 2;
    }
    if (a == "--cyclone-echo") {
      const int d = std::stoi(next());
      return cyclone_echo(d, next());
    }
    if (a == "--udp-echo") return udp_echo(std::stoi(next()));
    if (a == "--count") count = std::stoi(next());
    else if (a == "--frame-count") frame_count = std::stoi(next());
    else if (a == "--warmup") warmup = std::stoi(next());
    else if (a == "--repeats") repeats = std::stoi(next());
    else if (a == "--domain") domain = std::stoi(next());
    else if (a == "--cyclone-domain") cyclone_domain = std::stoi(next());
    else if (a == "--baseline") baseline = next();
    else if (a == "--smoke") smoke = true;
    else if (a == "--fifo") fifo = std::stoi(next());
    else if (a == "--probes") probes = true;
    else if (a == "--modes") modes = split(next()), modes_given = true;
    else if (a == "--sizes") {
      sizes.clear();
      for (const auto& t : split(next())) sizes.push_back(t == "frame" ? kFrameBytes : std::stoul(t));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--count N] [--frame-count N] [--warmup N] [--repeats R] [--sizes 16,4096,65536,frame]\n"
                   "          [--modes comp,comp_base,raw,raw_default,cyclone,ddsperf,...] [--probes] [--baseline DIR]\n"
                   "          [--domain D] [--cyclone-domain C] [--fifo P] [--smoke]\n",
                   argv[0]);
      return 2;
    }
  }
  if (fifo > 0) {
    // Before any thread or child exists: Fast DDS's threads, the echo processes, the pingers
    // and ddsperf all inherit it (no SCHED_RESET_ON_FORK), so every mode runs ahead of the
    // machine's other (SCHED_OTHER) work and the ratios stop depending on the load.
    sched_param sp{};
    sp.sched_priority = fifo;
    if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      std::fprintf(stderr, "runtime_rtt_bench: --fifo %d refused (%s; needs CAP_SYS_NICE)\n", fifo,
                   std::strerror(errno));
      return 2;
    }
  }
  if (!baseline.empty() && !modes_given) modes.insert(modes.begin() + 1, "comp_base");
  const std::string ddsperf = find_in_path("ddsperf");
  if (ddsperf.empty() && !modes_given) {
    modes.erase(std::remove(modes.begin(), modes.end(), "ddsperf"), modes.end());
    std::fprintf(stderr, "runtime_rtt_bench: no ddsperf in PATH (Debian cyclonedds-tools): mode ddsperf left out\n");
  }
  if (probes)
    for (const char* p :
         {"cyclone_kl1", "udp_floor", "raw_nsd0", "raw_tidsys", "raw_be", "raw_nopack", "raw_udp", "raw_async", "raw_hop", "raw_pose",
          "raw_ds", "raw_spin"})
      modes.push_back(p);
  for (const auto& m : modes) {
    if (m != "comp" && m != "comp_base" && m != "cyclone" && m != "cyclone_kl1" && m != "ddsperf" &&
        m != "udp_floor" && m != "raw_tidsys" && !fast_variant(m)) {
      std::fprintf(stderr, "unknown mode '%s'\n", m.c_str());
      return 2;
    }
    if (m == "comp_base" && baseline.empty()) {
      std::fprintf(stderr, "mode comp_base needs --baseline DIR\n");
      return 2;
    }
    if (m == "ddsperf" && ddsperf.empty()) {
      std::fprintf(stderr, "mode ddsperf needs Debian's ddsperf (cyclonedds-tools) in PATH\n");
      return 2;
    }
  }

  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string bin = (std::filesystem::path(self).parent_path().parent_path() / "bin").string();
  const int udp_port = 40000 + domain * 10 + static_cast<int>(::getpid() % 10);

  // Everything up once: echo processes, ping endpoints, relays; matched before the first batch.
  std::map<std::string, pid_t> echo_pid;
  std::map<std::string, std::unique_ptr<PingState>> state;
  std::map<std::string, std::unique_ptr<FastEndpointBase>> fast;
  std::map<std::string, std::unique_ptr<CycloneEndpoint>> cyclone;
  std::map<std::string, ComponentPair> comps;
  DdsOptions driver_options;
  driver_options.domain = domain + 1;
  driver_options.participant_name = "rtt_bench_driver";
  DdsContext driver(driver_options);
  ResultReader results(driver);
  pliant_test_Payload cping{};
  std::vector<std::uint8_t> cbuf;

  int status = 0;
  try {
    for (const auto& m : modes) {
      state[m] = std::make_unique<PingState>();
      if (m == "comp" || m == "comp_base") {
        ComponentPair c;
        c.bin = m == "comp" ? bin : baseline + "/bin";
        c.qos_file = m == "comp" ? std::string() : baseline + "/pliant_qos.xml";
        c.suffix = m == "comp" ? "" : "_b";
        c.start(domain + 1);
        echo_pid[m] = c.relay;
        comps[m] = c;
      } else if (m == "cyclone" || m == "cyclone_kl1") {
        echo_pid[m] = spawn({self, "--cyclone-echo", std::to_string(cyclone_domain), m});
        PingState* st = state[m].get();
        cyclone[m] = std::make_unique<CycloneEndpoint>(
            cyclone_domain, "ping_" + m, "pong_" + m, cyclone_depth(m),
            [st](const pliant_test_Payload& p) { st->on_pong(p.id, p.sent_ns); });
      } else if (m == "ddsperf") {
        echo_pid[m] = spawn({ddsperf, "-i", std::to_string(cyclone_domain), "pong"}, {}, {}, true);
      } else if (m == "udp_floor") {
        echo_pid[m] = spawn({self, "--udp-echo", std::to_string(udp_port)});
      } else {
        // raw_tidsys: the echo with the runtime's thread-id cache off (dds.cpp), the ping with it.
        const std::string variant = m == "raw_tidsys" ? "raw" : m;
        echo_pid[m] = spawn({self, "--fast-echo", variant, std::to_string(domain), m}, {},
                            {{"PLIANT_FASTDDS_TID_CACHE", m == "raw_tidsys" ? "off" : "on"}});
        const FastVariant& v = *fast_variant(variant);
        fast[m] = v.pose ? fast_ping<pliant::common::PoseStamped>(v, domain, m, state[m].get())
                         : fast_ping<Payload>(v, domain, m, state[m].get());
      }
    }
    const std::int64_t match_deadline = Clock::steady_ns() + 30'000'000'000LL;
    for (auto& [m, ep] : fast) {
      while (!ep->matched()) {
        if (Clock::steady_ns() > match_deadline) throw std::runtime_error(m + ": the echo did not match within 30 s");
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    }
    for (auto& [m, ep] : cyclone) {
      while (!ep->matched()) {
        if (Clock::steady_ns() > match_deadline) throw std::runtime_error(m + ": the echo did not match within 30 s");
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    }

    // results[size][mode] = one Result per repeat
    std::map<std::size_t, std::map<std::string, std::vector<Result>>> all;
    const double load_before = load_average();
    std::printf("# runtime_rtt_bench: %d repeat(s), %d round trips per batch (%d for frames), load %.2f, %s\n",
                repeats, count, frame_count, load_before,
                fifo > 0 ? ("SCHED_FIFO " + std::to_string(fifo) + " for every process").c_str()
                         : "default scheduling");
    std::fflush(stdout);
    for (int r = 0; r < repeats; ++r) {
      for (std::size_t size : sizes) {
        const bool frame = size >= (1u << 20);
        const int n = frame ? frame_count : count;
        const int w = frame ? std::min(warmup, 3) : warmup;
        cbuf.assign(size, 0x5a);
        cping.data._buffer = cbuf.data();
        cping.data._length = cping.data._maximum = static_cast<std::uint32_t>(size);
        cping.data._release = false;
        for (const auto& m : modes) {
          Result res;
          const CpuSample c0 = cpu_of(echo_pid[m]);
          if (m == "comp" || m == "comp_base") {
            const auto& c = comps[m];
            const pid_t pinger = spawn(c.pinger_args(domain + 1, size, n, w), c.qos_file);
            const CpuSample relay0 = cpu_of(echo_pid[m]);  // relay's share: from the pinger's start
            auto [p50, p99] = results.wait("pinger" + c.suffix, pinger);
            const CpuSample c1 = cpu_of(echo_pid[m]);
            stop(pinger);
            res.p50 = p50;
            res.p99 = p99;
            res.timed = static_cast<std::size_t>(n);
            res.cpu_us_per_rt = (c1.cpu_ns - relay0.cpu_ns) * 1e-3 / (n + w);
            res.runs_per_rt = (c1.runs - relay0.runs) / (n + w);
          } else {
            std::vector<double> rtts;
            if (m == "udp_floor") {
              if (size > 65000) continue;  // one datagram at most
              rtts = udp_ping(udp_port, size, n, w);
            } else if (m == "ddsperf") {
              if (frame || size < 12) continue;  // KS needs >= 12 B; frames: not ddsperf's case here
              const DdsperfBatch b = ddsperf_ping(ddsperf, cyclone_domain, size);
              const CpuSample c1 = cpu_of(echo_pid[m]);
              res.p50 = b.p50;
              res.p99 = b.p99;
              res.timed = static_cast<std::size_t>(b.count);
              res.cpu_us_per_rt = (c1.cpu_ns - c0.cpu_ns) * 1e-3 / b.count;
              res.runs_per_rt = (c1.runs - c0.runs) / b.count;
              if (smoke && !(res.p50 > 0 && res.p50 <= res.p99)) {
                std::fprintf(stderr, "ddsperf %s: p50 %.1f p99 %.1f us\n", size_name(size).c_str(), res.p50, res.p99);
                status = 1;
              }
              all[size][m].push_back(res);
              continue;
            } else if (m == "cyclone" || m == "cyclone_kl1") {
              CycloneEndpoint* ep = cyclone[m].get();
              state[m]->start(n + w, w, [ep, &cping](std::uint64_t id, std::int64_t t) {
                cping.id = id;
                cping.sent_ns = t;
                dds_write(ep->writer, &cping);
              });
              rtts = state[m]->wait(m);
            } else {
              if (m != "raw_tidsys" && fast_variant(m)->pose && size > 1024) continue;  // one fixed-size type: the smallest sizes only
              FastEndpointBase* ep = fast[m].get();
              state[m]->start(n + w, w, [ep, size](std::uint64_t id, std::int64_t t) { ep->send(id, t, size); });
              rtts = state[m]->wait(m);
            }
            const CpuSample c1 = cpu_of(echo_pid[m]);
            res.p50 = pct(rtts, 0.5);
            res.p99 = pct(rtts, 0.99);
            res.timed = rtts.size();
            res.cpu_us_per_rt = (c1.cpu_ns - c0.cpu_ns) * 1e-3 / (n + w);
            res.runs_per_rt = (c1.runs - c0.runs) / (n + w);
            if (smoke && res.timed != static_cast<std::size_t>(n)) {
              std::fprintf(stderr, "%s %s: %zu of %d round trips timed\n", m.c_str(), size_name(size).c_str(),
                           res.timed, n);
              status = 1;
            }
          }
          if (smoke && !(res.p50 > 0 && res.p50 <= res.p99 && std::isfinite(res.p99))) {
            std::fprintf(stderr, "%s %s: p50 %.1f p99 %.1f us\n", m.c_str(), size_name(size).c_str(), res.p50, res.p99);
            status = 1;
          }
          all[size][m].push_back(res);
        }
      }
      std::fprintf(stderr, "repeat %d/%d done (load %.2f)\n", r + 1, repeats, load_average());
    }

    // Report: median over repeats; ratios per repeat against each reference of the same repeat
    // (cyclone and ddsperf if run, else raw).
    std::vector<std::string> refs;
    for (const char* r : {"cyclone", "ddsperf"})
      if (std::count(modes.begin(), modes.end(), r)) refs.push_back(r);
    if (refs.empty()) refs.push_back("raw");
    std::printf("# load %.2f -> %.2f; ratios: per repeat against the reference's figure of the same repeat, median "
                "[min..max]\n",
                load_before, load_average());
    std::printf("%-6s %-12s %9s %9s", "size", "mode", "p50_us", "p99_us");
    for (const auto& ref : refs) std::printf(" %24s %24s", ("p50/" + ref).c_str(), ("p99/" + ref).c_str());
    std::printf(" %10s %9s\n", "echo_cpu", "echo_runs");
    auto ratio = [](const std::vector<double>& x) {
      if (x.empty()) return std::string("-");
      char b[64];
      std::snprintf(b, sizeof b, "%.2f [%.2f..%.2f]", pct(x, 0.5), *std::min_element(x.begin(), x.end()),
                    *std::max_element(x.begin(), x.end()));
      return std::string(b);
    };
    for (std::size_t size : sizes) {
      auto& by_mode = all[size];
      for (const auto& m : modes) {
        const auto& v = by_mode[m];
        if (v.empty()) continue;  // a mode that does not run this size
        std::vector<double> p50, p99, cpu, runs;
        for (const auto& x : v) {
          p50.push_back(x.p50);
          p99.push_back(x.p99);
          cpu.push_back(x.cpu_us_per_rt);
          runs.push_back(x.runs_per_rt);
        }
        std::printf("%-6s %-12s %9.1f %9.1f", size_name(size).c_str(), m.c_str(), pct(p50, 0.5), pct(p99, 0.5));
        for (const auto& ref : refs) {
          std::vector<double> r50, r99;
          const auto& rv = by_mode[ref];
          for (std::size_t i = 0; i < v.size() && i < rv.size(); ++i) {
            if (rv[i].p50 <= 0 || rv[i].p99 <= 0) continue;
            r50.push_back(v[i].p50 / rv[i].p50);
            r99.push_back(v[i].p99 / rv[i].p99);
          }
          std::printf(" %24s %24s", ratio(r50).c_str(), ratio(r99).c_str());
        }
        std::printf(" %10.1f %9.2f\n", pct(cpu, 0.5), pct(runs, 0.5));
      }
    }
    std::printf("# echo_cpu: CPU us of the echo process (all threads) per round trip; echo_runs: its scheduler "
                "runs per round trip (comp: the relay, from its pinger's start)\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "runtime_rtt_bench: %s\n", e.what());
    status = 1;
  }
  fast.clear();
  cyclone.clear();
  for (auto& [m, pid] : echo_pid) stop(pid);
  return status;
}
