// fem_deformation: the blind-FEM estimator (seed 002 §2-3). Each contact wrench from
// force_observer (object frame, force applied to the object) is spread over the three grasp
// nodes (barycentric weights of the triangle's centroid: 1/3 each; the torque is not applied,
// as in the seed's code) and advances the co-rotational FEM by `substeps` implicit steps of
// dt / substeps. The estimated mesh (with the pose of eqs. 6-9 on the grasp nodes) is published
// every `publish_every` samples, the pose alone after every sample.
//
// Bad input: an invalid (valid = false), non-finite or implausible (|F| > max_force) wrench is
// counted in `held` and logged (first occurrence, then every 1000th); the state is held (no
// step). A step that leaves a non-physical state (inverted elements, a grasp displacement above
// `max_displacement`, a force residual the rigid-grasp model cannot carry, a failed solve) is
// refused: the last good state is restored, counted in `nonphysical`, logged (first, then every
// 1000th, and when it recovers), the mesh state is published at once with healthy = false and
// the pose is not published (pose_servo stops on either). A header sequence jump counts the missing samples (logged once per jump). The
// material comes from the calibration: the record `material_file` (written by
// foam_calibration.xml; a missing or malformed file fails the configure step, naming it), a
// latched `material` sample (replaces it), or, with material_file empty, the parameters;
// never from the bench. Wiring contract: docs/blind_fem.md.
#include <Eigen/Cholesky>
#include <fmt/ranges.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

// The Eigen-using library headers first (see curvature_fit_component.cpp).
#include "estimation/fem_deformation/corotational_fem.hpp"
#include "estimation/fem_deformation/pose_extraction.hpp"
#include "estimation/fem_deformation/rigid_grasp.hpp"
#include "models/fem/material_record.hpp"
#include "models/fem/tet_mesh.hpp"

#include "estimation/fem_deformation/fem_deformation_component.hpp"
#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/errors.hpp"

