// dlo_latency: camera-frame-to-command latency through the running cable shape-servoing
// deployment (issue 4 benchmark: p50 <= 10 ms, i.e. >= 3x margin on the 33.3 ms frame period).
//
//   dlo_latency [--frames N] [--domain D] [--attach] [--deployment FILE] [--warmup N]
//               [--timeout S] [--csv FILE] [--log FILE] [--max-p50 MS] [name:=value ...]
//
// Without --attach it starts `pliant launch FILE domain:=D name:=value...` as a child process
// (its output goes to --log), subscribes on domain D to camera/image, dlo/contour,
// dlo/features and dlo/command, and records each sample's DDS source timestamp (wall clock of
// the writing process; same host). Frames are followed by seq chain (latency_match.hpp): image
// seq -> contour.source_seq -> features.source_seq -> first command at or after the features.
// After N matched frames (or when the deployment ends, or --timeout) it stops the launcher
// with SIGINT and prints p50/p90/p99/max per stage and end to end, and the unmatched counts.
// Images are read header-only (the 2.8 MB pixel payload is not deserialised) through the
// best-effort "large" profile, so the probe cannot slow the camera down.
//
// Exit: 0 when at least one frame was matched (and, with --max-p50, the end-to-end p50 is
// within it), 1 usage / DDS error, 2 nothing measured, 4 p50 over --max-p50.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/NotEnoughMemoryException.h>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/shape_servo_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "tools/dlo_latency/latency_match.hpp"
#include "tools/pliant/launch/deployment_process.hpp"

#ifndef PLIANT_DLO_LATENCY_SOURCE_DIR
#define PLIANT_DLO_LATENCY_SOURCE_DIR "."
#endif

namespace {

using namespace pliant::tools::dlo_latency;
namespace fdds = eprosima::fastdds::dds;

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted = true; }

// camera/image with only the header deserialised: same type name and type object as the
// generated type (it matches the bench's writer), the pixels stay in the DDS payload.
class HeaderOnlyImagePubSubType : public pliant::sensing::ImagePubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      auto* img = static_cast<pliant::sensing::Image*>(data);
      eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
      eprosima::fastcdr::Cdr deser(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
      deser.read_encapsulation();
      img->header().deserialize(deser);
    } catch (const eprosima::fastcdr::exception::NotEnoughMemoryException&) {
      return false;
    }
    return true;
  }
};

// Records (seq, source_seq, ok, source timestamp) of every valid sample of one topic.
template <class T>
class Recorder final : public fdds::DataReaderListener {
 public:
  using Extract = std::function<Stamp(const T&)>;
  Recorder(Extract extract, std::vector<Stamp>* out, std::mutex* mutex)
      : extract_(std::move(extract)), out_(out), mutex_(mutex) {}
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      Stamp s = extract_(sample_);
      s.t_ns = info.source_timestamp.to_ns();
      s.t_recv_ns = info.reception_timestamp.to_ns();
      std::lock_guard<std::mutex> lock(*mutex_);
      out_->push_back(s);
    }
  }

 private:
  Extract extract_;
  std::vector<Stamp>* out_;
  std::mutex* mutex_;
  T sample_{};
};

struct Options {
  int frames = 300;
  int warmup = 30;
  int domain = 90;
  bool attach = false;
  std::string deployment;
  std::string launcher;
  std::string log = "";
  std::string csv;
  double timeout_s = 180.0;
  double max_p50_ms = 0.0;
  std::vector<std::string> args;
  std::string image_topic = "camera/image", contour_topic = "dlo/contour", features_topic = "dlo/features",
              command_topic = "dlo/command";
};

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: dlo_latency [--frames N (300)] [--warmup N (30)] [--domain D (90)] [--attach]\n"
               "                   [--deployment FILE (deployments/dlo_shape_servo.xml)] [--launcher PATH]\n"
               "                   [--timeout S (180)] [--csv FILE] [--log FILE] [--max-p50 MS]\n"
               "                   [--image-topic T] [--contour-topic T] [--features-topic T] [--command-topic T]\n"
               "                   [name:=value ...  (passed to pliant launch; clock_mode:=ticks unless given)]\n"
               "Measures camera/image -> dlo/contour -> dlo/features -> first dlo/command latency per frame\n"
               "(DDS source timestamps, same host) through the deployment it launches (or, with --attach,\n"
               "one already running on --domain).\n");
}

