// camera_contours: ordered cable centreline (Contour2D, px) from camera frames (Image samples)
// or from any OpenCV VideoCapture source (file, device, URL). The pipeline is
// contour_extractor.hpp; this file only binds it to ports and parameters. README.md.
#include <opencv2/core/utility.hpp>
#include <opencv2/videoio.hpp>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/main.hpp"
#include "sensing/camera_contours/contour_extractor.hpp"

namespace pliant::sensing {

namespace {
using runtime::worth_logging;
ContourQuality to_idl(ContourStatus s) {
  switch (s) {
    case ContourStatus::kOk: return ContourQuality::CONTOUR_OK;
    case ContourStatus::kNotFound: return ContourQuality::CONTOUR_NOT_FOUND;
    case ContourStatus::kAmbiguous: return ContourQuality::CONTOUR_AMBIGUOUS;
    case ContourStatus::kRejected: return ContourQuality::CONTOUR_REJECTED;
  }
  return ContourQuality::CONTOUR_REJECTED;
}
std::array<int, 3> ints3(const std::vector<double>& v) {
  return {static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2])};
}
}  // namespace

class CameraContours : public runtime::Component {
 public:
  CameraContours() {
    image_ = &declare_input<Image>("image", "camera/image", "camera frames (mono8 / bgr8); unused with video_source",
                                   "large");
    reference_ = &declare_input<Contour2D>(
        "reference", "dlo/target_contour",
        "optional: a contour whose first point picks the first end of the first frame (e.g. the target)", "latched");
    contour_ = &declare_output<Contour2D>("contour", "dlo/contour", "ordered centreline (px) with a quality flag");

    video_source_ = declare_parameter("video_source", "",
                                      "empty: the image input; else an OpenCV VideoCapture source: a file or URL, or "
                                      "an integer device index");
    video_rate_ = declare_parameter("video_rate", 30.0, "frame polling rate for video_source").range(0.1, 500.0).unit("Hz");
    video_loop_ = declare_parameter("video_loop", false, "rewind a video file at its end");
    mode_ = declare_parameter("mode", "gray", "segmentation: gray threshold or HSV range").choices({"gray", "hsv"});
    threshold_ = declare_parameter("gray_threshold", 100, "cable = gray < this (0: Otsu)").range(0, 255).unit("DN");
    hsv_low_ = declare_parameter("hsv_low", std::vector<double>{0, 100, 100}, "HSV lower bound (H 0..179)").range(0, 255);
    hsv_high_ = declare_parameter("hsv_high", std::vector<double>{10, 255, 255}, "HSV upper bound").range(0, 255);
    hsv_wrap_ = declare_parameter("hsv_wrap_red", true, "also accept hue in [179 - hsv_high[0], 179] (red)");
    roi_ = declare_parameter("roi", std::vector<double>{0, 0, 0, 0}, "x y width height; zeros = whole image")
               .min(0)
               .unit("px");
    open_ = declare_parameter("open_kernel", 3, "morphological opening kernel (0: off)").range(0, 51).unit("px");
    close_ = declare_parameter("close_kernel", 5, "morphological closing kernel (0: off)").range(0, 51).unit("px");
    min_area_ = declare_parameter("min_area", 400, "smallest candidate region").range(1, 100000000).unit("px");
    max_area_fraction_ = declare_parameter("max_area_fraction", 0.3, "mask beyond this ROI fraction: not a cable")
                             .range(0.001, 1.0);
    second_ratio_ = declare_parameter("second_candidate_ratio", 0.25, "second region >= ratio x largest: ambiguous")
                        .range(0.001, 1.0);
    branch_tol_ = declare_parameter("branch_tolerance", 0.0, "side-branch tolerance (0: 1.2 x width, >= 6 px)")
                      .range(0.0, 1000.0)
                      .unit("px");
    subpixel_ = declare_parameter("subpixel", true, "sub-pixel re-centring and end extension");
    K_ = declare_parameter("points", 100, "K points of the contour").range(2, 10000);
    min_length_ = declare_parameter("min_length", 50.0, "shortest accepted centreline").range(0.0, 1e6).unit("px");
    first_end_ = declare_parameter("first_end", "left", "first end of the first frame without a reference")
                     .choices({"left", "right", "top", "bottom"});
    max_jump_ = declare_parameter("max_jump", 80.0, "mean point motion between accepted frames (0: off)")
                    .range(0.0, 1e6)
                    .unit("px");
    max_length_change_ = declare_parameter("max_length_change", 0.25, "relative length change limit (0: off)")
                             .range(0.0, 10.0);
    reset_after_ = declare_parameter("reset_after_rejections", 5, "consecutive tracking rejections before a reset")
                       .range(1, 1000000);
    track_roi_ = declare_parameter("track_roi", true,
                                   "while tracking, search only around the previous contour (falls back to the "
                                   "whole image when that cannot be proven equal)");
    threads_ = declare_parameter("opencv_threads", 1,
                                 "OpenCV worker threads of this process (0: OpenCV's default, one per core); 1: "
                                 "a frame is not held up waiting for a worker that the renderer or another "
                                 "component has preempted (README)")
                   .range(0, 64);
    track_margin_ = declare_parameter("track_margin", 0.0,
                                      "tracked ROI margin around the previous contour (0: max_jump + 2 widths + 48)")
                        .range(0.0, 1e6)
                        .unit("px");

    add_on_sample("image", *image_, [this](const Image& img) { on_image(img); });
    add_on_sample("reference", *reference_, [this](const Contour2D& c) { on_reference(c); });
    add_periodic("video", video_rate_, [this] { poll_video(); });
  }