namespace pliant::fem {

class FemDeformationComponent : public runtime::Component {
 public:
  FemDeformationComponent() {
    const FemOptions d;
    const Material m;
    wrench_ = &declare_input<sensing::ContactWrench>("contact_wrench", "foam/contact_wrench",
                                                     "contact wrench on the object, object frame (force_observer)");
    material_in_ = &declare_input<estimation::FemMaterial>("material", "foam/material",
                                                           "identified material (material_fit), replaces the parameters",
                                                           "latched");
    mesh_out_ = &declare_output<estimation::FemMeshState>("mesh", "foam/mesh", "estimated mesh and pose");
    pose_out_ = &declare_output<common::PoseStamped>("pose", "foam/pose", "pose of eqs. 6-9 on the grasp nodes, object frame");
    object_ = declare_parameter("object", "bar", "seed object (Table 1): bar or block").choices({"bar", "block"});
    mesh_prefix_ = declare_path_parameter("mesh_prefix", "",
                                          "TetGen <prefix>.node/.ele; empty: the shipped mesh of `object`");
    E_ = declare_parameter("youngs_modulus", m.youngs_modulus, "E until a material sample arrives")
             .range(1.0, 1e9)
             .unit("Pa");
    nu_ = declare_parameter("poisson_ratio", m.poisson_ratio, "nu until a material sample arrives").range(0.0, 0.49);
    density_ = declare_parameter("density", m.density, "foam density (seed Table 2)").range(1.0, 1e4).unit("kg/m^3");
    material_file_ = declare_path_parameter(
        "material_file", "",
        "calibration record (foam_calibration.xml's result_file): E, nu, density replace the parameters; empty: "
        "the parameters");
    dt_ = declare_parameter("dt", d.dt, "model time advanced per wrench sample (seed: 0.02)").range(1e-5, 1.0).unit("s");
    substeps_ = declare_parameter("substeps", 1, "implicit steps per sample (each dt / substeps)").range(1, 100);
    alpha_ = declare_parameter("mass_damping", d.mass_damping, "Rayleigh alpha").range(0.0, 1e3).unit("1/s");
    beta_ = declare_parameter("stiffness_damping", d.stiffness_damping, "Rayleigh beta").range(0.0, 10.0).unit("s");
    refactor_angle_ = declare_parameter("refactor_angle", d.refactor_angle,
                                        "element rotation drift that refactorises the system")
                          .range(0.0, 1.0)
                          .unit("rad");
    load_ = declare_parameter("load", "seed",
                              "how the wrench loads the mesh: seed = its force on the three grasp nodes, 1/3 each "
                              "(the seed's code; the torque dropped); wrench = force and torque on the hand's pad "
                              "nodes (least-norm nodal forces, spread_wrench)")
                .choices({"seed", "wrench"});
    tare_ = declare_parameter("tare", "none",
                              "first = the first valid wrench is the rest load (the seed's e_zero event at the "
                              "start: what the hand carries when it takes the object over is not deformation of "
                              "the gravity-free model); none = every wrench as it comes")
                .choices({"none", "first"});
    grasp_ = declare_parameter("grasp", "force",
                               "force = the seed's model: the grasp nodes are free and carry the force (`load`); "
                               "rigid = the hand's pad translates rigidly without rotating and the force decides "
                               "its translation (rigid_grasp.hpp: the rig's rigid hand, translation-only commands)")
                 .choices({"force", "rigid"});
    gravity_ = declare_parameter("gravity", std::vector<double>{0.0, 0.0, 0.0},
                                 "body acceleration in the object frame (grasp rigid only: the rest is the object "
                                 "settled under its weight with the pad held, the tare's state), m/s^2");
    wrench_fit_ = declare_parameter("wrench_fit", "force",
                                    "grasp rigid: what decides the pad translation. force = the force alone; "
                                    "covariance = force and torque weighted by the inverse of the wrench's "
                                    "covariance (rigid_grasp.hpp step(wrench, weight)): with the observer's drift "
                                    "model in it (force_observer force_drift) the torque about the sensor, which "
                                    "the force offset's random walk does not reach, carries the bending the "
                                    "drifting force cannot tell (needs tare first)")
                      .choices({"force", "covariance"});
    force_correction_ = declare_parameter(
        "force_correction", std::vector<double>{},
        "grasp rigid: 3x3 row-major C, the force the estimator solves for is C F (the calibration's "
        "pad_force_correction: the physical model's compliance per direction on the estimator's mesh, whose one "
        "effective E matches the bar's axis but locks more in bending); empty: the material_file's if it has one, "
        "else none");
    torque_weight_ = declare_parameter(
        "torque_weight", 0.0,
        "grasp rigid, wrench_fit force, tare first: weight of the measured moment about the model's pad centroid "
        "beside the force rows (rigid_grasp.hpp torque_weight): tells the straight from the swayed state of an axial "
        "push past the pad's sway point; with a force correction C the measured torque gets the correction force's "
        "moment at the span's mid-point (docs/blind_fem.md); 0: the force alone")
                         .range(0.0, 1e4)
                         .unit("1/m^2");
    rigid_gain_ = declare_parameter("rigid_gain", 1.0, "grasp rigid: quasi-Newton step fraction per sample").range(1e-3, 1.0);
    max_force_ = declare_parameter("max_force", 50.0, "wrenches with a larger force are refused (held)").range(0.01, 1e4).unit("N");
    max_displacement_ = declare_parameter("max_displacement", 0.1,
                                          "grasp displacement (pad translation, or the grasp centroid's) beyond which "
                                          "the estimate is refused as implausible")
                            .range(1e-4, 10.0)
                            .unit("m");
    publish_every_ = declare_parameter("publish_every", 10, "publish the mesh every n samples").range(1, 100000);
    add_on_sample("step", *wrench_, [this](const sensing::ContactWrench& w) { on_wrench(w); });
    add_on_sample("material", *material_in_, [this](const estimation::FemMaterial& m) { on_material(m); });
  }

