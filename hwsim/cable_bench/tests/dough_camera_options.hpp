#pragma once
// The dough bench's overhead camera (hwsim/dough_bench): 1024 x 768 mono, f = 1400 px, 0.5003 m
// over the table, straight down. The renderer's benchmark and its frame-hash test both render
// with it, so the hashes pin the frames the benchmark times.
#include "hwsim/cable_bench/cable_camera.hpp"

namespace pliant::hwsim::testing {

inline CameraOptions dough_camera_options() {
  CameraOptions c;
  c.width = 1024;
  c.height = 768;
  c.focal_px = 1400.0;
  c.position = {0.0, 0.0, 0.5003};
  c.rpy_deg = {0.0, 0.0, 0.0};
  return c;
}

}  // namespace pliant::hwsim::testing
