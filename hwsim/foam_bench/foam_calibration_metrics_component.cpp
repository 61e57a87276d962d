// foam_calibration_metrics: scores the foam calibration (deployments/foam_calibration.xml,
// issue 15). When the chain's two fits have arrived (latched, from material_fit: the material's
// modulus through the physical model on foam/material_identified, the estimator's effective E
// on foam/material), they are compared with the bench's drawn long-term small-strain modulus
// (truth/foam/material: the scorer may read truth, the chain never). Result: E_fit_Pa,
// E_se_Pa, nu_fit, residual_N, probes (the material fit's), E_model_Pa (the estimator's),
// E_true_small_strain_Pa, E_error_pct (100 (E_fit / E_true - 1)), E_error_se (|E_fit - E_true| /
// E_se: the bias in standard errors), E_model_error_pct; success iff |E_error_pct| <=
// tolerance_pct. No fit by `duration`: failure.
#include <cmath>

#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

class FoamCalibrationMetrics : public runtime::Component {
 public:
  FoamCalibrationMetrics() {
    declare_role(runtime::Role::kScorer);
    fit_ = &declare_input<estimation::FemMaterial>("identified", "foam/material_identified",
                                                   "the chain's material fit (physical model)", "latched");
    model_ = &declare_input<estimation::FemMaterial>("material", "foam/material", "the estimator's effective material",
                                                     "latched");
    truth_ = &declare_input<estimation::FemMaterial>("truth_material", "truth/foam/material", "TRUTH: drawn material",
                                                     "latched");
    tolerance_ = declare_parameter("tolerance_pct", 10.0, "success iff |E error| is within (issue 15 goal: 10 %)")
                     .range(0.0, 1000.0)
                     .unit("%");
    duration_ = declare_parameter("duration", 120.0, "no fitted material by then: failure").range(1.0, 1e5).unit("s");
    add_on_sample("identified", *fit_, [this](const estimation::FemMaterial&) { check(); });
    add_on_sample("material", *model_, [this](const estimation::FemMaterial&) { check(); });
    add_on_sample("truth_material", *truth_, [this](const estimation::FemMaterial&) { check(); });
    add_periodic("timeout", 2.0, [this] { timeout(); });
  }

 private:
  void check() {
    if (done_ || !fit_->has_sample() || !model_->has_sample() || !truth_->has_sample()) return;
    done_ = true;
    const auto& f = fit_->latest();
    const double E_true = truth_->latest().youngs_modulus();
    const double err = 100.0 * (f.youngs_modulus() / E_true - 1.0);
    const double in_se = f.youngs_modulus_se() > 0.0 ? std::abs(f.youngs_modulus() - E_true) / f.youngs_modulus_se() : NAN;
    const double E_model = model_->latest().youngs_modulus();
    const bool ok = std::isfinite(err) && std::abs(err) <= *tolerance_;
    publish_result(ok,
                   {{"E_fit_Pa", f.youngs_modulus(), "Pa"},
                    {"E_se_Pa", f.youngs_modulus_se(), "Pa"},
                    {"nu_fit", f.poisson_ratio(), ""},
                    {"residual_N", f.residual_rms(), "N"},
                    {"probes", static_cast<double>(f.samples()), ""},
                    {"E_true_small_strain_Pa", E_true, "Pa"},
                    {"E_error_pct", err, "%"},
                    {"E_error_se", in_se, ""},
                    {"E_model_Pa", E_model, "Pa"},
                    {"E_model_error_pct", 100.0 * (E_model / E_true - 1.0), "%"}},
                   fmt::format("E fit {:.0f} +- {:.0f} Pa vs true {:.0f} Pa: {:+.1f} % (estimator's effective E {:.0f} Pa)",
                               f.youngs_modulus(), f.youngs_modulus_se(), E_true, err, E_model));
  }
  void timeout() {
    if (done_ || now_s() < *duration_) return;
    done_ = true;
    publish_result(false, {}, fit_->has_sample() ? "no truth material received" : "no fitted material by the deadline");
  }

  runtime::InputPort<estimation::FemMaterial>* fit_;
  runtime::InputPort<estimation::FemMaterial>* model_;
  runtime::InputPort<estimation::FemMaterial>* truth_;
  runtime::Param<double> tolerance_, duration_;
  bool done_ = false;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamCalibrationMetrics, "foam_calibration_metrics",
                          "Scores the foam material fit against the bench's drawn modulus (issue 15)")
