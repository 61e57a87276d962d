// material_fit: the foam calibration's fit (issue 15). While the arm probes (small known
// grasp displacements, held still), each contact wrench is paired with the latest kinematic
// grasp position (object frame); still windows become probes (probe_collector.hpp: the first
// is the rest and tares the force). After `probes` probes, Ceres fits E (and nu if
// fit_poisson) of the estimator's co-rotational model (material_fit.hpp) on the estimator's
// mesh refined `model_refine` times, publishes the material (latched, fem_deformation's
// `material` input), writes `result_file` if set, and reports the task result
// E_fit_Pa, E_se_Pa, nu_fit, residual_N. Invalid / NaN inputs are counted and skipped.
// Wiring contract: docs/blind_fem.md.
#include <fstream>
#include <memory>

// The Eigen-using library headers first (see curvature_fit_component.cpp).
#include "estimation/material_fit/material_fit.hpp"
#include "estimation/material_fit/probe_collector.hpp"
#include "models/fem/tet_mesh.hpp"

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::material_fit {

class MaterialFitComponent : public runtime::Component {
 public:
  MaterialFitComponent() {
    const CollectorOptions c;
    const FitOptions f;
    wrench_ = &declare_input<sensing::ContactWrench>("contact_wrench", "foam/contact_wrench",
                                                     "contact wrench on the object, object frame (force_observer)");
    grasp_ = &declare_input<common::PoseStamped>("grasp_pose", "foam/grasp_pose",
                                                 "kinematic grasp pose in the object frame (arm forward kinematics)");
    out_ = &declare_output<estimation::FemMaterial>("material", "foam/material", "identified material", "latched");
    object_ = declare_parameter("object", "bar", "seed object (Table 1): bar or block").choices({"bar", "block"});
    mesh_prefix_ = declare_path_parameter("mesh_prefix", "", "TetGen <prefix>.node/.ele; empty: shipped mesh of object");
    model_refine_ = declare_parameter("model_refine", 1,
                                      "fit on the estimator's mesh refined this many times (1: the estimator's own "
                                      "model, its effective E; 2+: closer to the continuum modulus)")
                        .range(1, 4);
    probes_ = declare_parameter("probes", 4, "probes (after the rest) before fitting").range(2, 1000);
    fit_poisson_ = declare_parameter("fit_poisson", false, "fit nu as well");
    nu_ = declare_parameter("poisson_ratio", f.poisson_ratio, "nu (fixed, or the start)").range(0.0, 0.45);
    density_ = declare_parameter("density", 26.0, "density reported with the material (catalogue)").range(1.0, 1e4).unit("kg/m^3");
    E0_ = declare_parameter("youngs_modulus_initial", f.youngs_modulus_initial, "start of the fit").range(1.0, 1e9).unit("Pa");
    still_ = declare_parameter("still_radius", c.still_radius, "grasp still within").range(1e-6, 0.01).unit("m");
    settle_ = declare_parameter("settle", c.settle, "still this long before averaging").range(0.0, 60.0).unit("s");
    window_ = declare_parameter("window", c.window, "averaging window of a probe").range(0.01, 60.0).unit("s");
    min_move_ = declare_parameter("min_move", c.min_move, "displacement between probes").range(1e-5, 0.1).unit("m");
    result_file_ = declare_path_parameter("result_file", "", "write the fitted material here (key value lines); empty: none");
    add_on_sample("collect", *wrench_, [this](const sensing::ContactWrench& w) { on_wrench(w); });
  }

 private:
  void on_configure() override {
    CollectorOptions c;
    c.still_radius = *still_;
    c.settle = *settle_;
    c.window = *window_;
    c.min_move = *min_move_;
    collector_ = std::make_unique<ProbeCollector>(c);
    fem::BoxObject obj;
    try {
      if (*model_refine_ > 1) {
        obj = fem::make_object(*object_, static_cast<int>(*model_refine_));
      } else {
        const std::string prefix =
            mesh_prefix_->empty() ? fem::shipped_mesh_dir() + "/" + *object_ : std::string(*mesh_prefix_);
        obj = fem::load_object(*object_, prefix);
      }
    } catch (const std::exception& e) {
      PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "model mesh: {}", e.what());
    }
    log().info("fit model: {} refine {}: {} nodes, {} tets", *object_, *model_refine_, obj.mesh.node_count(),
               obj.mesh.tet_count());
    model_ = std::make_unique<ProbeModel>(std::move(obj));
  }

  void on_wrench(const sensing::ContactWrench& w) {
    if (done_) return;
    if (!w.valid() || !grasp_->has_sample()) {
      ++skipped_;
      return;
    }
    const auto& g = grasp_->latest().pose().position();
    const Eigen::Vector3d p(g.x(), g.y(), g.z());
    const Eigen::Vector3d f(w.wrench().force().x(), w.wrench().force().y(), w.wrench().force().z());
    if (!collector_->add(now_s(), p, f)) return;
    const auto& probes = collector_->probes();
    if (probes.empty()) {
      log().info("rest taken (force tared)");
      return;
    }
    const auto& last = probes.back();
    log().info("probe {}: d ({:.4f}, {:.4f}, {:.4f}) m, F ({:.4f}, {:.4f}, {:.4f}) N", probes.size(), last.displacement.x(),
               last.displacement.y(), last.displacement.z(), last.force.x(), last.force.y(), last.force.z());
    if (static_cast<std::int64_t>(probes.size()) >= *probes_) fit();
  }

  void fit() {
    done_ = true;
    FitOptions o;
    o.fit_poisson = *fit_poisson_;
    o.poisson_ratio = *nu_;
    o.youngs_modulus_initial = *E0_;
    FitResult r;
    try {
      r = fit_material(*model_, collector_->probes(), o);
    } catch (const std::exception& e) {
      log().error("fit failed: {}", e.what());
      publish_result(false, {}, std::string("fit failed: ") + e.what());
      return;
    }
    log().info("fit: {} ({} samples skipped, {} dropped)", r.report, skipped_, collector_->dropped());
    estimation::FemMaterial m;
    m.header(make_header("object"));
    m.youngs_modulus(r.youngs_modulus);
    m.youngs_modulus_se(r.youngs_modulus_se);
    m.poisson_ratio(r.poisson_ratio);
    m.poisson_ratio_se(r.poisson_ratio_se);
    m.nu_fitted(*fit_poisson_);
    m.density(*density_);
    m.residual_rms(r.residual_rms);
    m.samples(static_cast<std::uint32_t>(r.samples));
    out_->write(m);
    if (!result_file_->empty()) {
      std::ofstream file(*result_file_);
      file << "youngs_modulus_pa " << r.youngs_modulus << "\nyoungs_modulus_se_pa " << r.youngs_modulus_se
           << "\npoisson_ratio " << r.poisson_ratio << "\ndensity " << *density_ << "\nresidual_n " << r.residual_rms
           << "\nprobes " << r.samples << "\n";
      if (!file) log().error("cannot write {}", *result_file_);
    }
    publish_result(r.converged,
                   {{"E_fit_Pa", r.youngs_modulus, "Pa"},
                    {"E_se_Pa", r.youngs_modulus_se, "Pa"},
                    {"nu_fit", r.poisson_ratio, ""},
                    {"residual_N", r.residual_rms, "N"}},
                   r.report);
  }

  runtime::InputPort<sensing::ContactWrench>* wrench_;
  runtime::InputPort<common::PoseStamped>* grasp_;
  runtime::OutputPort<estimation::FemMaterial>* out_;
  runtime::Param<std::string> object_, mesh_prefix_, result_file_;
  runtime::Param<std::int64_t> model_refine_, probes_;
  runtime::Param<bool> fit_poisson_;
  runtime::Param<double> nu_, density_, E0_, still_, settle_, window_, min_move_;
  std::unique_ptr<ProbeCollector> collector_;
  std::unique_ptr<ProbeModel> model_;
  std::uint64_t skipped_ = 0;
  bool done_ = false;
};

}  // namespace pliant::material_fit

PLIANT_REGISTER_COMPONENT(pliant::material_fit::MaterialFitComponent, "material_fit",
                          "Fits the foam's E (and nu) of the FEM estimator from probing data (Ceres)")
