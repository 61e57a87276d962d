#include "tools/dlo_latency/latency_match.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

namespace pliant::tools::dlo_latency {

namespace {
// source_seq -> first sample naming it.
std::unordered_map<std::uint64_t, const Stamp*> by_source(const std::vector<Stamp>& v, std::size_t* duplicates) {
  std::unordered_map<std::uint64_t, const Stamp*> m;
  m.reserve(v.size());
  for (const Stamp& s : v)
    if (!m.emplace(s.source_seq, &s).second) ++*duplicates;
  return m;
}
}  // namespace

MatchReport match(const Samples& s) {
  MatchReport r;
  r.images = s.images.size();
  std::vector<std::int64_t> commands = s.commands;
  std::sort(commands.begin(), commands.end());
  const auto contours = by_source(s.contours, &r.duplicates);
  const auto features = by_source(s.features, &r.duplicates);

  std::unordered_map<std::uint64_t, const Stamp*> images;
  images.reserve(s.images.size());
  for (const Stamp& i : s.images)
    if (!images.emplace(i.seq, &i).second) ++r.duplicates;
  for (const Stamp& c : s.contours)
    if (!images.count(c.source_seq)) ++r.contour_without_image;

  std::vector<const Stamp*> ordered;
  ordered.reserve(images.size());
  for (const auto& [seq, p] : images) ordered.push_back(p);
  std::sort(ordered.begin(), ordered.end(), [](const Stamp* a, const Stamp* b) { return a->seq < b->seq; });

  for (const Stamp* img : ordered) {
    const auto c = contours.find(img->seq);
    if (c == contours.end()) {
      ++r.without_contour;
      continue;
    }
    const auto f = features.find(c->second->seq);
    if (f == features.end()) {
      ++r.without_features;
      continue;
    }
    const std::int64_t tf = f->second->t_ns;
    if (commands.empty() || tf < commands.front()) {
      ++r.before_first_command;
      continue;
    }
    const auto cmd = std::lower_bound(commands.begin(), commands.end(), tf);
    if (cmd == commands.end()) {
      ++r.without_command;
      continue;
    }
    FrameLatency fl;
    fl.image_seq = img->seq;
    fl.t_image = img->t_ns;
    fl.t_image_received = img->t_recv_ns;
    fl.t_contour = c->second->t_ns;
    fl.t_features = tf;
    fl.t_command = *cmd;
    fl.contour_ok = c->second->ok;
    if (fl.t_contour < fl.t_image || fl.t_features < fl.t_contour) {
      ++r.inconsistent;
      continue;
    }
    r.frames.push_back(fl);
  }
  return r;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto rank = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(std::ceil(q / 100.0 * static_cast<double>(v.size())));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  p.p50 = rank(50);
  p.p90 = rank(90);
  p.p99 = rank(99);
  p.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  p.mean = sum / static_cast<double>(v.size());
  return p;
}

std::string format_table(const MatchReport& r) {
  std::string out = fmt::format("{:<34} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "stage (ms)", "n", "p50", "p90",
                                "p99", "max", "mean");
  // which: 0 all frames, 1 frames with a reception time, 2 frames with a rejected contour.
  auto row = [&](const char* name, double (FrameLatency::*f)() const, int which) {
    std::vector<double> v;
    for (const FrameLatency& fl : r.frames)
      if (which == 0 || (which == 1 && fl.t_image_received > 0) || (which == 2 && !fl.contour_ok))
        v.push_back((fl.*f)());
    const Percentiles p = percentiles(std::move(v));
    if (which != 0 && p.n == 0) return;
    out += fmt::format("{:<34} {:>6} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f}\n", name, p.n, p.p50, p.p90, p.p99,
                       p.max, p.mean);
  };
  row("image -> contour", &FrameLatency::image_to_contour_ms, 0);
  row("  (image delivery to the probe)", &FrameLatency::image_delivery_ms, 1);
  row("contour -> features", &FrameLatency::contour_to_features_ms, 0);
  row("features -> first command", &FrameLatency::features_to_command_ms, 0);
  row("image -> command (end to end)", &FrameLatency::end_to_end_ms, 0);
  row("  of which rejected frames (hold)", &FrameLatency::end_to_end_ms, 2);
  out += fmt::format(
      "frames matched {} of {} images; unmatched: {} without contour, {} contours without features, {} before the "
      "servo's first command, {} after its last, {} contours whose image the probe missed, {} inconsistent, {} "
      "duplicates\n",
      r.frames.size(), r.images, r.without_contour, r.without_features, r.before_first_command, r.without_command,
      r.contour_without_image, r.inconsistent, r.duplicates);
  return out;
}

}  // namespace pliant::tools::dlo_latency
