#pragma once
// An NDI Aurora on a pseudo-terminal: the magnetic tracker of the needle bench, speaking the
// Combined API subset that real drivers use (see
// components/sensing/magnetic_tracker/README.md), so that the magnetic_tracker driver runs
// unchanged against this emulator and against the real device.
//
// The emulator owns a pty pair. Clients open slave_path() (or the optional stable symlink)
// as they would /dev/ttyUSB0. A thread of its own answers commands; tracking data is
// sampled from the pose provider at a fixed frame rate on the emulator's clock (which a
// bench can drive with simulation time), then degraded like the device does it
// (CoilMeasurementModel): a smooth position-dependent field-distortion bias, temporally
// correlated (AR(1)) Gaussian noise, a measurement latency (the provider is asked for the
// pose `latency_s` before the frame time), quantisation to the TX resolution (0.01 mm,
// 1e-4), a 5-DOF coil (no roll), and MISSING with the out-of-volume bit outside the field
// volume. Replies leave at the line's byte rate (10 bits per byte at the current baud).
//
// Device behaviours emulated because drivers depend on them:
//  - power-up and reset state: 9600 baud, not initialised, no port handles;
//  - serial break => reset and "RESET" reply. A pty cannot carry a real break; the
//    emulator takes the in-band sequence FF 00 00 (POSIX's PARMRK encoding of a received
//    break, written by SerialPort::send_break() on ptys) as one. The RESET command does the
//    same;
//  - COMM changes the device's baud rate after its OKAY; with enforce_host_baud, bytes sent
//    while the client's termios speed differs from the device's are ignored, as a real
//    UART would see only framing errors;
//  - ERROR replies for bad CRC (04), unknown commands (01), wrong state (0C: e.g. TX
//    before TSTART; 10: set-up before INIT), bad handles (08), ...
//
// Field volume: an axis-aligned box standing in for the Aurora Planar Field Generator's
// "cube" volume: 500 x 500 x 500 mm, x and y in [-250, 250], z in [-550, -50] mm (the
// volume lies in front of the generator, along its -z axis, starting 50 mm from its face).
// The real volume has bevelled edges; a box is the documented simplification.
//
// Linux only (pty and termios semantics of the Linux tty layer).
//
// Thread-safety: the public methods may be called from any thread. The pose provider and
// the time source are called on the emulator's thread only.

#include "sensing/magnetic_tracker/ndi_protocol.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>

