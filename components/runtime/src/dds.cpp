#include "pliant/runtime/dds.hpp"
#include "dds_env.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/common/LocatorSelector.hpp>
#include <fastdds/rtps/transport/TransportInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/rtps/attributes/PropertyPolicy.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <arpa/inet.h>
#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

// Fast DDS 2.9 as Debian ships it (libfastrtps2.9) is built with its assertions on (no NDEBUG):
// every WriterProxy method of a reliable reader asserts that the calling thread owns the reader's
// mutex, comparing the mutex's owner with WriterProxy::get_thread_id(), which is
// syscall(SYS_gettid) -- a dozen system calls per sample received, each costly on a host with
// speculative-execution mitigations at every kernel entry (docs/performance.md, "Where the time
// goes"). The library calls get_thread_id through its exported symbol, so the definition below,
// in every executable that links the runtime, takes its place: the same thread id, read once
// per thread. Semantics are unchanged (the id of the calling thread); a Fast DDS built without
// assertions never calls it, and then this is dead code. PLIANT_FASTDDS_TID_CACHE=off asks the
// kernel every time, as Fast DDS does (the benchmark's probe). Pinned by
// tests/unit/qos_profile_test.cpp (FastDdsWorkarounds.WriterProxyThreadIdIsTheRuntimes).
extern "C" int pliant_fastdds_writer_proxy_thread_id(const void* writer_proxy) __asm__(
    "_ZNK8eprosima8fastrtps4rtps11WriterProxy13get_thread_idEv");
namespace {
thread_local int cached_thread_id = 0;  // 0: not read yet (a fork's child reads its own again)
}  // namespace
extern "C" __attribute__((visibility("default"), used)) int pliant_fastdds_writer_proxy_thread_id(const void*) {
  static const bool cache = [] {
    ::pthread_atfork(nullptr, nullptr, [] { cached_thread_id = 0; });
    const char* v = std::getenv("PLIANT_FASTDDS_TID_CACHE");
    return !(v && std::string(v) == "off");
  }();
  if (!cache) return static_cast<int>(::syscall(SYS_gettid));
  if (cached_thread_id == 0) cached_thread_id = static_cast<int>(::syscall(SYS_gettid));
  return cached_thread_id;
}

