// contour_file: publishes one contour read from a text file (estimation/shape_features/
// contour.hpp, read_contour_file: "u v" px per line, '#' comments), resampled to `points`
// equally spaced in arc length, on a latched port. Its use: the target shape of the cable
// shape servo when it does not come from the bench (a shape recorded earlier, drawn by hand,
// or the shape a real rig should reach); deployments/dlo_shape_servo_target_file.xml.
// The file is read at configure, so a missing or malformed file fails the launch with the
// path and line; points outside the image are the user's business (the servo's features
// and the scorer work in pixels, unbounded).
#include "estimation/shape_features/contour.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::sensing {

class ContourFile : public runtime::Component {
 public:
  ContourFile() {
    contour_ = &declare_output<Contour2D>("contour", "dlo/target_contour", "the file's contour (px, K points)",
                                          "latched");
    file_ = declare_path_parameter("file", "", "contour file: one point per line, u v (px), first end first")
                .must_exist();
    points_ = declare_parameter("points", 100, "K: resampled to this many points equally spaced in arc length")
                  .range(2, 100000);
    frame_id_ = declare_parameter("frame_id", "camera", "header frame_id of the published contour");
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(!file_->empty(), runtime::ConfigureError, "parameter 'file' is empty: name a contour file");
    PLIANT_THROW_UNLESS(frame_id_->size() <= pliant::common::FRAME_ID_MAX_LENGTH, runtime::ConfigureError,
                        "parameter 'frame_id' is {} characters, over the {} of common::Header", frame_id_->size(),
                        pliant::common::FRAME_ID_MAX_LENGTH);
    try {
      contour_px_ = dlo::resample_arc_length(dlo::read_contour_file(*file_), static_cast<int>(*points_));
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(e.what());
    }
    double length = 0.0;
    for (Eigen::Index i = 1; i < contour_px_.rows(); ++i) length += (contour_px_.row(i) - contour_px_.row(i - 1)).norm();
    length_px_ = length;
    log().info("contour '{}': {} points after resampling, length {:.1f} px, from ({:.1f}, {:.1f}) to ({:.1f}, {:.1f})",
               *file_, contour_px_.rows(), length, contour_px_(0, 0), contour_px_(0, 1),
               contour_px_(contour_px_.rows() - 1, 0), contour_px_(contour_px_.rows() - 1, 1));
  }

  void on_activate() override {
    Contour2D c;
    c.header(make_header(*frame_id_));
    c.quality(ContourQuality::CONTOUR_OK);
    c.points().resize(static_cast<std::size_t>(contour_px_.rows()));
    for (Eigen::Index i = 0; i < contour_px_.rows(); ++i) {
      c.points()[static_cast<std::size_t>(i)].x(contour_px_(i, 0));
      c.points()[static_cast<std::size_t>(i)].y(contour_px_(i, 1));
    }
    c.length_px(length_px_);
    c.source_seq(0);
    contour_->write(c);
  }

  runtime::OutputPort<Contour2D>* contour_;
  runtime::Param<std::string> file_, frame_id_;
  runtime::Param<std::int64_t> points_;
  dlo::Contour contour_px_;
  double length_px_ = 0.0;
};

}  // namespace pliant::sensing

PLIANT_REGISTER_COMPONENT(pliant::sensing::ContourFile, "contour_file",
                          "Publishes a contour read from a text file (e.g. the target shape of the cable servo)")