bool parse(int argc, char** argv, Options* o, std::string* why) {
  auto need = [&](int& i) -> const char* {
    if (i + 1 >= argc) {
      *why = fmt::format("{} needs a value", argv[i]);
      return nullptr;
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = nullptr;
    try {
      if (a == "--help" || a == "-h") {
        usage(stdout);
        std::exit(0);
      } else if (a == "--attach") {
        o->attach = true;
      } else if (a == "--frames" || a == "--warmup" || a == "--domain") {
        if (!(v = need(i))) return false;
        const int n = std::stoi(v);
        (a == "--frames" ? o->frames : a == "--warmup" ? o->warmup : o->domain) = n;
      } else if (a == "--timeout" || a == "--max-p50") {
        if (!(v = need(i))) return false;
        (a == "--timeout" ? o->timeout_s : o->max_p50_ms) = std::stod(v);
      } else if (a == "--deployment" || a == "--launcher" || a == "--csv" || a == "--log" || a == "--image-topic" ||
                 a == "--contour-topic" || a == "--features-topic" || a == "--command-topic") {
        if (!(v = need(i))) return false;
        std::string& dst = a == "--deployment"       ? o->deployment
                           : a == "--launcher"       ? o->launcher
                           : a == "--csv"            ? o->csv
                           : a == "--log"            ? o->log
                           : a == "--image-topic"    ? o->image_topic
                           : a == "--contour-topic"  ? o->contour_topic
                           : a == "--features-topic" ? o->features_topic
                                                     : o->command_topic;
        dst = v;
      } else if (a.find(":=") != std::string::npos && a[0] != '-') {
        if (a.rfind("domain:=", 0) == 0) {
          *why = "give the domain with --domain (the probe must join it)";
          return false;
        }
        o->args.push_back(a);
      } else {
        *why = fmt::format("unknown argument '{}'", a);
        return false;
      }
    } catch (const std::exception&) {
      *why = fmt::format("{}: bad number '{}'", a, v ? v : "");
      return false;
    }
  }
  if (o->frames < 1) return (*why = "--frames must be >= 1", false);
  if (o->warmup < 0) return (*why = "--warmup must be >= 0", false);
  if (o->domain < 0 || o->domain > 232) return (*why = "--domain must be in [0, 232]", false);
  if (!(o->timeout_s > 0)) return (*why = "--timeout must be > 0", false);
  if (o->attach && !o->args.empty()) return (*why = "name:=value arguments need a launch (not --attach)", false);
  return true;
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::string why;
  if (!parse(argc, argv, &o, &why)) {
    std::fprintf(stderr, "dlo_latency: %s\n", why.c_str());
    usage(stderr);
    return 1;
  }
  if (o.deployment.empty()) {
    const char* src = std::getenv("PLIANT_SOURCE_DIR");
    o.deployment = std::string(src ? src : PLIANT_DLO_LATENCY_SOURCE_DIR) + "/deployments/dlo_shape_servo.xml";
  }
  if (o.launcher.empty()) o.launcher = pliant::launch::launcher_beside_executable().front();
  // The latency of a paced clock, as on hardware (each process runs when its input arrives):
  // ticks, unless the arguments name a clock_mode (the deployments default to lockstep, where a
  // frame also waits for the clock's rounds).
  if (!o.attach && std::none_of(o.args.begin(), o.args.end(), [](const std::string& a) { return a.rfind("clock_mode:=", 0) == 0; }))
    o.args.push_back("clock_mode:=ticks");
  if (o.log.empty()) o.log = fmt::format("/tmp/dlo_latency_{}_d{}.log", getpid(), o.domain);
  ::signal(SIGINT, on_signal);
  ::signal(SIGTERM, on_signal);

  Samples samples;
  std::mutex mutex;
  std::vector<Stamp> command_stamps;
  const std::string load_before = loadavg();
  std::unique_ptr<pliant::runtime::DdsContext> ctx;
  std::vector<fdds::DataReader*> readers;
  Recorder<pliant::sensing::Image> image_rec(
      [](const pliant::sensing::Image& m) { return Stamp{m.header().seq(), 0, 0, true}; }, &samples.images, &mutex);
  Recorder<pliant::sensing::Contour2D> contour_rec(
      [](const pliant::sensing::Contour2D& m) {
        return Stamp{m.header().seq(), m.source_seq(), 0, m.quality() == pliant::sensing::CONTOUR_OK};
      },
      &samples.contours, &mutex);
  Recorder<pliant::estimation::ShapeFeatures> features_rec(
      [](const pliant::estimation::ShapeFeatures& m) {
        return Stamp{m.header().seq(), m.source_seq(), 0, m.contour_ok()};
      },
      &samples.features, &mutex);
  Recorder<pliant::actuation::DualGripperCommand> command_rec(
      [](const pliant::actuation::DualGripperCommand& m) { return Stamp{m.header().seq(), 0, 0, true}; },
      &command_stamps, &mutex);
  try {
    pliant::runtime::DdsOptions dopt;
    dopt.domain = o.domain;
    dopt.participant_name = "dlo_latency";
    ctx = std::make_unique<pliant::runtime::DdsContext>(dopt);
    using Traits = pliant::idl::TypeTraits<pliant::sensing::Image>;
    Traits::register_type_objects();
    auto* image_topic = ctx->topic_for(o.image_topic, Traits::name,
                                       [] { return fdds::TypeSupport(new HeaderOnlyImagePubSubType()); });
    const auto mask = fdds::StatusMask::data_available();
    readers.push_back(ctx->create_reader(image_topic, "large", &image_rec, mask));
    readers.push_back(ctx->create_reader(ctx->topic<pliant::sensing::Contour2D>(o.contour_topic), "reliable",
                                         &contour_rec, mask));
    readers.push_back(ctx->create_reader(ctx->topic<pliant::estimation::ShapeFeatures>(o.features_topic), "reliable",
                                         &features_rec, mask));
    readers.push_back(ctx->create_reader(ctx->topic<pliant::actuation::DualGripperCommand>(o.command_topic),
                                         "reliable", &command_rec, mask));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dlo_latency: DDS: %s\n", e.what());
    return 1;
  }

  std::unique_ptr<pliant::launch::DeploymentProcess> child;
  if (!o.attach) {
    std::vector<std::string> cmd = {o.launcher,
                                    "launch",
                                    o.deployment,
                                    fmt::format("domain:={}", o.domain),
                                    "--duration",
                                    fmt::format("{}", o.timeout_s + 30.0)};
    cmd.insert(cmd.begin() + 4, o.args.begin(), o.args.end());
    try {
      // Its own process group: a terminal's Ctrl-C reaches the probe only; it stops the
      // launcher itself.
      child = std::make_unique<pliant::launch::DeploymentProcess>(cmd, o.log,
                                                                  pliant::launch::DeploymentProcessOptions{true});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dlo_latency: %s\n", e.what());
      return 1;
    }
    std::printf("launching: %s (log: %s)\n", child->command_line().c_str(), o.log.c_str());
  } else {
    std::printf("attached to domain %d\n", o.domain);
  }
  std::printf("load average at start: %s\n", load_before.c_str());
  std::fflush(stdout);

  const auto t0 = std::chrono::steady_clock::now();
  auto last_progress = t0;
  std::string end_reason = "timeout";
  std::optional<int> launcher_exit;
  auto snapshot = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    Samples s = samples;
    s.commands.clear();
    for (const Stamp& c : command_stamps) s.commands.push_back(c.t_ns);
    return s;
  };
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    if (g_interrupted) {
      end_reason = "interrupted";
      break;
    }
    if (child && (launcher_exit = child->poll())) {
      end_reason = "the deployment ended";
      break;
    }
    const Samples now_samples = snapshot();
    const MatchReport r = match(now_samples);
    if (static_cast<int>(r.frames.size()) >= o.frames + o.warmup) {
      end_reason = fmt::format("{} frames matched", r.frames.size());
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - t0 > std::chrono::duration<double>(o.timeout_s)) break;
    if (now - last_progress > std::chrono::seconds(5)) {
      last_progress = now;
      std::printf("  %.0f s: %zu images, %zu contours, %zu features, %zu commands seen, %zu frames matched\n",
                  std::chrono::duration<double>(now - t0).count(), r.images, now_samples.contours.size(),
                  now_samples.features.size(), now_samples.commands.size(), r.frames.size());
      std::fflush(stdout);
    }
  }
  const std::string load_after = loadavg();
  for (auto* rd : readers) ctx->delete_reader(rd);
  readers.clear();
  if (child) launcher_exit = child->stop(20.0);

  MatchReport r = match(snapshot());
  const std::size_t warm = std::min<std::size_t>(static_cast<std::size_t>(o.warmup), r.frames.size());
  r.frames.erase(r.frames.begin(), r.frames.begin() + static_cast<long>(warm));
  std::printf("\nstopped: %s; load average at end: %s\n", end_reason.c_str(), load_after.c_str());
  if (launcher_exit) std::printf("launcher exit code: %d\n", *launcher_exit);
  std::printf("first %zu matched frames skipped as warm-up\n\n%s", warm, format_table(r).c_str());
  if (!o.csv.empty()) {
    std::ofstream f(o.csv);
    f << "image_seq,t_image_ns,image_delivery_ms,image_to_contour_ms,contour_to_features_ms,features_to_command_ms,"
         "end_to_end_ms,contour_ok\n";
    for (const auto& fl : r.frames)
      f << fmt::format("{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{}\n", fl.image_seq, fl.t_image,
                       fl.t_image_received > 0 ? fl.image_delivery_ms() : -1.0, fl.image_to_contour_ms(),
                       fl.contour_to_features_ms(), fl.features_to_command_ms(), fl.end_to_end_ms(),
                       fl.contour_ok ? 1 : 0);
    std::printf("per-frame rows: %s\n", o.csv.c_str());
  }
  if (r.frames.empty()) {
    std::fprintf(stderr, "dlo_latency: no frame matched through the chain (launcher log: %s)\n", o.log.c_str());
    return 2;
  }
  if (static_cast<int>(r.frames.size()) < o.frames)
    std::printf("warning: %zu frames measured, %d requested\n", r.frames.size(), o.frames);
  std::vector<double> e2e;
  for (const auto& fl : r.frames) e2e.push_back(fl.end_to_end_ms());
  const Percentiles p = percentiles(e2e);
  if (o.max_p50_ms > 0) {
    const bool ok = p.p50 <= o.max_p50_ms;
    std::printf("end-to-end p50 %.2f ms %s the %.2f ms limit\n", p.p50, ok ? "within" : "OVER", o.max_p50_ms);
    if (!ok) return 4;
  }
  return 0;
}
