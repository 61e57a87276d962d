#pragma once
// Per-frame latency matching for the cable shape-servoing chain (no DDS; unit-tested):
//
//   camera/image (seq s)  ->  dlo/contour (source_seq = s)  ->  dlo/features (source_seq =
//   contour header seq)  ->  the first dlo/command published at or after those features.
//
// Inputs are the publication times of every sample a probe saw: DDS source timestamps (ns,
// wall clock of the writer; all processes on one host share that clock). Commands carry no
// link to the features they were computed from, so "first command at or after the features'
// publication" is a lower bound of the true features->command latency: a command computed
// from the previous features but published a few microseconds after the new features were
// written counts as the new frame's. With a 100 Hz periodic servo the bound is tight
// except for that race; with a servo that also commands on each features sample it is the
// command computed from them in practice.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pliant::tools::dlo_latency {

/// One published sample: its header seq, the seq of the sample it came from (0 for images),
/// its DDS source timestamp (ns, wall) and whether it carried a usable result
/// (contour quality OK / features contour_ok; images: true).
struct Stamp {
  std::uint64_t seq = 0;
  std::uint64_t source_seq = 0;
  std::int64_t t_ns = 0;
  bool ok = true;
  std::int64_t t_recv_ns = 0;  ///< DDS reception timestamp at the probe (ns, wall); 0 = unknown
};

struct Samples {
  std::vector<Stamp> images;    ///< camera/image
  std::vector<Stamp> contours;  ///< dlo/contour (source_seq = image seq)
  std::vector<Stamp> features;  ///< dlo/features (source_seq = contour seq)
  std::vector<std::int64_t> commands;  ///< dlo/command source timestamps, ns (any order)
};

/// A frame followed through the whole chain. Times in ns (wall, source timestamps).
struct FrameLatency {
  std::uint64_t image_seq = 0;
  std::int64_t t_image = 0, t_contour = 0, t_features = 0, t_command = 0;
  /// When the probe itself received the image (0: unknown): image_delivery_ms is the
  /// transport time of a frame to a reader like camera_contours, part of image_to_contour_ms.
  std::int64_t t_image_received = 0;
  double image_delivery_ms() const { return 1e-6 * static_cast<double>(t_image_received - t_image); }
  bool contour_ok = true;  ///< false: the contour was NOT_FOUND / AMBIGUOUS / REJECTED (servo holds)
  double image_to_contour_ms() const { return 1e-6 * static_cast<double>(t_contour - t_image); }
  double contour_to_features_ms() const { return 1e-6 * static_cast<double>(t_features - t_contour); }
  double features_to_command_ms() const { return 1e-6 * static_cast<double>(t_command - t_features); }
  double end_to_end_ms() const { return 1e-6 * static_cast<double>(t_command - t_image); }
};

struct MatchReport {
  std::vector<FrameLatency> frames;  ///< fully matched frames, in image order
  std::size_t images = 0;            ///< images seen
  std::size_t without_contour = 0;   ///< images no contour named (dropped or not processed yet)
  std::size_t contour_without_image = 0;  ///< contours whose image the probe missed (best effort)
  std::size_t without_features = 0;  ///< contours no features named
  std::size_t before_first_command = 0;  ///< features published before the servo's first command (start-up)
  std::size_t without_command = 0;   ///< features after the last command seen (end of the run)
  std::size_t duplicates = 0;        ///< repeated source_seq (kept the first; a writer restart?)
  /// Frames whose stage times are negative (clock or matching error): counted, excluded.
  std::size_t inconsistent = 0;
};

/// Matches samples by seq chain as described above. Never throws; unmatched samples are
/// counted in the report.
MatchReport match(const Samples& s);

struct Percentiles {
  std::size_t n = 0;
  double p50 = 0, p90 = 0, p99 = 0, max = 0, mean = 0;  ///< ms; all 0 when n == 0
};
/// Nearest-rank percentiles (p-th: the ceil(p/100 n)-th smallest) of v (ms).
Percentiles percentiles(std::vector<double> v);

/// The table: one row per stage and end to end (n, p50/p90/p99/max/mean, ms), the image
/// delivery to the probe (when reception times are known), an end-to-end
/// row for frames with a rejected contour (the servo's hold) when there are any, then the
/// counts of unmatched samples.
std::string format_table(const MatchReport& r);

}  // namespace pliant::tools::dlo_latency