namespace pliant::runtime {

namespace dds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

bool DdsOptions::IsValid(std::string* why) const {
  if (domain < 0 || domain > 232) {
    if (why) *why = fmt::format("domain {} is outside 0..232", domain);
    return false;
  }
  if (!transport.empty() && participant_profile_for_transport(transport).empty()) {
    if (why) *why = fmt::format("transport '{}': expected shm+udp, shm or udp", transport);
    return false;
  }
  if (!local_delivery.empty() && local_delivery != "on" && local_delivery != "off") {
    if (why) *why = fmt::format("local_delivery '{}': expected on or off", local_delivery);
    return false;
  }
  if (!same_host_user_data.empty() && same_host_user_data != "shm" && same_host_user_data != "shm+udp") {
    if (why) *why = fmt::format("same_host_user_data '{}': expected shm or shm+udp", same_host_user_data);
    return false;
  }
  if (!discovery.empty() && discovery != "simple" && discovery != "client" && discovery != "super_client" &&
      discovery != "server") {
    if (why) *why = fmt::format("discovery '{}': expected simple, client, super_client or server", discovery);
    return false;
  }
  if (env_discovery_role != "client" && env_discovery_role != "super_client") {
    if (why) *why = fmt::format("env_discovery_role '{}': expected client or super_client", env_discovery_role);
    return false;
  }
  if (discovery == "server" || !discovery_servers.empty()) {
    try {
      if (discovery == "server") parse_discovery_server_listen_address(discovery_servers, "discovery_servers");
      else parse_discovery_servers(discovery_servers, "discovery_servers");
    } catch (const DdsError& e) {
      if (why) *why = e.what();
      return false;
    }
  }
  if (!profiles_file.empty() && !fs::exists(profiles_file)) {
    if (why) *why = fmt::format("QoS profiles file '{}' does not exist", profiles_file);
    return false;
  }
  return true;
}

std::uint32_t shm_segment_for_outputs(std::size_t max_sample_bytes) {
  constexpr std::uint64_t kMax = std::uint64_t{1} << 31;
  const std::uint64_t want = std::min<std::uint64_t>(kMax, std::uint64_t{4} * max_sample_bytes);
  std::uint64_t size = kMinComponentShmSegment;
  while (size < want) size <<= 1;
  return static_cast<std::uint32_t>(size);
}

std::uint32_t parse_shm_segment_size(const std::string& value, const std::string& what) {
  if (value == "profile") return 0;
  std::size_t used = 0;
  unsigned long long n = 0;
  try {
    n = std::stoull(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::uint64_t scale = 1;
  if (used > 0 && used + 1 == value.size() && (value[used] == 'K' || value[used] == 'k')) scale = 1024, ++used;
  else if (used > 0 && used + 1 == value.size() && (value[used] == 'M' || value[used] == 'm')) scale = 1024 * 1024, ++used;
  const std::uint64_t bytes = static_cast<std::uint64_t>(n) * scale;
  if (used == 0 || used != value.size() || value[0] == '-' || bytes < 65536 || bytes > 0xFFFFFFFFull) {
    throw DdsError(fmt::format("{} '{}': expected a segment size in bytes (64K..4095M, suffix K or M) or 'profile'",
                               what, value));
  }
  return static_cast<std::uint32_t>(bytes);
}

std::optional<std::uint32_t> shm_segment_size_from_env() {
  static constexpr const char* kVariable = "PLIANT_SHM_SEGMENT_SIZE";
  const char* env = std::getenv(kVariable);
  if (!env || !*env) return std::nullopt;
  return parse_shm_segment_size(env, kVariable);
}

std::string DiscoveryServerAddress::str() const { return fmt::format("{}:{}", ip, port); }

std::vector<DiscoveryServerAddress> parse_discovery_servers(const std::string& list, const std::string& what) {
  std::vector<DiscoveryServerAddress> out;
  auto bad = [&](const std::string& entry, const std::string& because) {
    return DdsError(fmt::format("{} '{}': server '{}' {}; expected IPv4[:port] entries separated by ';' "
                                "(e.g. 127.0.0.1:11811)",
                                what, list, entry, because));
  };
  int id = 0;
  std::size_t begin = 0;
  while (begin <= list.size()) {
    const std::size_t end = std::min(list.find(';', begin), list.size());
    const std::string entry = list.substr(begin, end - begin);
    begin = end + 1;
    if (!entry.empty()) {
      DiscoveryServerAddress a;
      a.id = id;
      const std::size_t colon = entry.find(':');
      a.ip = entry.substr(0, colon);
      in_addr parsed{};
      if (::inet_pton(AF_INET, a.ip.c_str(), &parsed) != 1) throw bad(entry, "is not an IPv4 address");
      if (colon != std::string::npos) {
        const std::string port = entry.substr(colon + 1);
        const bool digits = !port.empty() && port.size() <= 5 &&
                            std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
        const long n = digits ? std::stol(port) : 0;
        if (n < 1 || n > 65535) throw bad(entry, "has no port in 1..65535");
        a.port = static_cast<std::uint16_t>(n);
      }
      out.push_back(a);
    }
    if (++id > 255) throw bad(entry, "is beyond server id 255");
  }
  if (out.empty()) throw bad(list, "names no server");
  return out;
}

DiscoveryServerAddress parse_discovery_server_listen_address(const std::string& value, const std::string& what) {
  const auto servers = parse_discovery_servers(value, what);
  if (servers.size() != 1 || servers[0].id != 0)
    throw DdsError(fmt::format("{} '{}': a server listens on one ip:port", what, value));
  return servers[0];
}

std::string participant_profile_for_transport(const std::string& transport) {
  if (transport == "shm+udp") return "pliant_participant";
  if (transport == "shm") return "pliant_participant_shm";
  if (transport == "udp") return "pliant_participant_udp";
  return {};
}

std::string default_profiles_file() {
  if (const char* env = std::getenv("PLIANT_QOS_FILE"); env && *env) return env;
  const fs::path rel = fs::path("deployments") / "profiles" / "pliant_qos.xml";
  if (const char* src = std::getenv("PLIANT_SOURCE_DIR"); src && *src) {
    if (fs::exists(fs::path(src) / rel)) return (fs::path(src) / rel).string();
  }
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (fs::path dir = exe.parent_path(); !ec && !dir.empty() && dir != dir.root_path(); dir = dir.parent_path()) {
    if (fs::exists(dir / rel)) return (dir / rel).string();
  }
  return {};
}

// The locks below must be one per process. In pliant_container every member module carries its
// own copy of this static library (dlopen RTLD_LOCAL) and with it its own statics, so a member's
// lock would only exclude members of its own type: the container exports this function
// (--export-dynamic-symbol) and every copy takes the locks from the executable's. A component
// executable exports nothing and uses its own (the only copy in its process).
struct PliantProcessLocks {
  std::mutex participant_factory;
  std::mutex endpoint;
};
extern "C" __attribute__((visibility("default"))) PliantProcessLocks* pliant_process_locks_v1() {
  static PliantProcessLocks locks;
  return &locks;
}

namespace {
PliantProcessLocks& process_locks() {
  static PliantProcessLocks* const locks = [] {
    using Fn = PliantProcessLocks* (*)();
    if (auto fn = reinterpret_cast<Fn>(::dlsym(RTLD_DEFAULT, "pliant_process_locks_v1"))) return fn();
    return pliant_process_locks_v1();
  }();
  return *locks;
}

// Fast DDS 2.9's DomainParticipantFactory is not safe for participants created at the same
// time: the first create_participant of a process loads the default XML profiles and resets
// the factory's default participant QoS without a lock, so a second thread creating its
// participant meanwhile corrupts the heap (seen as "malloc(): unaligned tcache chunk" and
// segfaults in set_qos_from_attributes / SharedMemTransport::init when a test's peer and a
// runner thread start together). Every factory call of the runtime goes through this lock.
std::mutex& participant_factory_mutex() { return process_locks().participant_factory; }

// Fast DDS 2.9 deadlocks when several threads create or delete endpoints of one participant at
// the same time: each new endpoint pairs with the local ones under the PDP mutex while holding
// the participant's endpoint lock, and the creators wait on each other (seen in a container of
// 36 components configuring at once: 2 of 3 starts hung in EDP::pairing_*_with_any_local_* and
// RTPSParticipantImpl::create_writer). The runtime's endpoint creation and deletion go through
// this lock, one at a time per process, as in a single-threaded program. Creation is rare; no
// Fast DDS callback creates endpoints.
std::mutex& endpoint_mutex() { return process_locks().endpoint; }

// Profiles are process-global in Fast DDS: load each file once. Caller holds the factory lock.
void load_profiles_once(const std::string& file) {
  static bool defaults_loaded = false;
  static std::string loaded;
  if (!defaults_loaded) {
    // The factory's own one-time load, done here under the lock rather than inside the first
    // create_participant.
    dds::DomainParticipantFactory::get_instance()->load_profiles();
    defaults_loaded = true;
  }
  if (file.empty() || loaded == file) return;
  if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(fmt::format("cannot load QoS profiles from '{}'", file));
  }
  loaded = file;
}

// Participant profile property "pliant.type_information" (deployments/profiles/pliant_qos.xml):
// "off" (also when absent): endpoints announce no XTypes TypeInformation (PID 0x75) in
// discovery, because Cyclone DDS 0.10 cannot parse Fast DDS 2.9's and then drops every endpoint
// that carries one. The complete TypeObject stays registered locally (`pliant topic echo`
// decodes with it) and is still announced (PID_TYPE_OBJECTV1: Fast DDS's on_type_discovery).
// "announce": Fast DDS's default, for Fast DDS-only systems whose tools ask for types by
// TypeInformation (TypeLookup service); Cyclone DDS then drops every endpoint of the participant.
constexpr const char* kTypeInformationProperty = "pliant.type_information";

bool announces_type_information(const dds::DomainParticipantQos& qos, const std::string& where) {
  const std::string* v =
      eprosima::fastrtps::rtps::PropertyPolicyHelper::find_property(qos.properties(), kTypeInformationProperty);
  if (!v || *v == "off") return false;
  if (*v == "announce") return true;
  throw DdsError(fmt::format("{}: property {} is '{}', expected off or announce", where, kTypeInformationProperty, *v));
}

// Participant profile property "pliant.system_type_objects" (deployments/profiles/pliant_qos.xml):
// "off" (also when absent): the framework's own types (module pliant::system: status, lifecycle,
// clock, stop, task result, parameters, launch; the pliant/* topics) announce no TypeObject in
// discovery; every other type still does. Fast DDS 2.9 builds a DynamicType from each complete
// TypeObject a remote endpoint announces (PDP::check_and_notify_type_discovery), for every
// endpoint of every peer: with six system endpoints per component, about a third of the CPU a
// 40-process launch costs its components (16.1-16.7 -> 10.5-11.0 CPU s, tests/bench/launch_bench.cpp). The pliant tools know these types
// from their own registry, and Cyclone DDS matches by type name. "announce": they announce it
// like any other type (Fast DDS type-aware tools that build the plumbing's types from discovery).
constexpr const char* kSystemTypeObjectsProperty = "pliant.system_type_objects";

bool announces_system_type_objects(const dds::DomainParticipantQos& qos, const std::string& where) {
  const std::string* v =
      eprosima::fastrtps::rtps::PropertyPolicyHelper::find_property(qos.properties(), kSystemTypeObjectsProperty);
  if (!v || *v == "off") return false;
  if (*v == "announce") return true;
  throw DdsError(fmt::format("{}: property {} is '{}', expected off or announce", where, kSystemTypeObjectsProperty, *v));
}

bool is_system_type(const std::string& type_name) { return type_name.rfind("pliant::system::", 0) == 0; }

// Participant profile property "pliant.user_data_transport" (deployments/profiles/pliant_qos.xml):
// absent: Fast DDS's default user-data locators, one per transport of the profile. "shm": user
// data (every endpoint pliant creates) is received over the profile's shared-memory transport
// only, while discovery uses the profile's metatraffic locators (UDPv4 on loopback for
// PLIANT_TRANSPORT=shm). Set here because Fast DDS 2.9's XML has no shared-memory locator; the
// port stays 0, so Fast DDS assigns the domain's well-known port and moves on from a port that
// is held (the launcher holds a killed process's ports, tools/pliant/launch/shm_cleanup.hpp).
constexpr const char* kUserDataTransportProperty = "pliant.user_data_transport";

void apply_user_data_transport(dds::DomainParticipantQos& qos, const std::string& where) {
  const std::string* v =
      eprosima::fastrtps::rtps::PropertyPolicyHelper::find_property(qos.properties(), kUserDataTransportProperty);
  if (!v) return;
  if (*v != "shm")
    throw DdsError(fmt::format("{}: property {} is '{}', expected shm (or no such property)", where,
                               kUserDataTransportProperty, *v));
  namespace rtps = eprosima::fastdds::rtps;
  for (const auto& descriptor : qos.transport().user_transports) {
    if (!std::dynamic_pointer_cast<rtps::SharedMemTransportDescriptor>(descriptor)) continue;
    // Only to ask the transport for its locator (kind, this host's id); never initialised.
    std::unique_ptr<rtps::TransportInterface> transport(descriptor->create_transport());
    rtps::LocatorList locators;
    if (!transport || !transport->getDefaultUnicastLocators(locators, 0) || locators.empty())
      throw DdsError(fmt::format("{}: the shared-memory transport gives no unicast locator", where));
    qos.wire_protocol().default_unicast_locator_list.clear();
    for (const auto& locator : locators) qos.wire_protocol().default_unicast_locator_list.push_back(locator);
    return;
  }
  throw DdsError(fmt::format("{}: property {} is shm, but the profile has no SHM transport in userTransports", where,
                             kUserDataTransportProperty));
}

namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;

// A UDP transport that leaves out of its locator selection every user-data endpoint that also
// announced a shared-memory locator of this host (ProxyDataFilters drops the SHM locators of
// other hosts, and those this participant cannot use, when the announcement is read). The SHM
// transport reaches those endpoints; UDP still reaches the rest: other hosts, UDP-only
// participants on this host (PLIANT_TRANSPORT=udp, Cyclone DDS, Fast DDS tools). Without it,
// Fast DDS 2.9's best-effort (stateless) writers send every same-host sample over both SHM and
// UDP and the reader drops the second copy (interop/same_host_transport_test counts them; its
// reliable writers already did not). Builtin (discovery) endpoints are left alone: discovery
// keeps both transports, as Fast DDS sets it up. Everything else is the wrapped transport's: it
// owns the sockets, the wrapper only forwards.
class SameHostShmOnlyTransport final : public rtps::TransportInterface {
 public:
  explicit SameHostShmOnlyTransport(std::unique_ptr<rtps::TransportInterface> udp)
      : TransportInterface(udp->kind()), udp_(std::move(udp)) {}

  void select_locators(frtps::LocatorSelector& selector) const override {
    // Hidden from the wrapped selection by disabling the entry for its duration: the UDP
    // transport starts with LocatorSelector::transport_starts(), which processes enabled entries.
    std::vector<frtps::LocatorSelectorEntry*> hidden;
    for (frtps::LocatorSelectorEntry* entry : selector.transport_starts()) {
      if (!entry->enabled || entry->remote_guid.is_builtin()) continue;
      for (const auto& locator : entry->unicast) {
        if (locator.kind != LOCATOR_KIND_SHM) continue;
        entry->enabled = false;
        hidden.push_back(entry);
        break;
      }
    }
    udp_->select_locators(selector);
    for (frtps::LocatorSelectorEntry* entry : hidden) entry->enabled = true;
  }

  bool init(const frtps::PropertyPolicy* properties) override { return udp_->init(properties); }
  bool IsInputChannelOpen(const rtps::Locator& l) const override { return udp_->IsInputChannelOpen(l); }
  bool IsLocatorSupported(const rtps::Locator& l) const override { return udp_->IsLocatorSupported(l); }
  bool is_locator_allowed(const rtps::Locator& l) const override { return udp_->is_locator_allowed(l); }
  rtps::Locator RemoteToMainLocal(const rtps::Locator& l) const override { return udp_->RemoteToMainLocal(l); }
  bool transform_remote_locator(const rtps::Locator& remote, rtps::Locator& result) const override {
    return udp_->transform_remote_locator(remote, result);
  }
  bool OpenOutputChannel(rtps::SendResourceList& list, const rtps::Locator& l) override {
    return udp_->OpenOutputChannel(list, l);
  }
  bool OpenInputChannel(const rtps::Locator& l, rtps::TransportReceiverInterface* r, uint32_t size) override {
    return udp_->OpenInputChannel(l, r, size);
  }
  bool CloseInputChannel(const rtps::Locator& l) override { return udp_->CloseInputChannel(l); }
  bool DoInputLocatorsMatch(const rtps::Locator& a, const rtps::Locator& b) const override {
    return udp_->DoInputLocatorsMatch(a, b);
  }
  rtps::LocatorList NormalizeLocator(const rtps::Locator& l) override { return udp_->NormalizeLocator(l); }
  bool is_local_locator(const rtps::Locator& l) const override { return udp_->is_local_locator(l); }
  rtps::TransportDescriptorInterface* get_configuration() override { return udp_->get_configuration(); }
  void AddDefaultOutputLocator(rtps::LocatorList& list) override { udp_->AddDefaultOutputLocator(list); }
  bool getDefaultMetatrafficMulticastLocators(rtps::LocatorList& list, uint32_t port) const override {
    return udp_->getDefaultMetatrafficMulticastLocators(list, port);
  }
  bool getDefaultMetatrafficUnicastLocators(rtps::LocatorList& list, uint32_t port) const override {
    return udp_->getDefaultMetatrafficUnicastLocators(list, port);
  }
  bool getDefaultUnicastLocators(rtps::LocatorList& list, uint32_t port) const override {
    return udp_->getDefaultUnicastLocators(list, port);
  }
  bool fillMetatrafficMulticastLocator(rtps::Locator& l, uint32_t port) const override {
    return udp_->fillMetatrafficMulticastLocator(l, port);
  }
  bool fillMetatrafficUnicastLocator(rtps::Locator& l, uint32_t port) const override {
    return udp_->fillMetatrafficUnicastLocator(l, port);
  }
  bool configureInitialPeerLocator(rtps::Locator& l, const frtps::PortParameters& params, uint32_t domain,
                                   rtps::LocatorList& list) const override {
    return udp_->configureInitialPeerLocator(l, params, domain, list);
  }
  bool fillUnicastLocator(rtps::Locator& l, uint32_t port) const override { return udp_->fillUnicastLocator(l, port); }
  uint32_t max_recv_buffer_size() const override { return udp_->max_recv_buffer_size(); }
  void shutdown() override { udp_->shutdown(); }
  void update_network_interfaces() override { udp_->update_network_interfaces(); }

 private:
  std::unique_ptr<rtps::TransportInterface> udp_;
};

struct SameHostShmOnlyDescriptor final : rtps::TransportDescriptorInterface {
  explicit SameHostShmOnlyDescriptor(std::shared_ptr<rtps::TransportDescriptorInterface> udp)
      : TransportDescriptorInterface(udp->maxMessageSize, udp->maxInitialPeersRange), udp_(std::move(udp)) {}
  rtps::TransportInterface* create_transport() const override {
    std::unique_ptr<rtps::TransportInterface> udp(udp_->create_transport());
    return udp ? new SameHostShmOnlyTransport(std::move(udp)) : nullptr;
  }
  uint32_t min_send_buffer_size() const override { return udp_->min_send_buffer_size(); }
  uint32_t max_message_size() const override { return udp_->max_message_size(); }
  uint32_t max_initial_peers_range() const override { return udp_->max_initial_peers_range(); }

 private:
  std::shared_ptr<rtps::TransportDescriptorInterface> udp_;
};

// DdsOptions::shm_segment_size: the profile's SHM transports get the smaller segment (a copy of
// the descriptor: the profile's own stays as loaded for the next participant). Returns the
// segment size the participant ends up with (0: no SHM transport).
std::uint32_t apply_shm_segment_size(dds::DomainParticipantQos& qos, std::uint32_t size) {
  std::uint32_t result = 0;
  for (auto& descriptor : qos.transport().user_transports) {
    auto shm = std::dynamic_pointer_cast<rtps::SharedMemTransportDescriptor>(descriptor);
    if (!shm) continue;
    if (size != 0 && size < shm->segment_size()) {
      auto sized = std::make_shared<rtps::SharedMemTransportDescriptor>(*shm);
      sized->segment_size(size);
      // Fast DDS refuses an SHM transport whose maxMessageSize exceeds its segment.
      if (sized->max_message_size() > size) sized->max_message_size(size);
      descriptor = sized;
      shm = sized;
    }
    result = std::max(result, shm->segment_size());
  }
  return result;
}

frtps::Locator_t udp_locator(const DiscoveryServerAddress& a) {
  frtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  frtps::IPLocator::setIPv4(locator, a.ip);
  locator.port = a.port;
  return locator;
}

// DdsOptions::discovery. Done here rather than left to Fast DDS's own reading of
// ROS_DISCOVERY_SERVER (which turns a SIMPLE participant into a CLIENT) because a bad value must
// fail naming itself, where Fast DDS 2.9 logs and carries on with simple discovery (then nobody
// in a server-mode deployment would see that process), because tools must be super clients,
// and because the launcher's server must not be made a client of itself. An explicit protocol
// also keeps Fast DDS from applying the variable a second time. Returns the description for
// DdsContext::discovery().
std::string apply_discovery(dds::DomainParticipantQos& qos, const DdsOptions& options) {
  std::string mode = options.discovery;
  std::string servers = options.discovery_servers;
  const char* env = std::getenv(kDiscoveryServerEnv);
  const std::string env_value = env ? env : "";
  if (mode.empty()) mode = env_value.empty() ? "simple" : options.env_discovery_role;
  auto& config = qos.wire_protocol().builtin.discovery_config;
  if (mode == "simple") {
    config.discoveryProtocol = frtps::DiscoveryProtocol_t::SIMPLE;
    return mode;
  }
  std::string what = "discovery_servers";
  if (servers.empty() && mode != "server") servers = env_value, what = kDiscoveryServerEnv;
  if (servers.empty())
    throw DdsError(fmt::format("discovery {} needs a server (DdsOptions::discovery_servers or ${})", mode,
                               kDiscoveryServerEnv));
  const auto list = mode == "server" ? std::vector{parse_discovery_server_listen_address(servers, what)}
                                      : parse_discovery_servers(servers, what);
  if (mode == "server") {
    config.discoveryProtocol = frtps::DiscoveryProtocol_t::SERVER;
    rtps::get_server_client_default_guidPrefix(0, qos.wire_protocol().prefix);
    // Its clients send to this locator. Only a unicast locator is given, so Fast DDS adds no
    // default metatraffic locators (and no SPDP multicast: simple peers do not see the server).
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList.clear();
    qos.wire_protocol().builtin.metatrafficMulticastLocatorList.clear();
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(udp_locator(list[0]));
  } else {
    config.discoveryProtocol =
        mode == "client" ? frtps::DiscoveryProtocol_t::CLIENT : frtps::DiscoveryProtocol_t::SUPER_CLIENT;
    config.m_DiscoveryServers.clear();
    for (const auto& a : list) {
      rtps::RemoteServerAttributes server;
      rtps::get_server_client_default_guidPrefix(a.id, server.guidPrefix);
      server.metatrafficUnicastLocatorList.push_back(udp_locator(a));
      config.m_DiscoveryServers.push_back(server);
    }
  }
  std::string names;
  for (const auto& a : list) names += (names.empty() ? "" : ";") + a.str();
  return mode + " " + names;
}

// DdsOptions::same_host_user_data "shm": wraps the profile's UDP transports in
// SameHostShmOnlyTransport when the profile also has a shared-memory one.
void apply_same_host_user_data(dds::DomainParticipantQos& qos, const std::string& mode) {
  if (mode != "shm") return;
  auto& transports = qos.transport().user_transports;
  const bool has_shm = std::any_of(transports.begin(), transports.end(), [](const auto& d) {
    return std::dynamic_pointer_cast<rtps::SharedMemTransportDescriptor>(d) != nullptr;
  });
  if (!has_shm) return;
  for (auto& descriptor : transports) {
    if (std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(descriptor) ||
        std::dynamic_pointer_cast<rtps::UDPv6TransportDescriptor>(descriptor)) {
      descriptor = std::make_shared<SameHostShmOnlyDescriptor>(descriptor);
    }
  }
}
}  // namespace

DdsContext::DdsContext(const DdsOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw DdsError(why);
  if (options_.profiles_file.empty()) options_.profiles_file = default_profiles_file();
  std::lock_guard<std::mutex> factory_lock(participant_factory_mutex());
  load_profiles_once(options_.profiles_file);

  if (options_.transport.empty()) {
    const char* env = std::getenv("PLIANT_TRANSPORT");
    options_.transport = env && *env ? env : "shm+udp";
    if (participant_profile_for_transport(options_.transport).empty())
      throw DdsError(fmt::format("PLIANT_TRANSPORT='{}': expected shm+udp, shm or udp", options_.transport));
  }
  if (options_.same_host_user_data.empty()) {
    const char* env = std::getenv("PLIANT_SAME_HOST_USER_DATA");
    options_.same_host_user_data = env && *env ? env : "shm";
    if (options_.same_host_user_data != "shm" && options_.same_host_user_data != "shm+udp")
      throw DdsError(fmt::format("PLIANT_SAME_HOST_USER_DATA='{}': expected shm or shm+udp", options_.same_host_user_data));
  }
  if (options_.local_delivery.empty()) {
    const char* env = std::getenv("PLIANT_LOCAL_DELIVERY");
    options_.local_delivery = env && *env ? env : "on";
    if (options_.local_delivery != "on" && options_.local_delivery != "off")
      throw DdsError(fmt::format("PLIANT_LOCAL_DELIVERY='{}': expected on or off", options_.local_delivery));
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (!options_.profiles_file.empty()) {
    const std::string profile = participant_profile_for_transport(options_.transport);
    if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
      throw DdsError(fmt::format("no participant profile '{}' (transport {}) in '{}'", profile, options_.transport,
                                 options_.profiles_file));
  } else if (options_.transport != "shm+udp") {
    throw DdsError(fmt::format("transport {} needs the pliant profiles file (none found; set PLIANT_QOS_FILE)",
                               options_.transport));
  }
  // Checked here so that a bad value fails at start, naming the profile, not at the first topic.
  const std::string where = fmt::format("participant profile '{}' in '{}'",
                                        participant_profile_for_transport(options_.transport), options_.profiles_file);
  if (options_.shm_segment_size != 0 && options_.shm_segment_size < 65536)
    throw DdsError(fmt::format("shm_segment_size {} is below 64 KiB", options_.shm_segment_size));
  shm_segment_size_ = apply_shm_segment_size(qos, options_.shm_segment_size);
  announces_type_information(qos, where);
  announces_system_type_objects(qos, where);
  apply_user_data_transport(qos, where);
  apply_same_host_user_data(qos, options_.same_host_user_data);
  discovery_ = apply_discovery(qos, options_);
  qos.name(options_.participant_name.empty() ? fmt::format("pliant-{}", ::getpid()) : options_.participant_name);
  // Another process's participant on those ports: Fast DDS moves on to the next free ones (its
  // port adapt rule). One id twice in a process fails instead, so the launcher's id goes to the
  // process's first participant that asks; later ones probe.
  qos.wire_protocol().participant_id = options_.participant_id;
  if (options_.participant_id < 0) {
    if (const char* env = std::getenv(kParticipantIdEnv); env && *env) {
      char* end = nullptr;
      const long id = std::strtol(env, &end, 10);
      if (*end != '\0' || id < 0 || id > 10000)
        throw DdsError(fmt::format("{} '{}': expected a participant id 0..10000", kParticipantIdEnv, env));
      static std::atomic<bool> env_id_taken{false};
      if (!env_id_taken.exchange(true)) qos.wire_protocol().participant_id = static_cast<int>(id);
    }
  }
  participant_ = factory->create_participant(options_.domain, qos, options_.listener, options_.listener_mask);
  if (!participant_) {
    if (discovery_.rfind("server ", 0) == 0)
      throw DdsError(fmt::format("cannot create the discovery server on {} (domain {}): is the port taken, or the "
                                 "address not of this host?",
                                 discovery_.substr(7), options_.domain));
    throw DdsError(fmt::format("cannot create a DDS participant on domain {}", options_.domain));
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw DdsError("cannot create a DDS publisher/subscriber");
}

DdsContext::~DdsContext() {
  if (!participant_) return;
  {
    std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
    participant_->delete_contained_entities();
  }
  std::lock_guard<std::mutex> factory_lock(participant_factory_mutex());
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::Topic* DdsContext::topic_for(const std::string& name, const std::string& type_name,
                                  const std::function<dds::TypeSupport()>& make) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) {
    if (it->second->get_type_name() != type_name) {
      throw DdsError(fmt::format("topic '{}' is already used with type {} in this process, not {}", name,
                                 it->second->get_type_name(), type_name));
    }
    return it->second;
  }
  std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
  if (!participant_->find_type(type_name).get()) {
    dds::TypeSupport type = make();
    const auto& qos = participant_->get_qos();
    type->auto_fill_type_information(announces_type_information(qos, "participant"));
    if (is_system_type(type_name) && !announces_system_type_objects(qos, "participant"))
      type->auto_fill_type_object(false);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError(fmt::format("cannot register type {}", type_name));
    }
  }
  dds::Topic* topic = participant_->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (!topic) throw DdsError(fmt::format("cannot create topic '{}' of type {}", name, type_name));
  topics_[name] = topic;
  return topic;
}

dds::DataWriterQos DdsContext::writer_qos(const std::string& profile) const {
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(fmt::format("unknown writer QoS profile '{}'", profile));
  return qos;
}

dds::DataReaderQos DdsContext::reader_qos(const std::string& profile) const {
  dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(fmt::format("unknown reader QoS profile '{}'", profile));
  return qos;
}

dds::DataWriter* DdsContext::create_writer(dds::Topic* topic, const std::string& profile,
                                           dds::DataWriterListener* listener, dds::StatusMask mask) {
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(fmt::format("unknown writer QoS profile '{}' (topic '{}')", profile, topic->get_name()));
  }
  dds::DataWriter* writer = nullptr;
  {
    std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
    writer = publisher_->create_datawriter(topic, qos, listener, mask);
  }
  if (!writer) throw DdsError(fmt::format("cannot create a writer on '{}' with profile '{}'", topic->get_name(), profile));
  return writer;
}

dds::DataReader* DdsContext::create_reader(dds::Topic* topic, const std::string& profile,
                                           dds::DataReaderListener* listener, dds::StatusMask mask) {
  dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(fmt::format("unknown reader QoS profile '{}' (topic '{}')", profile, topic->get_name()));
  }
  dds::DataReader* reader = nullptr;
  {
    std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
    reader = subscriber_->create_datareader(topic, qos, listener, mask);
  }
  if (!reader) throw DdsError(fmt::format("cannot create a reader on '{}' with profile '{}'", topic->get_name(), profile));
  return reader;
}

