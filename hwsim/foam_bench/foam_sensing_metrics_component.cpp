// foam_sensing_metrics: scores the FEM estimator's extracted pose against the truth (seed 002
// §4.1). The reference is the truth mesh's grasp triangle centroid (object frame), which the
// rigid grasp keeps at the kinematic grasp point; the estimate is fem_deformation's pose
// position (eq. 6, centroid of its grasp nodes). Over the last `window` seconds before
// `duration`: the mean absolute error per axis error_x_mm, error_y_mm, error_z_mm, and
// displacement_mm (how far the true grasp moved from its rest: the size of the test), and
// node_rms_mm: the RMS distance between the estimated mesh's nodes and the same material
// points of the truth mesh (every estimator node of the shipped refine-1 grid is a node of the
// truth's refine-r grid, fem::make_object; r from the node counts), over the same window.
#include <algorithm>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include <cmath>

#include "pliant/idl/blind_fem_traits.hpp"
#include "models/fem/tet_mesh.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class FoamSensingMetrics : public runtime::Component {
 public:
  FoamSensingMetrics() {
    declare_role(runtime::Role::kScorer);
    pose_ = &declare_input<common::PoseStamped>("pose", "foam/pose", "the estimator's pose", "sensor");
    truth_ = &declare_input<estimation::FemMeshState>("truth_mesh", "truth/foam/mesh", "TRUTH mesh", "sensor");
    mesh_ = &declare_input<estimation::FemMeshState>("mesh", "foam/mesh", "the estimator's mesh", "sensor");
    object_ = declare_parameter("object", "bar", "seed object: the grids that map estimator nodes to truth nodes")
                  .choices({"bar", "block"});
    duration_ = declare_parameter("duration", 20.0, "result at this time").range(1.0, 1e5).unit("s");
    window_ = declare_parameter("window", 2.0, "scored span before duration").range(0.1, 1e4).unit("s");
    tolerance_ = declare_parameter("tolerance_mm", 20.0, "success iff every axis error is within").range(0.0, 1e4).unit("mm");
    add_on_sample("truth_mesh", *truth_, [this](const estimation::FemMeshState& m) { on_truth(m); });
    add_on_sample("mesh", *mesh_, [this](const estimation::FemMeshState& m) { on_mesh(m); });
    add_on_sample("pose", *pose_, [this](const common::PoseStamped& p) { on_pose(p); });
    add_periodic("check", 10.0, [this] { check(); });
  }

 private:
  void on_truth(const estimation::FemMeshState& m) {
    truth_q_ = m.positions();
    truth_pos_ = Eigen::Vector3d(m.pose().position().x(), m.pose().position().y(), m.pose().position().z());
    if (!have_rest_) {
      rest_ = truth_pos_;
      have_rest_ = true;
    }
    have_truth_ = true;
  }
  void on_pose(const common::PoseStamped& p) {
    if (!have_truth_ || done_) return;
    const double t = 1e-9 * static_cast<double>(p.header().stamp_ns());
    if (t < *duration_ - *window_) return;
    const Eigen::Vector3d e(p.pose().position().x(), p.pose().position().y(), p.pose().position().z());
    abs_err_ += (e - truth_pos_).cwiseAbs();
    disp_ += (truth_pos_ - rest_).norm();
    ++n_;
  }
  // Index of each estimator node in the truth's node order (empty: the counts match no refine).
  bool build_map(std::size_t coarse_nodes, std::size_t fine_nodes) {
    const fem::BoxObject c = fem::make_object(*object_, 1);
    if (static_cast<std::size_t>(c.mesh.node_count()) != coarse_nodes) return false;
    for (int r = 1; r <= 6; ++r) {
      std::array<int, 3> nf{};
      std::size_t total = 1;
      for (int a = 0; a < 3; ++a) total *= static_cast<std::size_t>(nf[a] = (c.grid[a] - 1) * r + 1);
      if (total != fine_nodes) continue;
      map_.clear();
      for (int k = 0; k < c.grid[2]; ++k)
        for (int j = 0; j < c.grid[1]; ++j)
          for (int i = 0; i < c.grid[0]; ++i) map_.push_back(r * i + nf[0] * (r * j + nf[1] * r * k));
      return true;
    }
    return false;
  }
  void on_mesh(const estimation::FemMeshState& m) {
    nonphysical_ = std::max<double>(nonphysical_, m.nonphysical());  // cumulative in the estimator
    if (truth_q_.empty() || done_) return;
    const double t = 1e-9 * static_cast<double>(m.header().stamp_ns());
    if (t < *duration_ - *window_) return;
    const std::size_t nc = m.positions().size() / 3, nf = truth_q_.size() / 3;
    if (map_.empty() && !build_map(nc, nf)) {
      if (!map_failed_) log().warn("node_rms: {} estimator nodes / {} truth nodes match no refinement of the {}", nc, nf,
                                   std::string(*object_));
      map_failed_ = true;
      return;
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < nc; ++i)
      for (int d = 0; d < 3; ++d) {
        const double e = m.positions()[3 * i + d] - truth_q_[3 * map_[i] + d];
        sum += e * e;
      }
    node_sq_ += sum / static_cast<double>(nc);
    ++node_n_;
  }
  void check() {
    if (done_ || now_s() < *duration_) return;
    done_ = true;
    if (n_ == 0) {
      publish_result(false, {{"nonphysical", nonphysical_, ""}},
                     fmt::format("no estimated pose in the scored window ({:.0f} estimator steps refused as non-physical)",
                                 nonphysical_));
      return;
    }
    const Eigen::Vector3d e = 1e3 * abs_err_ / static_cast<double>(n_);
    const bool ok = (e.array() <= *tolerance_).all();
    publish_result(ok,
                   {{"error_x_mm", e.x(), "mm"},
                    {"error_y_mm", e.y(), "mm"},
                    {"error_z_mm", e.z(), "mm"},
                    {"displacement_mm", 1e3 * disp_ / static_cast<double>(n_), "mm"},
                    {"samples", static_cast<double>(n_), ""},
                    {"node_rms_mm", node_n_ ? 1e3 * std::sqrt(node_sq_ / static_cast<double>(node_n_)) : NAN, "mm"},
                    {"nonphysical", nonphysical_, ""}},
                   fmt::format("pose error x {:.1f} y {:.1f} z {:.1f} mm; {:.0f} estimator steps refused as non-physical",
                               e.x(), e.y(), e.z(), nonphysical_));
  }

  runtime::InputPort<common::PoseStamped>* pose_;
  runtime::InputPort<estimation::FemMeshState>* truth_;
  runtime::Param<double> duration_, window_, tolerance_;
  double nonphysical_ = 0.0;
  runtime::InputPort<estimation::FemMeshState>* mesh_;
  runtime::Param<std::string> object_;
  std::vector<double> truth_q_;
  std::vector<int> map_;
  bool map_failed_ = false;
  double node_sq_ = 0.0;
  std::uint64_t node_n_ = 0;
  Eigen::Vector3d truth_pos_ = Eigen::Vector3d::Zero(), rest_ = Eigen::Vector3d::Zero(),
                  abs_err_ = Eigen::Vector3d::Zero();
  double disp_ = 0.0;
  bool have_truth_ = false, have_rest_ = false, done_ = false;
  std::uint64_t n_ = 0;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamSensingMetrics, "foam_sensing_metrics",
                          "Scores the FEM estimator's pose against the truth mesh (seed 002 section 4.1)")