 private:
  void on_configure() override {
    ContourOptions o;
    o.mode = *mode_;
    o.gray_threshold = static_cast<int>(*threshold_);
    PLIANT_THROW_UNLESS(hsv_low_->size() == 3 && hsv_high_->size() == 3, runtime::ConfigureError,
                        "hsv_low / hsv_high need 3 values");
    o.hsv_low = ints3(*hsv_low_);
    o.hsv_high = ints3(*hsv_high_);
    o.hsv_wrap_red = *hsv_wrap_;
    PLIANT_THROW_UNLESS(roi_->size() == 4, runtime::ConfigureError, "roi needs 4 values x y width height");
    o.roi = cv::Rect(static_cast<int>((*roi_)[0]), static_cast<int>((*roi_)[1]), static_cast<int>((*roi_)[2]),
                     static_cast<int>((*roi_)[3]));
    o.open_kernel_px = static_cast<int>(*open_);
    o.close_kernel_px = static_cast<int>(*close_);
    o.min_area_px = static_cast<int>(*min_area_);
    o.max_area_fraction = *max_area_fraction_;
    o.second_candidate_ratio = *second_ratio_;
    o.branch_tolerance_px = *branch_tol_;
    o.subpixel = *subpixel_;
    o.K = static_cast<int>(*K_);
    o.min_length_px = *min_length_;
    o.first_end = *first_end_;
    o.max_jump_px = *max_jump_;
    o.max_length_change = *max_length_change_;
    o.reset_after_rejections = static_cast<int>(*reset_after_);
    o.track_roi = *track_roi_;
    o.track_margin_px = *track_margin_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    extractor_ = std::make_unique<ContourExtractor>(o);
    if (*threads_ > 0) cv::setNumThreads(static_cast<int>(*threads_));
    log().info("OpenCV threads: {}; tracked ROI {}", cv::getNumThreads(), o.track_roi ? "on" : "off");
    if (!video_source_->empty()) {
      const std::string& src = *video_source_;
      char* end = nullptr;
      const long index = std::strtol(src.c_str(), &end, 10);
      const bool is_index = end && *end == '\0';
      const bool opened = is_index ? video_.open(static_cast<int>(index)) : video_.open(src);
      PLIANT_THROW_UNLESS(opened && video_.isOpened(), runtime::ConfigureError,
                          "video_source '{}': OpenCV cannot open it", src);
      log().info("reading frames from video source '{}' at {} Hz (the image input is ignored)", src, *video_rate_);
    }
  }

  void on_finalize() override {
    log().info("finalized: {} frames, {} ok, {} not found, {} ambiguous, {} rejected; searched: {} whole image, {} "
               "tracked ROI, {} fallbacks",
               frames_, counts_[0], counts_[1], counts_[2], counts_[3], search_counts_[0], search_counts_[1],
               search_counts_[2]);
    log().info("{}", extraction_summary());
  }