namespace pliant::hwsim {

/// The field volume of the emulated generator, in the field generator frame (mm).
struct FieldVolume {
  Eigen::Vector3d min_mm{-250.0, -250.0, -550.0};
  Eigen::Vector3d max_mm{250.0, 250.0, -50.0};
  bool contains(const Eigen::Vector3d& p_mm) const {
    return (p_mm.array() >= min_mm.array()).all() && (p_mm.array() <= max_mm.array()).all();
  }
};

/// Ground truth of one coil at one instant, in the field generator frame.
struct CoilTruth {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  /// Coil frame; the coil axis is its +z. A 5-DOF coil does not sense the roll about that
  /// axis, so only orientation * +z reaches the reply.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  /// False makes the coil MISSING with the out-of-volume bit regardless of the box (a
  /// bench can model a volume of any shape, or distortion, this way).
  bool in_field = true;
};

/// Truth of tool `tool_index` (0-based) at emulator time `t_s` (seconds).
using PoseProvider = std::function<CoilTruth(int tool_index, double t_s)>;
/// Emulator time in seconds (for example the bench's simulation clock). Must not go
/// backwards.
using TimeSource = std::function<double()>;
/// Whether the time source moves while the emulator waits on it (a wall clock, a free or ticks
/// sim clock), as opposed to one that stands still until the host has answered (a lockstep sim
/// clock: time stands during the round in which the driver waits for the reply).
using TimeRuns = std::function<bool()>;

struct AuroraEmulatorOptions {
  /// If set, a symlink at this path is pointed (atomically) at the slave device, so that a
  /// deployment names a stable path. An existing symlink there is replaced; any other file
  /// is an error. The link is removed when this emulator closes, unless it was re-pointed.
  std::string symlink_path;
  int num_tools = 1;              ///< coils, on ports 1..num_tools
  double frame_rate_hz = 40.0;    ///< tracking frames per second of emulator time
  double position_noise_mm = 0.0;      ///< stationary sigma per axis
  /// RMS of the TOTAL tilt angle of the reported axis (a specification's orientation
  /// figure); each of the two perpendicular components gets this / sqrt(2).
  double orientation_noise_deg = 0.0;
  /// Time constant of the noise's AR(1) correlation (emulator time, s): per frame
  /// e_k = a e_{k-1} + sqrt(1 - a^2) sigma n_k, a = exp(-1 / (frame_rate_hz * tau)).
  /// 0 = white noise.
  double noise_correlation_s = 0.0;
  /// Field distortion: a fixed, smooth bias b(p) of the reported position, |b| <= this
  /// everywhere (mm). b_i(p) = distortion_mm / sqrt(3) * sin(2 pi u_i . p / wavelength + phi_i),
  /// with unit directions u_i and phases phi_i drawn from distortion_seed (the room, not the
  /// run: the same for every seed). Its gradient also tilts nothing (position only).
  double distortion_mm = 0.0;
  double distortion_wavelength_mm = 500.0;
  std::uint64_t distortion_seed = 1;
  /// The reply of frame k reports the pose at (k / frame_rate_hz - latency_s).
  double latency_s = 0.0;
  /// Replies are written at the device's byte rate (10 bits per byte at its current baud),
  /// as a UART delivers them; false = as fast as the pty takes them.
  bool pace_bytes = true;
  double rms_error = 0.05;             ///< reported error indicator (mm)
  FieldVolume volume;
  std::uint64_t seed = 1;              ///< noise RNG seed
  /// Like a real Aurora with SROM tools: INIT assigns a handle per plugged tool (0x0A, 0x0B,
  /// ...). False: handles only come from PHRQ.
  bool auto_assign_handles = true;
  bool enforce_host_baud = true;
  /// Text of the "VER" reply (LF-separated lines).
  std::string version_text =
      "NDI Aurora emulator (pliant)\nControl firmware 007.000.000\nSerial number EMU00001";

  bool IsValid(std::string* why = nullptr) const;
};

/// The needle bench's tracker (needle_bench defaults, also tools/needle_mc): `profile` sets
/// the white-noise level — "spec" 1 mm per axis / 0.5 deg total tilt (the Aurora 5-DOF
/// figures the dissertation quotes), "paper" 3 mm / 1.5 deg (its simulations), "none" — and
/// the device effects are the bench's documented defaults: AR(1) time constant 0.1 s,
/// distortion bound 1 mm (wavelength 500 mm), latency 30 ms, paced bytes. Throws
/// std::invalid_argument for another profile name.
AuroraEmulatorOptions bench_tracker_options(const std::string& profile);

/// What the device reports for one coil in one frame: the truth plus the options' noise,
/// quantised to the TX resolution (0.01 mm, 1e-4 per quaternion component), 5-DOF (the
/// quaternion is the minimal rotation of +z onto the noisy axis; no roll).
struct CoilReading {
  bool pose_ok = false;    ///< the truth was finite and usable
  bool in_volume = false;  ///< inside opt.volume and truth.in_field
  double position_mm[3] = {0, 0, 0};
  ndi::Quaternion rotation;
};

/// The emulator's measurement model of one coil, public so that closed-loop simulators
/// without a pty (tools/needle_mc) sample exactly what the device would send: reported =
/// quantise(truth + distortion(truth) + e_k), axis tilted by the orientation noise, with the
/// AR(1) states advanced by the frames elapsed since the previous call (a skipped frame
/// still decorrelates). Draws six N(0, 1) values per call, also for an unusable pose, so the
/// noise sequence does not depend on visibility. Not thread-safe (one owner).
class CoilMeasurementModel {
 public:
  CoilMeasurementModel(const AuroraEmulatorOptions& opt, std::uint64_t seed);
  /// Reading of frame `frame` (non-decreasing; a repeated frame gets fresh noise with the
  /// AR state advanced by one frame).
  CoilReading read(const CoilTruth& truth, std::int64_t frame);
  /// The distortion bias at a field-generator position (mm).
  Eigen::Vector3d distortion_mm(const Eigen::Vector3d& p_mm) const;
  /// The AR(1) coefficient per frame (0 for white noise).
  double ar_coefficient() const { return a_; }