 private:
  void on_configure() override {
    const std::string prefix =
        mesh_prefix_->empty() ? shipped_mesh_dir() + "/" + *object_ : std::string(*mesh_prefix_);
    try {
      object_data_ = load_object(*object_, prefix);
    } catch (const std::exception& e) {
      PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "mesh '{}': {}", prefix, e.what());
    }
    Material mat{*E_, *nu_, *density_};
    if (!material_file_->empty()) {
      MaterialRecord r;
      try {
        r = read_material_record(*material_file_);
      } catch (const std::runtime_error& e) {
        PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "material_file: {}", e.what());
      }
      PLIANT_THROW_UNLESS(r.object.empty() || r.object == *object_, runtime::ConfigureError,
                          "material_file '{}' was identified on the {}; this estimator models the {}",
                          std::string(*material_file_), r.object, std::string(*object_));
      mat = Material{r.youngs_modulus, r.poisson_ratio, r.density};
      if (r.has_pad_force_correction && force_correction_->empty()) {
        if (*grasp_ == "rigid" && *wrench_fit_ == "force") {
          for (int i = 0; i < 9; ++i) correction_(i / 3, i % 3) = r.pad_force_correction[i];
          corrected_ = true;
        } else {
          log().info("material_file's pad_force_correction not used: it maps the held pad's force alone (grasp "
                     "rigid, wrench_fit force)");
        }
      }
      log().info("material from {}: E {:.1f} +- {:.1f} Pa, nu {:.3f}, density {:.1f} kg/m^3", std::string(*material_file_),
                 r.youngs_modulus, r.youngs_modulus_se, r.poisson_ratio, r.density);
    }
    if (!force_correction_->empty()) {
      PLIANT_THROW_UNLESS(force_correction_->size() == 9, runtime::ConfigureError,
                          "force_correction: expected 9 values (3x3 row-major), got {}", force_correction_->size());
      PLIANT_THROW_UNLESS(*grasp_ == "rigid" && *wrench_fit_ == "force", runtime::ConfigureError,
                          "force_correction maps the held pad's force alone: it needs grasp:=rigid and wrench_fit "
                          "force");
      for (int i = 0; i < 9; ++i) correction_(i / 3, i % 3) = (*force_correction_)[i];
      corrected_ = true;
    }
    if (corrected_) {
      PLIANT_THROW_UNLESS(correction_.allFinite() && correction_.determinant() > 0.0, runtime::ConfigureError,
                          "force_correction: needs finite values and a positive determinant");
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c = correction_;
      log().info("force correction C (row-major): {}", fmt::format("{:.4f}", fmt::join(c.data(), c.data() + 9, " ")));
    }
    pad_load_ = *load_ == "wrench";
    pad_ = grasp_pad(object_data_);
    FemOptions o;
    o.dt = *dt_ / static_cast<double>(*substeps_);
    o.mass_damping = *alpha_;
    o.stiffness_damping = *beta_;
    o.refactor_angle = *refactor_angle_;
    PLIANT_THROW_UNLESS(gravity_->size() == 3, runtime::ConfigureError, "gravity: expected 3 values, got {}",
                        gravity_->size());
    const Eigen::Vector3d g((*gravity_)[0], (*gravity_)[1], (*gravity_)[2]);
    PLIANT_THROW_UNLESS(g.allFinite(), runtime::ConfigureError, "gravity: non-finite value");
    PLIANT_THROW_UNLESS(*wrench_fit_ == "force" || (*grasp_ == "rigid" && *tare_ == "first"), runtime::ConfigureError,
                        "wrench_fit covariance needs grasp rigid and tare first");
    PLIANT_THROW_UNLESS(*torque_weight_ == 0.0 || (*grasp_ == "rigid" && *wrench_fit_ == "force" && *tare_ == "first"),
                        runtime::ConfigureError, "torque_weight needs grasp rigid, wrench_fit force and tare first");
    if (*grasp_ == "rigid") {
      RigidGraspOptions ro;
      ro.torque_weight = *torque_weight_;
      ro.fem = o;
      ro.fem.gravity = g;
      ro.gain = *rigid_gain_;
      ro.max_displacement = *max_displacement_;
      try {
        rigid_ = std::make_unique<RigidGraspModel>(object_data_, mat, ro);
      } catch (const std::exception& e) {
        PLIANT_THROW_UNLESS(false, runtime::ConfigureError, "grasp rigid: {}", e.what());
      }
      const Eigen::Matrix3d& K = rigid_->pad_stiffness();
      const Eigen::Vector3d& r = rigid_->rest_force();
      log().info("rigid grasp ({} pad nodes): rest force ({:.4f}, {:.4f}, {:.4f}) N under gravity ({}, {}, {}) m/s^2, "
                 "pad stiffness diag ({:.2f}, {:.2f}, {:.2f}) N/m",
                 rigid_->pad().size(), r.x(), r.y(), r.z(), g.x(), g.y(), g.z(), K(0, 0), K(1, 1), K(2, 2));
      const Eigen::Matrix<double, 6, 3>& K6 = rigid_->pad_wrench_stiffness();
      log().info("pad wrench stiffness d[F; T about the origin]/du (rows Fx Fy Fz Tx Ty Tz; N/m, N*m/m): {}",
                 fmt::format("{:.4g}", fmt::join(K6.data(), K6.data() + 18, " ")) + " (column-major)");
    } else {
      PLIANT_THROW_UNLESS(g.squaredNorm() == 0.0, runtime::ConfigureError,
                          "gravity needs grasp:=rigid (its rest state is the sagged object held at the pad)");
      model_ = std::make_unique<CorotationalFem>(object_data_.mesh, mat, object_data_.fixed_nodes, o);
      good_q_ = model_->positions();
    }
    log().info("{}: {} nodes, {} tets, {} clamped, grasp nodes {} {} {} (1-based), E {} Pa nu {}", prefix,
               object_data_.mesh.node_count(), object_data_.mesh.tet_count(), object_data_.fixed_nodes.size(),
               object_data_.grasp_nodes[0] + 1, object_data_.grasp_nodes[1] + 1, object_data_.grasp_nodes[2] + 1,
               mat.youngs_modulus, mat.poisson_ratio);
  }

  void on_material(const estimation::FemMaterial& m) {
    try {
      Material mat{m.youngs_modulus(), m.poisson_ratio(), m.density() > 0.0 ? m.density() : *density_};
      if (rigid_)
        rigid_->set_material(mat);
      else
        model_->set_material(mat);
      log().info("material from calibration: E {:.1f} +- {:.1f} Pa, nu {:.3f}, density {:.1f} kg/m^3", mat.youngs_modulus,
                 m.youngs_modulus_se(), mat.poisson_ratio, mat.density);
    } catch (const std::exception& e) {
      log().warn("material sample refused: {}", e.what());
    }
  }

  void refuse(const std::string& why) {
    ++held_;
    if (held_ == 1 || held_ % 1000 == 0) log().warn("contact wrench refused ({} so far): {}; state held", held_, why);
  }

  void on_wrench(const sensing::ContactWrench& w) {
    if (have_seq_ && w.header().seq() > last_seq_ + 1) {
      const auto gap = w.header().seq() - last_seq_ - 1;
      lost_ += gap;
      log().warn("contact wrench sequence jump {} -> {}: {} samples missing ({} so far)", last_seq_, w.header().seq(),
                 gap, lost_);
    }
    have_seq_ = true;
    last_seq_ = w.header().seq();
    Eigen::Vector3d F(w.wrench().force().x(), w.wrench().force().y(), w.wrench().force().z());
    if (!w.valid()) return refuse("marked invalid by the observer");
    if (!F.allFinite()) return refuse("non-finite force");
    if (F.norm() > *max_force_) return refuse("force " + std::to_string(F.norm()) + " N above max_force");
    Eigen::Vector3d T(w.wrench().torque().x(), w.wrench().torque().y(), w.wrench().torque().z());
    if (pad_load_ && !T.allFinite()) return refuse("non-finite torque");
    if (*tare_ == "first") {
      if (!tared_) {
        tare_force_ = F;
        tare_torque_ = T.allFinite() ? T : Eigen::Vector3d::Zero();
        tared_ = true;
        log().info("tare: rest load F ({:.4f}, {:.4f}, {:.4f}) N, torque ({:.5f}, {:.5f}, {:.5f}) N*m", F.x(), F.y(), F.z(),
                   tare_torque_.x(), tare_torque_.y(), tare_torque_.z());
      }
      F -= tare_force_;
      T -= tare_torque_;
    }
    std::string why;  // non-empty: the step was refused as non-physical
    if (rigid_) {
      // Tared: F is the change since the rest; untared: the change from the model's rest force.
      // The correction maps a force change from the rest (the pad stiffness it derives from is
      // a secant about the rest), never the rest load itself.
      const Eigen::Vector3d dF =
          correction_ * (*tare_ == "first" ? F : Eigen::Vector3d(F - rigid_->rest_force()));
      Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();
      const bool weighted = *wrench_fit_ == "covariance";
      if (weighted) {
        if (!T.allFinite()) return refuse("non-finite torque");
        Eigen::Matrix<double, 6, 6> C;
        for (int r = 0; r < 6; ++r)
          for (int c = 0; c < 6; ++c) C(r, c) = w.covariance()[6 * r + c];
        C = (0.5 * (C + C.transpose())).eval();
        Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(C);
        if (!C.allFinite() || ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
            !(ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff()))
          return refuse("wrench covariance not positive definite (wrench_fit covariance)");
        W = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
      }
      const bool torque = *torque_weight_ > 0.0;
      if (torque && !T.allFinite()) return refuse("non-finite torque (torque_weight)");
      // The correction C maps the measured force to the one the model carries at the same pad
      // translation; the model's pad moment at that translation then differs by the correction
      // force's moment about the pad, with the span's lever (a guided beam's pad force acts at
      // mid-span): that moment moves the measured torque to the model's scale, and the force it
      // was measured with becomes C F.
      const Eigen::Vector3d Tc = torque && corrected_ ? Eigen::Vector3d(T + rigid_->span_midpoint().cross(dF - F)) : T;
      const Eigen::Vector3d Fc = torque && corrected_ ? dF : F;
      Eigen::Matrix<double, 6, 1> dW;
      dW << dF, T;
      try {
        for (std::int64_t k = 0; k < *substeps_ && why.empty(); ++k) {
          const GraspStepHealth h = weighted ? rigid_->step(dW, W) : torque ? rigid_->step(dF, Tc, Fc) : rigid_->step(dF);
          if (!h.physical) why = h.reason;
        }
      } catch (const std::exception& e) {
        rigid_->reset();
        log().error("FEM step failed ({}): estimate reset to rest", e.what());
      }
    } else {
      const Eigen::VectorXd f =
          pad_load_ ? spread_wrench(model_->node_count(), pad_, model_->positions(), F, T)
                    : spread_force(model_->node_count(), object_data_.grasp_nodes, Eigen::Vector3d::Constant(1.0 / 3.0), F);
      try {
        for (std::int64_t k = 0; k < *substeps_; ++k) model_->step(f);
        why = free_grasp_health();
      } catch (const std::exception& e) {
        why = std::string("step failed: ") + e.what();
      }
      if (why.empty()) {
        good_q_ = model_->positions();
      } else {
        // Held at rest: with the velocity it had, the next step would carry it out again.
        model_->set_state(good_q_, Eigen::VectorXd::Zero(good_q_.size()));
      }
    }
    if (!why.empty()) {
      ++nonphysical_;
      if (healthy_ || nonphysical_ % 1000 == 0)
        log().error("non-physical estimate refused ({} so far): {}; last good state held, pose not published",
                    nonphysical_, why);
      healthy_ = false;
      publish_mesh(w.header(), true);
      return;
    }
    if (!healthy_) log().warn("estimate physical again after {} refused steps", nonphysical_);
    healthy_ = true;
    ++steps_;
    const CorotationalFem& model = rigid_ ? rigid_->fem() : *model_;
    const auto& g = object_data_.grasp_nodes;
    const TrianglePose pose = extract_pose(model.position(g[0]), model.position(g[1]), model.position(g[2]));
    common::PoseStamped ps;
    ps.header(w.header());  // the sample time of the force that produced this estimate
    fill_pose(pose, ps.pose());
    pose_out_->write(ps);
    publish_mesh(w.header(), false);
  }

  // The seed's free grasp: inverted elements or a grasp centroid beyond max_displacement.
  std::string free_grasp_health() const {
    const Eigen::VectorXd& q = model_->positions();
    if (!q.allFinite()) return "non-finite mesh";
    const int inv = model_->inverted_elements(q);
    if (inv > 0) return std::to_string(inv) + " inverted elements";
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (int i : object_data_.grasp_nodes) d += (model_->position(i) - object_data_.mesh.nodes[i]) / 3.0;
    if (d.norm() > *max_displacement_)
      return "grasp displacement " + std::to_string(1e3 * d.norm()) + " mm above max_displacement";
    return {};
  }

  void publish_mesh(const common::Header& header, bool now) {
    if (!now && steps_ % static_cast<std::uint64_t>(*publish_every_) != 0) return;
    const CorotationalFem& model = rigid_ ? rigid_->fem() : *model_;
    const auto& g = object_data_.grasp_nodes;
    const TrianglePose pose = extract_pose(model.position(g[0]), model.position(g[1]), model.position(g[2]));
    estimation::FemMeshState ms;
    ms.header(header);
    ms.node_count(static_cast<std::uint32_t>(model.node_count()));
    const Eigen::VectorXd& q = model.positions();
    ms.positions().assign(q.data(), q.data() + q.size());
    fill_pose(pose, ms.pose());
    ms.kinetic_energy(model.kinetic_energy());
    ms.steps(static_cast<std::uint32_t>(steps_));
    ms.held(static_cast<std::uint32_t>(held_));
    ms.nonphysical(static_cast<std::uint32_t>(nonphysical_));
    ms.healthy(healthy_);
    mesh_out_->write(ms);
  }

  static void fill_pose(const TrianglePose& p, common::Pose& out) {
    out.position().x(p.position.x());
    out.position().y(p.position.y());
    out.position().z(p.position.z());
    out.orientation().w(p.orientation.w());
    out.orientation().x(p.orientation.x());
    out.orientation().y(p.orientation.y());
    out.orientation().z(p.orientation.z());
  }

  runtime::InputPort<sensing::ContactWrench>* wrench_;
  runtime::InputPort<estimation::FemMaterial>* material_in_;
  runtime::OutputPort<estimation::FemMeshState>* mesh_out_;
  runtime::OutputPort<common::PoseStamped>* pose_out_;
  runtime::Param<std::string> object_, mesh_prefix_, material_file_, load_, tare_, grasp_, wrench_fit_;
  runtime::Param<std::vector<double>> gravity_, force_correction_;
  Eigen::Matrix3d correction_ = Eigen::Matrix3d::Identity();
  bool corrected_ = false;
  runtime::Param<double> rigid_gain_, torque_weight_;
  std::unique_ptr<RigidGraspModel> rigid_;
  Eigen::Vector3d tare_force_ = Eigen::Vector3d::Zero(), tare_torque_ = Eigen::Vector3d::Zero();
  bool tared_ = false;
  std::vector<int> pad_;
  bool pad_load_ = false;
  runtime::Param<double> E_, nu_, density_, dt_, alpha_, beta_, refactor_angle_, max_force_, max_displacement_;
  Eigen::VectorXd good_q_;  // the free grasp's last physical state (held with zero velocity)
  std::uint64_t nonphysical_ = 0;
  bool healthy_ = true;
  runtime::Param<std::int64_t> substeps_, publish_every_;
  BoxObject object_data_;
  std::unique_ptr<CorotationalFem> model_;
  std::uint64_t steps_ = 0, held_ = 0, lost_ = 0, last_seq_ = 0;
  bool have_seq_ = false;
};

std::unique_ptr<runtime::Component> make_fem_deformation() { return std::make_unique<FemDeformationComponent>(); }

}  // namespace pliant::fem
