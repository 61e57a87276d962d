// needle_batch_eval: the 1500-target random experiment of seed 000 Fig. 6.15 on the exact
// model, no DDS. Prints a summary table; --csv writes one row per target.
//
//   needle_batch_eval [--targets N] [--seed S] [--step M] [--kappa-scale F] [--robust]
//                     [--poles C,OMEGA0,ZETA | --gains K1,K2,K3] [--max-rotation-speed RAD_S] [--csv FILE]

#include "actuation/needle_steering/batch_eval.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

namespace {

using pliant::needle::BatchOptions;
using pliant::needle::ErrorStats;

void usage() {
  std::fprintf(stderr,
               "usage: needle_batch_eval [--targets N] [--seed S] [--step M] "
               "[--kappa-scale F] [--robust] [--poles C,OMEGA0,ZETA | --gains K1,K2,K3] "
               "[--max-rotation-speed RAD_S] [--csv FILE]\n");
}

double parse_double(const char* flag, const char* s) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0') throw std::invalid_argument(std::string(flag) + ": not a number: " + s);
  return v;
}

void print_row(const char* name, const ErrorStats& s) {
  std::printf("%-13s %6d %9.2f %9.4f %9.4f %9.4f %9.4f\n", name, s.count, 100.0 * s.share_within,
              1e3 * s.mean, 1e3 * s.median, 1e3 * s.p95, 1e3 * s.max);
}

}  // namespace

int main(int argc, char** argv) {
  BatchOptions o;
  std::string csv;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto next = [&]() -> const char* {
        if (i + 1 >= argc) throw std::invalid_argument(a + ": missing value");
        return argv[++i];
      };
      if (a == "--targets") {
        o.num_targets = static_cast<int>(parse_double("--targets", next()));
      } else if (a == "--seed") {
        o.seed = static_cast<std::uint64_t>(std::strtoull(next(), nullptr, 10));
      } else if (a == "--step") {
        o.step_length = parse_double("--step", next());
      } else if (a == "--kappa-scale") {
        o.kappa_true_scale = parse_double("--kappa-scale", next());
      } else if (a == "--robust") {
        o.law.robust = true;
      } else if (a == "--max-rotation-speed") {
        o.law.max_rotation_speed = parse_double("--max-rotation-speed", next());
      } else if (a == "--poles" || a == "--gains") {
        // --poles C,OMEGA0,ZETA (see SteeringOptions::set_poles) or --gains K1,K2,K3.
        double p[3];
        std::string s = next();
        for (int k = 0; k < 3; ++k) {
          const auto comma = s.find(',');
          if ((k < 2) != (comma != std::string::npos)) throw std::invalid_argument(a + ": need three comma-separated numbers");
          p[k] = parse_double(a.c_str(), s.substr(0, comma).c_str());
          s = comma == std::string::npos ? "" : s.substr(comma + 1);
        }
        if (a == "--poles") {
          o.law.set_poles(p[0], p[1], p[2]);
        } else {
          o.law.k1 = p[0];
          o.law.k2 = p[1];
          o.law.k3 = p[2];
        }
      } else if (a == "--csv") {
        csv = next();
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        throw std::invalid_argument("unknown argument " + a);
      }
    }
    std::string why;
    if (!o.IsValid(&why)) throw std::invalid_argument(why);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needle_batch_eval: %s\n", e.what());
    usage();
    return 2;
  }

  const auto t0 = std::chrono::steady_clock::now();
  const pliant::needle::BatchResult r = pliant::needle::run_batch(o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("needle_batch_eval: %d targets, seed %llu, step %.3g mm, kappa %.4g 1/m (plant x%.3g), "
              "%s law, k = (%.4g, %.4g, %.4g)\n",
              o.num_targets, static_cast<unsigned long long>(o.seed), 1e3 * o.step_length, o.kappa,
              o.kappa_true_scale, o.law.robust ? "robust" : "nominal", o.law.k1, o.law.k2, o.law.k3);
  std::printf("%-13s %6s %9s %9s %9s %9s %9s\n", "set", "n", "<1mm [%]", "mean[mm]", "med[mm]",
              "p95[mm]", "max[mm]");
  print_row("in workspace", r.reachable);
  print_row("outside", r.unreachable);
  std::printf("stop reasons:");
  for (int k = 0; k < pliant::needle::kNumSteeringReasons; ++k) {
    if (r.reason_counts[k] > 0) {
      std::printf(" %s=%d", pliant::needle::to_string(static_cast<pliant::needle::SteeringReason>(k)),
                  r.reason_counts[k]);
    }
  }
  std::printf("\nleft medium: %d   wall time: %.2f s\n", r.left_medium, secs);

  if (!csv.empty()) {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "needle_batch_eval: cannot write %s\n", csv.c_str());
      return 1;
    }
    std::fprintf(f, "x,y,z,in_workspace,final_error,min_error,arc_length,steps,saturated_steps,"
                    "left_medium,reason\n");
    for (const auto& t : r.targets) {
      std::fprintf(f, "%.6f,%.6f,%.6f,%d,%.6e,%.6e,%.6f,%d,%d,%d,%s\n", t.target.x(), t.target.y(),
                   t.target.z(), t.in_workspace ? 1 : 0, t.final_error, t.min_error, t.arc_length,
                   t.steps, t.saturated_steps, t.left_medium ? 1 : 0,
                   pliant::needle::to_string(t.reason));
    }
    std::fclose(f);
  }
  return 0;
}