void DdsContext::delete_writer(dds::DataWriter* writer) {
  if (!writer) return;
  std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
  publisher_->delete_datawriter(writer);
}
void DdsContext::delete_reader(dds::DataReader* reader) {
  if (!reader) return;
  std::lock_guard<std::mutex> endpoint_lock(endpoint_mutex());
  subscriber_->delete_datareader(reader);
}

// ---- LocalBus (local_delivery.hpp) ----

void LocalBus::add_sink(const std::string& topic, const std::shared_ptr<LocalSink>& sink) {
  std::lock_guard<std::mutex> lock(mutex_);
  topics_[topic].sinks.push_back(sink);
  version_.fetch_add(1, std::memory_order_acq_rel);
}

void LocalBus::set_reader(const std::shared_ptr<LocalSink>& sink, const frtps::InstanceHandle_t& reader) {
  std::lock_guard<std::mutex> lock(mutex_);
  sink->reader = reader;
  version_.fetch_add(1, std::memory_order_acq_rel);
}

void LocalBus::remove_sink(const std::string& topic, const std::shared_ptr<LocalSink>& sink) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = topics_.find(topic); it != topics_.end()) {
      auto& v = it->second.sinks;
      v.erase(std::remove(v.begin(), v.end(), sink), v.end());
    }
    version_.fetch_add(1, std::memory_order_acq_rel);
  }
  // Writers holding an older snapshot see `closed` before they deliver (seq_cst pairs with
  // deliver()'s in_flight increment and closed load).
  sink->closed.store(true);
  while (sink->in_flight.load() != 0) std::this_thread::yield();
}