  void on_reference(const Contour2D& c) {
    if (c.quality() != ContourQuality::CONTOUR_OK || c.points().empty()) return;
    extractor_->set_reference_first_point(cv::Point2d(c.points()[0].x(), c.points()[0].y()));
    log().info("reference contour received: first end near ({:.0f}, {:.0f}) px", c.points()[0].x(), c.points()[0].y());
  }

  void on_image(const Image& img) {
    if (video_.isOpened()) return;
    const std::string enc = img.encoding().to_string();
    const int type = enc == "mono8" ? CV_8UC1 : enc == "bgr8" ? CV_8UC3 : -1;
    std::string bad;
    if (type < 0)
      bad = fmt::format("unsupported encoding '{}' (mono8 or bgr8)", enc);
    else if (img.width() == 0 || img.height() == 0 || img.step() < img.width() * (type == CV_8UC3 ? 3u : 1u) ||
             img.data().size() < static_cast<std::size_t>(img.step()) * img.height())
      bad = fmt::format("malformed image {}x{} step {} with {} bytes", img.width(), img.height(), img.step(),
                        img.data().size());
    if (!bad.empty()) {
      ContourResult r;
      r.status = ContourStatus::kRejected;
      r.reason = bad;
      publish(r, img.header().stamp_ns(), img.header().seq());
      return;
    }
    const cv::Mat view(static_cast<int>(img.height()), static_cast<int>(img.width()), type,
                       const_cast<std::uint8_t*>(img.data().data()), img.step());
    last_image_area_ = view.cols * view.rows;
    const Stopwatch sw;
    const ContourResult r = extractor_->extract(view);
    record_extraction(sw, r);
    publish(r, img.header().stamp_ns(), img.header().seq());
  }

  void poll_video() {
    if (!video_.isOpened()) return;
    if (!video_.read(frame_) || frame_.empty()) {
      if (*video_loop_ && video_.set(cv::CAP_PROP_POS_FRAMES, 0) && video_.read(frame_) && !frame_.empty()) {
        log().info("video source rewound");
      } else {
        if (worth_logging(++video_failures_)) log().warn("video source gave no frame ({} times)", video_failures_);
        return;
      }
    }
    last_image_area_ = frame_.cols * frame_.rows;
    const Stopwatch sw;
    const ContourResult r = extractor_->extract(frame_);
    record_extraction(sw, r);
    publish(r, now_ns(), video_seq_++);
  }

  // Wall and CPU time (this thread's) of extract() per frame and the searched fraction of the
  // image (the latency budget, docs/dlo_shape_servo.md): the last kTimes frames are kept and
  // summarised at finalize. Wall well above CPU: the thread waited for a core (preempted);
  // CPU above the benchmark's on the same frames: the work itself got slower (cache, frame).
  struct Stopwatch {
    static double thread_cpu_ms() {
      timespec ts{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
    }
    std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
    double cpu0 = thread_cpu_ms();
  };
  void record_extraction(const Stopwatch& sw, const ContourResult& r) {
    const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sw.wall0).count();
    const double cpu = Stopwatch::thread_cpu_ms() - sw.cpu0;
    const double total = static_cast<double>(std::max(1, r.searched.width * r.searched.height));
    const double full = static_cast<double>(std::max(1, last_image_area_));
    const Timing t{wall, cpu, std::min(1.0, total / full), r.times};
    if (times_.size() < kTimes) times_.push_back(t);
    else times_[times_next_++ % kTimes] = t;
  }
  std::string extraction_summary() const {
    if (times_.empty()) return "no frames";
    auto pct_of = [&](auto get, double q) {
      std::vector<double> v;
      v.reserve(times_.size());
      for (const Timing& t : times_) v.push_back(get(t));
      std::sort(v.begin(), v.end());
      return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
    };
    auto pct = [&](double Timing::*m, double q) { return pct_of([m](const Timing& t) { return t.*m; }, q); };
    auto stage = [&](double ContourStageTimes::*m) {
      return pct_of([m](const Timing& t) { return t.stages.*m; }, 0.5);
    };
    return fmt::format("extraction over the last {} frames: wall p50 {:.2f} ms, p90 {:.2f} ms, max {:.2f} ms; "
                       "thread CPU p50 {:.2f} ms, p90 {:.2f} ms; searched fraction of the image p50 {:.2f}; stages "
                       "p50 (ms): segmentation {:.2f}, morphology {:.2f}, labelling {:.2f}, thinning {:.2f}, path "
                       "{:.2f}, geometry {:.2f}, rest {:.2f}",
                       times_.size(), pct(&Timing::wall_ms, 0.5), pct(&Timing::wall_ms, 0.9),
                       pct(&Timing::wall_ms, 1.0), pct(&Timing::cpu_ms, 0.5), pct(&Timing::cpu_ms, 0.9),
                       pct(&Timing::searched, 0.5), stage(&ContourStageTimes::segmentation),
                       stage(&ContourStageTimes::morphology), stage(&ContourStageTimes::labelling),
                       stage(&ContourStageTimes::thinning), stage(&ContourStageTimes::path),
                       stage(&ContourStageTimes::geometry), stage(&ContourStageTimes::rest));
  }

