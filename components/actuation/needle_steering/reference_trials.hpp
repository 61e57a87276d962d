#pragma once
// The targets of seed 000's needle experiments and the dissertation's tip errors: Table 6.1
// (PVC phantom) and Table 6.2 (bovine liver), task frame, mm. One copy for every evaluator
// (needle_eval through the deployment, needle_mc in-process).
#include <array>
#include <vector>

namespace pliant::needle {

struct ReferenceTrial {
  int number;                      ///< trial number in the table
  std::array<double, 3> target_mm; ///< target tip position, task frame (mm)
  double paper_error_mm;           ///< the dissertation's tip error (mm)
};

inline const std::vector<ReferenceTrial>& table_6_1() {
  static const std::vector<ReferenceTrial> t = {
      {1, {3.6, 14.9, 78.1}, 2.15},    {2, {-5.7, 20.1, 101.0}, 1.86}, {3, {-1.4, 19.7, 117.8}, 1.27},
      {4, {-0.5, 11.5, 129.1}, 1.50},  {5, {0.1, 0.9, 127.5}, 1.60},   {6, {-0.2, -10.1, 138.1}, 0.23},
      {7, {0.1, -22.0, 110.1}, 1.96},  {8, {-5.9, -40.3, 121.0}, 0.98}, {9, {-6.7, -40.6, 99.0}, 0.52}};
  return t;
}

inline const std::vector<ReferenceTrial>& table_6_2() {
  static const std::vector<ReferenceTrial> t = {{1, {11.60, -6.70, 95.00}, 0.86}, {2, {10.30, -6.10, 83.80}, 1.41},
                                                {3, {8.40, -6.50, 58.50}, 1.90},  {4, {9.90, -4.30, 105.00}, 3.93},
                                                {5, {8.90, -8.10, 61.70}, 4.55}};
  return t;
}

}  // namespace pliant::needle