void LocalBus::deliver(LocalSink& sink, const std::shared_ptr<const void>& sample) {
  sink.in_flight.fetch_add(1);
  if (!sink.closed.load()) sink.deliver(sink.port, sample);
  sink.in_flight.fetch_sub(1);
}

void LocalBus::add_source(const std::string& topic, const std::string& type_key, const frtps::InstanceHandle_t& writer) {
  std::lock_guard<std::mutex> lock(mutex_);
  topics_[topic].sources.push_back(Source{type_key, writer});
  version_.fetch_add(1, std::memory_order_acq_rel);
}

bool LocalBus::is_source(const std::string& topic, const std::string& type_key, const frtps::InstanceHandle_t& writer) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(topic);
  if (it == topics_.end()) return false;
  for (const auto& s : it->second.sources)
    if (s.writer == writer) return s.type_key == type_key;
  return false;
}

bool LocalBus::has_sources(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(topic);
  return it != topics_.end() && !it->second.sources.empty();
}

std::vector<LocalBus::SinkRef> LocalBus::sinks(const std::string& topic, const std::string& type_key) const {
  std::vector<SinkRef> out;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(topic);
  if (it == topics_.end()) return out;
  for (const auto& s : it->second.sinks)
    if (s->type_key == type_key && s->reader.isDefined()) out.push_back(SinkRef{s, s->reader, s->wants_dds});
  return out;
}

void LocalBus::mark_discarding(const std::string& type_name) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (std::find(discarding_types_.begin(), discarding_types_.end(), type_name) == discarding_types_.end())
    discarding_types_.push_back(type_name);
}

bool LocalBus::discarding(const std::string& type_name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::find(discarding_types_.begin(), discarding_types_.end(), type_name) != discarding_types_.end();
}

}  // namespace pliant::runtime
