// foam_press: the bench's compression press (seed 002 §4) as an instrument: compresses a fresh
// cube of the chosen foam (Table 2 with the bench's scatter of E, drawn from --seed) through the
// seed's protocol (36 mm, release to 4 mm, 44 mm) and exports the load cell's curve as CSV
// (t_s, displacement_m, force_n), as a lab press would. The cube's true modulus goes only to
// --truth-out (for scorers, e.g. foam_eval --press), never into the curve file.
//
//   foam_press [--material soft|hard] [--seed N] [--edge M] [--speed M_PER_S] [--refine R]
//              --out FILE.csv [--truth-out FILE]
#include <cstdio>
#include <fstream>
#include <string>

#include "hwsim/foam_bench/foam_press.hpp"
#include "tools/cli/arg_reader.hpp"

int main(int argc, char** argv) {
  const char* usage =
      "usage: foam_press [--material soft|hard] [--seed N] [--edge M] [--speed M_PER_S] [--refine R]\n"
      "                  --out FILE.csv [--truth-out FILE]\n"
      "Compresses a foam cube on the bench's press (36 mm, release to 4 mm, 44 mm) and writes the curve.\n";
  pliant::cli::ArgReader args(argc, argv, "foam_press", usage);
  std::string material = "soft", out, truth_out;
  long seed = 1;
  pliant::hwsim::PressOptions o;
  while (args.next()) {
    if (args.is("--material")) {
      material = args.value();
      if (material != "soft" && material != "hard") args.fail("--material " + material + ": expected soft or hard");
    } else if (args.is("--seed")) seed = static_cast<long>(args.integer(0, 1'000'000'000));
    else if (args.is("--edge")) o.edge = args.number(0.06, 1.0);
    else if (args.is("--speed")) o.speed = args.number(1e-5, 0.1);
    else if (args.is("--refine")) o.refine = static_cast<int>(args.integer(1, 4));
    else if (args.is("--out")) out = args.value();
    else if (args.is("--truth-out")) truth_out = args.value();
    else if (args.is("-h") || args.is("--help")) {
      std::fputs(usage, stdout);
      return 0;
    } else args.unknown();
  }
  if (out.empty()) args.fail("--out is required");
  o.material = pliant::hwsim::table_foam(material, static_cast<std::uint64_t>(seed), 0.08);
  o.noise_seed = static_cast<std::uint64_t>(seed) + 1;
  std::vector<pliant::hwsim::PressSample> curve;
  try {
    curve = pliant::hwsim::run_press(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "foam_press: %s\n", e.what());
    return 1;
  }
  std::ofstream f(out);
  f << "# foam_press: " << material << " foam cube, edge " << o.edge << " m, plate " << o.speed * 6e4
    << " mm/min, protocol 36 / 4 / 44 mm\nt_s,displacement_m,force_n\n";
  f.precision(8);
  for (const auto& s : curve) f << s.t << "," << s.displacement << "," << s.force << "\n";
  if (!f) {
    std::fprintf(stderr, "foam_press: cannot write %s\n", out.c_str());
    return 1;
  }
  if (!truth_out.empty()) {
    std::ofstream t(truth_out);
    t << "# TRUTH (scorers only): the cube's long-term small-strain modulus\nyoungs_modulus_pa " << o.material.youngs_modulus
      << "\n";
  }
  std::printf("foam_press: %zu samples to %s\n", curve.size(), out.c_str());
  return 0;
}
