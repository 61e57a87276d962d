// material_fit: the foam calibration's fit (issue 15). While the arm probes (small known
// grasp displacements, held still), each contact wrench is paired with the latest kinematic
// grasp position (object frame); still windows become probes (probe_collector.hpp: the first
// is the rest and tares the force). After `probes` probes, Ceres fits E (and nu if
// fit_poisson) of the estimator's co-rotational model (material_fit.hpp) on the estimator's
// mesh refined `model_refine` times, publishes the material (latched, fem_deformation's
// `material` input), writes `result_file` if set (models/fem/material_record.hpp: the record
// fem_deformation's `material_file` loads), and, if `report_result`, reports the task result
// E_fit_Pa, E_se_Pa, nu_fit, residual_N (in foam_calibration.xml the scorer reports them with
// the truth beside them instead). Invalid / NaN inputs are counted and skipped.
// Wiring contract: docs/blind_fem.md.
#include <chrono>
#include <memory>

// The Eigen-using library headers first (see curvature_fit_component.cpp).
#include "estimation/material_fit/material_fit.hpp"
#include "estimation/material_fit/probe_collector.hpp"
#include "models/fem/material_record.hpp"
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
    out_ = &declare_output<estimation::FemMaterial>(
        "material", "foam/material", "the estimator's material: E effective on its own mesh and assumptions", "latched");
    identified_out_ = &declare_output<estimation::FemMaterial>(
        "identified", "foam/material_identified",
        "the material's modulus: the fit through the physical model (model_refine, gravity)", "latched");
    object_ = declare_parameter("object", "bar", "seed object (Table 1): bar or block").choices({"bar", "block"});
    mesh_prefix_ = declare_path_parameter("mesh_prefix", "", "TetGen <prefix>.node/.ele; empty: shipped mesh of object");
    model_refine_ = declare_parameter("model_refine", 1,
                                      "fit on the estimator's mesh refined this many times (1: the estimator's own "
                                      "model, its effective E; 2+: closer to the continuum modulus)")
                        .range(1, 4);
    model_max_nodes_ = declare_parameter("model_max_nodes", 0,
                                         "work cap of the material model: the finest refinement up to model_refine "
                                         "whose mesh has at most this many nodes (a static solve's factorisation "
                                         "grows faster than the node count); 0: no cap")
                           .range(0, 1000000);
    gravity_ = declare_parameter("gravity", std::vector<double>{0.0, 0.0, 0.0},
                                 "gravity in the object frame for the material fit (rig: object z up, '0 0 -9.81'; 0: "
                                 "none); with the catalogue density")
                   .unit("m/s^2");
    estimator_gravity_ =
        declare_parameter("estimator_gravity", std::vector<double>{0.0, 0.0, 0.0},
                          "gravity the estimator (fem_deformation `gravity`, grasp rigid) runs with, object frame: "
                          "the effective E on its mesh is fitted with the same load ('0 0 0': the seed's gravity-free "
                          "model)")
            .unit("m/s^2");
    correction_step_ =
        declare_parameter("correction_step", 0.01,
                          "pad force correction (record key pad_force_correction, fem_deformation "
                          "force_correction): the secant pad stiffness of the physical model (model_refine, "
                          "gravity, its E) and of the estimator's (its mesh, its E) over +-this along each axis, "
                          "C = K_est K_phys^-1; only when the two models differ; 0: none")
            .range(0.0, 0.1)
            .unit("m");
    correction_coupling_ = declare_parameter("correction_coupling", false,
                                             "pad force correction: keep C's off-diagonal terms (false: its "
                                             "diagonal, per-direction compliance only)");
    probes_ = declare_parameter("probes", 4, "probes (after the rest) before fitting").range(2, 1000);
    fit_poisson_ = declare_parameter("fit_poisson", false, "fit nu as well");
    nu_ = declare_parameter("poisson_ratio", f.poisson_ratio, "nu (fixed, or the start)").range(0.0, 0.45);
    foam_ = declare_parameter("foam", "custom",
                              "catalogue foam (seed Table 2): soft = Bultex 26 (26 kg/m^3, E0 9000 Pa), hard = HR 45 "
                              "(45 kg/m^3, E0 18500 Pa); custom: density and youngs_modulus_initial")
                .choices({"custom", "soft", "hard"});
    density_ = declare_parameter("density", 26.0, "density reported with the material (catalogue)").range(1.0, 1e4).unit("kg/m^3");
    E0_ = declare_parameter("youngs_modulus_initial", f.youngs_modulus_initial, "start of the fit").range(1.0, 1e9).unit("Pa");
    still_ = declare_parameter("still_radius", c.still_radius, "grasp still within").range(1e-6, 0.01).unit("m");
    settle_ = declare_parameter("settle", c.settle, "still this long before averaging").range(0.0, 60.0).unit("s");
    window_ = declare_parameter("window", c.window, "averaging window of a probe").range(0.01, 60.0).unit("s");
    min_move_ = declare_parameter("min_move", c.min_move, "displacement between probes").range(1e-5, 0.1).unit("m");
    result_file_ = declare_path_parameter("result_file", "", "write the fitted material here (key value lines); empty: none");
    report_result_ = declare_parameter("report_result", true,
                                       "publish the task result (false: a scorer reports the fit, foam_calibration.xml)");
    fit_max_wall_ = declare_parameter("fit_max_wall", 900.0,
                                      "wall time the fit may take: on a lockstep clock sim time stands while it "
                                      "runs (declare_long_running), up to this bound")
                        .range(1.0, 86400.0)
                        .unit("s");
    add_on_sample("collect", *wrench_, [this](const sensing::ContactWrench& w) { on_wrench(w); });
  }

 private:
  void on_configure() override {
    // The fit runs inside the wrench callback, for a minute or more of wall time.
    declare_long_running("collect", *fit_max_wall_);
    density_value_ = *density_;
    E0_value_ = *E0_;
    if (*foam_ != "custom") {  // the catalogue, never the bench's draw
      density_value_ = *foam_ == "soft" ? 26.0 : 45.0;
      E0_value_ = *foam_ == "soft" ? 9000.0 : 18500.0;
    }
    PLIANT_THROW_UNLESS(gravity_->size() == 3, runtime::ConfigureError, "gravity needs 3 values, got {}",
                        gravity_->size());
    PLIANT_THROW_UNLESS(estimator_gravity_->size() == 3, runtime::ConfigureError,
                        "estimator_gravity needs 3 values, got {}", estimator_gravity_->size());
    CollectorOptions c;
    c.still_radius = *still_;
    c.settle = *settle_;
    c.window = *window_;
    c.min_move = *min_move_;
    collector_ = std::make_unique<ProbeCollector>(c);
    fem::BoxObject obj;
    try {
      const int refine = refinement_within(*object_, static_cast<int>(*model_refine_), *model_max_nodes_);
      if (refine != *model_refine_)
        log().info("model_refine {} -> {}: the {} mesh at {} has more than model_max_nodes {} nodes", *model_refine_,
                   refine, *object_, *model_refine_, *model_max_nodes_);
      refine_used_ = refine;
      if (refine > 1) {
        obj = fem::make_object(*object_, refine);
      } else {
        const std::string prefix =
            mesh_prefix_->empty() ? fem::shipped_mesh_dir() + "/" + *object_ : std::string(*mesh_prefix_);
        obj = fem::load_object(*object_, prefix);
      }
    } catch (const std::exception& e) {
      PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "model mesh: {}", e.what());
    }
    ProbeGravity g;
    g.gravity = Eigen::Vector3d((*gravity_)[0], (*gravity_)[1], (*gravity_)[2]);
    g.density = density_value_;
    log().info("material model: {} refine {}: {} nodes, {} tets, gravity ({}, {}, {}) m/s^2", *object_, refine_used_,
               obj.mesh.node_count(), obj.mesh.tet_count(), g.gravity.x(), g.gravity.y(), g.gravity.z());
    model_ = std::make_unique<ProbeModel>(std::move(obj), g);
    // The estimator's model (its shipped mesh, the gravity it runs with: fem_deformation's own
    // assumptions) gives the E fem_deformation should use; the same model when nothing differs.
    ProbeGravity ge;
    ge.gravity = Eigen::Vector3d((*estimator_gravity_)[0], (*estimator_gravity_)[1], (*estimator_gravity_)[2]);
    ge.density = density_value_;
    estimator_g_ = ge.enabled() ? ge.gravity : Eigen::Vector3d::Zero();
    if (refine_used_ > 1 || ge.gravity != g.gravity) {
      const std::string prefix =
          mesh_prefix_->empty() ? fem::shipped_mesh_dir() + "/" + *object_ : std::string(*mesh_prefix_);
      try {
        estimator_model_ = std::make_unique<ProbeModel>(fem::load_object(*object_, prefix), ge);
      } catch (const std::exception& e) {
        PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "estimator mesh: {}", e.what());
      }
    }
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

  estimation::FemMaterial to_msg(const FitResult& r) {
    estimation::FemMaterial m;
    m.header(make_header("object"));
    m.youngs_modulus(r.youngs_modulus);
    m.youngs_modulus_se(r.youngs_modulus_se);
    m.poisson_ratio(r.poisson_ratio);
    m.poisson_ratio_se(r.poisson_ratio_se);
    m.nu_fitted(*fit_poisson_);
    m.density(density_value_);
    m.residual_rms(r.residual_rms);
    m.samples(static_cast<std::uint32_t>(r.samples));
    return m;
  }

  void fit() {
    done_ = true;
    FitOptions o;
    o.fit_poisson = *fit_poisson_;
    o.poisson_ratio = *nu_;
    o.youngs_modulus_initial = E0_value_;
    FitResult r, re;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      r = fit_material(*model_, collector_->probes(), o);
      log().info("material fit: {} ({} samples skipped, {} dropped; {} static solves, {} Newton iterations, {:.1f} s wall)",
                 r.report, skipped_, collector_->dropped(), model_->solves(), model_->newton_iterations(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      re = r;
      if (estimator_model_) {
        re = fit_material(*estimator_model_, collector_->probes(), o);
        log().info("estimator's effective E (its mesh, gravity ({}, {}, {}) m/s^2): {}", estimator_g_.x(),
                   estimator_g_.y(), estimator_g_.z(), re.report);
      }
      if (estimator_model_ && *correction_step_ > 0.0) {
        // One E matches the estimator's mesh to the data in the direction the probes load most
        // (the bar's axis); its locking is larger in bending, so the other directions stay too
        // stiff. The physical model's compliance per direction is what the estimator lacks.
        const auto t1 = std::chrono::steady_clock::now();
        const Eigen::Matrix3d Kp = pad_stiffness(*model_, r.youngs_modulus, r.poisson_ratio, *correction_step_);
        const Eigen::Matrix3d Ke = pad_stiffness(*estimator_model_, re.youngs_modulus, re.poisson_ratio, *correction_step_);
        // The fitted E already makes the estimator reproduce the data in the direction that
        // dominates the force residuals, the stiffest (bar: its axis; block: its height); there
        // the physical model's own mismatch to the data (its E's error, the symmetric secant
        // against one-sided probes) is no correction. C is scaled to leave that direction as fitted.
        Eigen::Index s = 0;
        Kp.diagonal().maxCoeff(&s);
        correction_ = pad_force_correction(Ke, Kp);
        correction_ /= correction_(s, s);
        // Off the diagonal C carries the models' difference in the sag's axial-vertical coupling,
        // which a symmetric secant averages over pull and push: applied to the bar's 1.3 N axial
        // pull it moved the X target's z by 2 mm (docs/blind_fem.md).
        if (!*correction_coupling_) correction_ = Eigen::Matrix3d(correction_.diagonal().asDiagonal());
        have_correction_ = true;
        log().info("pad stiffness (+-{:.0f} mm secant, N/m) diag: physical ({:.3f}, {:.3f}, {:.3f}), estimator ({:.3f}, "
                   "{:.3f}, {:.3f}); force correction C = K_est K_phys^-1 = [{:.4f} {:.4f} {:.4f}; {:.4f} {:.4f} {:.4f}; "
                   "{:.4f} {:.4f} {:.4f}], scaled to 1 along axis {} ({:.1f} s wall)",
                   1e3 * *correction_step_, Kp(0, 0), Kp(1, 1), Kp(2, 2), Ke(0, 0), Ke(1, 1), Ke(2, 2), correction_(0, 0),
                   correction_(0, 1), correction_(0, 2), correction_(1, 0), correction_(1, 1), correction_(1, 2),
                   correction_(2, 0), correction_(2, 1), correction_(2, 2), s,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
      }
    } catch (const std::exception& e) {
      log().error("fit failed: {}", e.what());
      publish_result(false, {}, std::string("fit failed: ") + e.what());
      return;
    }
    // The record first: the scorer ends the run on the material samples.
    if (!result_file_->empty()) {
      fem::MaterialRecord rec;
      rec.youngs_modulus = re.youngs_modulus;
      rec.youngs_modulus_se = re.youngs_modulus_se;
      rec.poisson_ratio = re.poisson_ratio;
      rec.density = density_value_;
      rec.residual = re.residual_rms;
      rec.probes = re.samples;
      rec.object = *object_;
      rec.material_youngs_modulus = r.youngs_modulus;
      rec.estimator_gravity = {estimator_g_.x(), estimator_g_.y(), estimator_g_.z()};
      if (have_correction_) {
        rec.has_pad_force_correction = true;
        for (int i = 0; i < 9; ++i) rec.pad_force_correction[i] = correction_(i / 3, i % 3);
      }
      try {
        fem::write_material_record(*result_file_, rec);
        log().info("material record written to {}", *result_file_);
      } catch (const std::exception& e) {
        log().error("{}", e.what());
      }
    }
    estimation::FemMaterial identified = to_msg(r), effective = to_msg(re);
    identified_out_->write(identified);
    out_->write(effective);
    if (!*report_result_) return;
    publish_result(r.converged && re.converged,
                   {{"E_fit_Pa", r.youngs_modulus, "Pa"},
                    {"E_se_Pa", r.youngs_modulus_se, "Pa"},
                    {"nu_fit", r.poisson_ratio, ""},
                    {"residual_N", r.residual_rms, "N"},
                    {"E_model_Pa", re.youngs_modulus, "Pa"}},
                   r.report);
  }

  runtime::InputPort<sensing::ContactWrench>* wrench_;
  runtime::InputPort<common::PoseStamped>* grasp_;
  runtime::OutputPort<estimation::FemMaterial>* out_;
  runtime::OutputPort<estimation::FemMaterial>* identified_out_;
  runtime::Param<std::vector<double>> gravity_, estimator_gravity_;
  Eigen::Vector3d estimator_g_ = Eigen::Vector3d::Zero();
  std::unique_ptr<ProbeModel> estimator_model_;
  runtime::Param<std::string> object_, mesh_prefix_, result_file_, foam_;
  double density_value_ = 26.0, E0_value_ = 1e4;
  runtime::Param<std::int64_t> model_refine_, model_max_nodes_, probes_;
  runtime::Param<double> correction_step_, fit_max_wall_;
  runtime::Param<bool> correction_coupling_;
  Eigen::Matrix3d correction_ = Eigen::Matrix3d::Identity();
  bool have_correction_ = false;
  int refine_used_ = 1;
  runtime::Param<bool> fit_poisson_, report_result_;
  runtime::Param<double> nu_, density_, E0_, still_, settle_, window_, min_move_;
  std::unique_ptr<ProbeCollector> collector_;
  std::unique_ptr<ProbeModel> model_;
  std::uint64_t skipped_ = 0;
  bool done_ = false;
};

}  // namespace pliant::material_fit

PLIANT_REGISTER_COMPONENT(pliant::material_fit::MaterialFitComponent, "material_fit",
                          "Fits the foam's E (and nu) of the FEM estimator from probing data (Ceres)")