  void publish(const ContourResult& r, std::int64_t stamp_ns, std::uint64_t source_seq) {
    ++frames_;
    ++counts_[static_cast<int>(r.status)];
    const std::uint64_t nsearch = ++search_counts_[static_cast<int>(r.search)];
    if (r.search == ContourSearch::kFallback && worth_logging(nsearch))
      log().info("frame {}: tracked ROI not used ({} times): {}", source_seq, nsearch, r.fallback_reason);
    Contour2D c;
    c.header(make_header("camera"));
    if (stamp_ns != 0) c.header().stamp_ns(stamp_ns);
    c.quality(to_idl(r.status));
    c.reason(r.reason);
    c.points().resize(r.ok() ? r.points.size() : 0);
    for (size_t i = 0; i < c.points().size(); ++i) {
      c.points()[i].x(r.points[i].x);
      c.points()[i].y(r.points[i].y);
    }
    c.length_px(r.length_px);
    c.source_seq(source_seq);
    contour_->write(c);
    // Log every change of quality, and repeated failures at 1st/10th/100th... occurrence.
    if (!r.ok()) {
      const std::uint64_t n = ++reason_counts_[r.reason.substr(0, r.reason.find_first_of("0123456789"))];
      if (r.status != last_status_ || worth_logging(n))
        log().warn("frame {}: contour {}: {}", source_seq, to_string(r.status), r.reason);
    } else if (last_status_ != ContourStatus::kOk || frames_ == 1) {
      log().info("frame {}: contour ok ({} points, {:.0f} px long, {:.1f} px wide)", source_seq, r.points.size(),
                 r.length_px, r.width_px);
    }
    last_status_ = r.status;
  }

  runtime::InputPort<Image>* image_;
  runtime::InputPort<Contour2D>* reference_;
  runtime::OutputPort<Contour2D>* contour_;
  runtime::Param<std::string> video_source_, mode_, first_end_;
  runtime::Param<double> video_rate_, max_area_fraction_, second_ratio_, branch_tol_, min_length_, max_jump_,
      max_length_change_, track_margin_;
  runtime::Param<bool> video_loop_, hsv_wrap_, subpixel_, track_roi_;
  runtime::Param<std::int64_t> threshold_, open_, close_, min_area_, K_, reset_after_, threads_;
  runtime::Param<std::vector<double>> hsv_low_, hsv_high_, roi_;

  std::unique_ptr<ContourExtractor> extractor_;
  cv::VideoCapture video_;
  cv::Mat frame_;
  std::uint64_t video_seq_ = 0, video_failures_ = 0, frames_ = 0;
  std::uint64_t counts_[4] = {0, 0, 0, 0};
  std::uint64_t search_counts_[3] = {0, 0, 0};  // ContourSearch: full, tracked ROI, fallback
  std::map<std::string, std::uint64_t> reason_counts_;
  struct Timing {
    double wall_ms, cpu_ms, searched;
    ContourStageTimes stages;
  };
  static constexpr std::size_t kTimes = 1000;
  std::vector<Timing> times_;
  int last_image_area_ = 1;
  std::size_t times_next_ = 0;
  ContourStatus last_status_ = ContourStatus::kOk;
};

}  // namespace pliant::sensing

PLIANT_REGISTER_COMPONENT(pliant::sensing::CameraContours, "camera_contours",
                          "Ordered cable centreline (px) from camera frames or an OpenCV video source")