 private:
  AuroraEmulatorOptions opt_;
  std::mt19937_64 rng_;
  double a_ = 0.0;
  bool started_ = false;
  std::int64_t last_frame_ = 0;
  Eigen::Vector3d pos_err_ = Eigen::Vector3d::Zero();  // mm
  Eigen::Vector3d rot_err_ = Eigen::Vector3d::Zero();  // rad, per component
  Eigen::Vector3d u_[3];
  double phase_[3] = {0, 0, 0};
};

/// Recent truth of one coil for a bench whose pose provider must answer for a past time
/// (the tracker's latency): linear in position, slerp in orientation, clamped to the
/// oldest / newest sample; keeps `span_s` of history. Not thread-safe.
class CoilTruthHistory {
 public:
  explicit CoilTruthHistory(double span_s = 1.0) : span_s_(span_s) {}
  /// Appends (t must not decrease; an older t clears the history first, e.g. a clock reset).
  void push(double t_s, const CoilTruth& truth);
  /// Truth at t_s; a default CoilTruth with NaN position when empty.
  CoilTruth at(double t_s) const;
  void clear() { samples_.clear(); }

 private:
  double span_s_;
  std::vector<std::pair<double, CoilTruth>> samples_;
};

class AuroraEmulator {
 public:
  /// Creates the pty (and symlink) and starts the thread. Throws std::invalid_argument for
  /// invalid options or a null pose provider, std::runtime_error if the pty or symlink cannot
  /// be made. An empty time source means steady-clock seconds since construction.
  /// `clock_runs` (empty: always) says whether byte pacing can wait on the clock: where it
  /// does not run by itself, the line's wire time cannot pass on it and replies go out at once
  /// (they used to wait for a 20 ms wall-time bound per reply, which a 40 Hz tracker on a
  /// lockstep clock paid at every poll); the reported pose's latency_s is unaffected.
  AuroraEmulator(AuroraEmulatorOptions options, PoseProvider poses, TimeSource clock = {}, TimeRuns clock_runs = {});
  ~AuroraEmulator();  ///< stops the thread, closes the pty, removes its symlink
  AuroraEmulator(const AuroraEmulator&) = delete;
  AuroraEmulator& operator=(const AuroraEmulator&) = delete;

  /// /dev/pts/N of the slave side.
  const std::string& slave_path() const;
  /// The symlink if one was requested, else the slave path: what a driver should open.
  const std::string& device_path() const;
  /// False after close_pty() (or destruction).
  bool is_open() const;

  // Fault injection (for tests; take effect on the next replies).
  /// Corrupts one byte of each of the next n replies (their CRC no longer matches).
  void garble_next_replies(int n);
  /// Sends only the first half of the next n replies, without terminator.
  void truncate_next_replies(int n);
  /// Ignores every command received during the next `d` of wall time (a hung device).
  void stall_for(std::chrono::milliseconds d);
  /// The device vanishes: closes the pty (clients see a hang-up) and removes the symlink.
  void close_pty();

  struct Stats {
    std::uint64_t commands = 0;        ///< complete command lines received
    std::uint64_t replies = 0;         ///< replies sent
    std::uint64_t error_replies = 0;   ///< of which ERRORxx
    std::uint64_t tracking_replies = 0;
    std::uint64_t breaks = 0;          ///< resets by break or RESET
    std::uint64_t ignored_bytes = 0;   ///< dropped for baud mismatch or during a stall
    std::uint64_t faults_applied = 0;  ///< garbled + truncated replies sent
  };
  Stats stats() const;
  /// Device state, for tests and bench diagnostics.
  bool tracking() const;
  int device_baud() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pliant::hwsim
