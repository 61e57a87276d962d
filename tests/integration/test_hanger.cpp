// test_hanger: a component whose executor hangs once (a test component for the launcher's
// hang detection, not shipped in deployments).
//
// The first process started with a given `marker` file creates the file and, once active,
// freezes for good (SIGSTOP to itself: every thread stops, the status heartbeat with them, the
// process stays alive), which is what a deadlocked or wedged process looks like from outside.
// (Blocking only the executor is not enough: the runtime's heartbeat has its own thread so
// that a long configure step does not look like a hang.) A later process finds the marker,
// runs normally and reports a successful task after `succeed_after` seconds of activity.
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "pliant/runtime/main.hpp"

namespace pliant::test {

class TestHanger : public runtime::Component {
 public:
  TestHanger() {
    marker_ = declare_parameter("marker", "", "file recording that the one hang has happened");
    succeed_after_ = declare_parameter("succeed_after", 0.5, "activity before the task result, once the hang is over")
                         .min(0.0)
                         .unit("s");
    add_periodic("tick", 20.0, [this] { tick(); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(!marker_->empty(), runtime::ConfigureError, "parameter 'marker' must name a file");
    hang_ = !std::filesystem::exists(*marker_);
    if (hang_) std::ofstream(*marker_) << ::getpid() << "\n";
  }
  void on_activate() override { activated_at_ = now_s(); }
  void tick() {
    if (hang_) {
      log().warn("hanging on purpose (marker {} created)", *marker_);
      for (;;) ::raise(SIGSTOP);  // only SIGKILL ends it; a stray SIGCONT stops it again
    }
    if (done_ || now_s() - activated_at_ < *succeed_after_) return;
    done_ = true;
    publish_result(true, {{"active_s", now_s() - activated_at_, "s"}}, "ran normally after the hang");
  }

  runtime::Param<std::string> marker_;
  runtime::Param<double> succeed_after_;
  bool hang_ = false;
  bool done_ = false;
  double activated_at_ = 0;
};

}  // namespace pliant::test

PLIANT_REGISTER_COMPONENT(pliant::test::TestHanger, "test_hanger", "Hangs its executor once (test component)")
