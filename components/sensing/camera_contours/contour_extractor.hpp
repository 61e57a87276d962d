#pragma once
// Cable centreline extraction from camera frames (pure OpenCV, no DDS): seed 001 §4.5.2
// (missing from the seed; reconstructed, see README.md) and Fig. 5.15/5.19.
//
// Pipeline per frame (all in pixels of the full image, (0, 0) = centre of the top-left pixel,
// x right, y down):
//   1. segmentation in the ROI: gray mode `gray < gray_threshold` (0: Otsu), or HSV mode
//      `inRange(hsv_low, hsv_high)` (plus the hue-wrapped range for red when hsv_wrap_red);
//   2. morphology: opening (specks) then closing (holes), elliptic kernels;
//   3. candidates: 8-connected components of at least min_area_px. None -> NOT_FOUND; a mask
//      covering more than max_area_fraction of the ROI -> NOT_FOUND (all-dark frame); a second
//      component of at least second_candidate_ratio x the largest -> AMBIGUOUS (two cables);
//   4. topology: Zhang-Suen thinning of the candidate (thin_zhang_suen below; on the mask
//      reduced to an apparent width of ~5 px when the sub-pixel step is on), geodesic
//      diameter of the skeleton (Dijkstra, 8-neighbours) = the cable's path between its two
//      ends; any skeleton pixel farther than branch_tolerance from that path -> REJECTED
//      (branching: crossing, loop, knot or an attached blob);
//   5. geometry: the path's ends are trimmed by one width (thinning spurs into the corners
//      of the flat ends), points every ~2 px are re-centred to sub-pixel accuracy across the
//      cable (mid-point of the two edge crossings of the half-contrast level on a profile
//      along the normal), and each end is extended along a quadratic fit of the last
//      ~3 widths until the profile along it drops below the half-contrast level;
//   6. ordering: the first end is the one nearest the previous accepted contour's first point
//      (tracking), else nearest the reference point if one is set, else by `first_end`;
//   7. resampling to K points equally spaced in arc length;
//   8. checks: length >= min_length_px; with tracking, the mean point-to-point distance to
//      the previous contour <= max_jump_px and the relative length change <=
//      max_length_change, else REJECTED. After reset_after_rejections consecutive tracking
//      rejections the tracking is dropped (the next good frame is accepted as a new start).
// Rejected / not-found frames leave the tracking state unchanged.
//
// Tracked ROI (track_roi, on by default): while tracking, steps 2-5 run only in a rectangle
// around the previous accepted contour (its bounding box + track_margin_px, which covers
// max_jump_px, the cable width, the 40 px profile margin and the morphology's reach), not on
// the whole image (or `roi`). Step 1 (the segmentation) and the max_area_fraction check still
// run on the whole image, so a dark frame is recognised exactly as before. The tracked
// result is used only when it is OK and provably the full-frame result: the candidate and
// its 40 px work rectangle lie inside the tracked rectangle (away from any edge that is not
// the image's), no other region of >= min_area_px / 4 px crosses such an edge, and fewer than
// min_area_px / 4 cable-coloured pixels lie outside it (so no second cable or larger object
// can be outside). Otherwise — the cable moved out of the rectangle, something appeared
// outside it, or the tracked attempt failed for any reason — the frame is processed on the
// whole image, and that result is returned (ContourResult::search says which happened).
// When used, the tracked result equals the full-frame one bit for bit (tests pin it).

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pliant::sensing {

/// A binary image packed 64 px per word, with margins for the morphology: pixel (x, y) is bit
/// x % 64 of row(y)[x / 64] for y in [-pad_rows, rows + pad_rows) and x in [-64, 64 * words +
/// 64) (one margin word left and right of every row). Bits of x >= cols in a row's last data
/// word are unspecified (consumers clip at cols). The extractor's scratch; reusable.
struct BitImage {
  int cols = 0, rows = 0, words = 0, pad_rows = 0, stride = 0;
  std::vector<std::uint64_t> data;
  /// Resizes (contents unspecified).
  void reset(int cols_, int rows_, int pad_rows_);
  std::uint64_t* row(int y) { return &data[static_cast<size_t>(y + pad_rows) * stride + 1]; }
  const std::uint64_t* row(int y) const { return &data[static_cast<size_t>(y + pad_rows) * stride + 1]; }
  /// *out = rows x cols CV_8UC1, 255 where a bit is set.
  void unpack(cv::Mat* out) const;
};

/// Step 2 on packed bits, pixel for pixel the same as
///   cv::morphologyEx(mask_roi, tmp, MORPH_OPEN, ellipse(open_px));    (skipped if open_px == 0)
///   cv::morphologyEx(tmp, result, MORPH_CLOSE, ellipse(close_px));    (skipped if close_px == 0)
/// (without an opening: the closing of a copy of mask_roi) with OpenCV's borders: the opening
/// reads the parent image's pixels around a ROI view (outside the parent: the border value,
/// never eroding / never dilating), the later operations read the previous result with the
/// border outside it (pinned by a test against
/// cv::morphologyEx on ROIs and whole masks, random and rendered). mask_roi: CV_8UC1 of
/// 0 / 255 (the binary case: another non-zero value counts as 255, where OpenCV would take
/// grey-level minima / maxima); kernels 0..51 px. *raw_count = the non-zero pixels of mask_roi
/// (= cv::countNonZero). Tracked deployment frame: 0.75 ms CPU p50 against OpenCV's 1.1.
void open_close_binary(const cv::Mat& mask_roi, int open_px, int close_px, BitImage* out, int* raw_count = nullptr);
/// The same for the ROI `area` of a packed parent mask: = open_close_binary(m(area), ...) with
/// m = the unpacked mask (pinned by the same test).
void open_close_binary(const BitImage& mask, const cv::Rect& area, int open_px, int close_px, BitImage* out,
                       int* raw_count = nullptr);

/// *out = (gray < threshold) of a CV_8UC1 image, packed (tail bits 0) = cv::threshold(gray, m,
/// threshold - 1, 255, THRESH_BINARY_INV) (pinned by a test); returns the count of set bits.
/// threshold in [1, 256]. Step 1 in gray mode: one read of the frame, 1/8 of it written, no
/// separate count pass.
int pack_below(const cv::Mat& gray, int threshold, BitImage* out);

/// Step 5's profile march (exposed for its test): for each line, from p along sgn * nrm over
/// the blurred darkness of src (CV_8UC1; 255 - src if invert) in 0.25 px steps up to reach, the
/// edge offset where the darkness first drops to <= level (NaN if never, or outside the image):
/// the extractor's block march (fast) or the scalar reference loop. Equal, bit for bit.
struct ProfileLine {
  cv::Point2d p, nrm;
  double sgn;
};
std::vector<double> profile_edges(const cv::Mat& src, bool invert, const std::vector<ProfileLine>& lines, double reach,
                                  float level, bool fast);

/// 8-connected components of a CV_8UC1 mask (non-zero = foreground) as runs of foreground
/// pixels per row joined by union-find: the same components, areas and bounding boxes as
/// cv::connectedComponentsWithStats (pinned by a test; component numbers are in raster order
/// of each one's first run), at the cost of one byte scan of the mask (background skipped 8 px
/// at a time) plus the runs — no int32 label image (3.3 MB per tracked rectangle: 1.3 ms of a
/// tracked frame with OpenCV's labelling). The extractor's scratch; reusable across calls.
struct ConnectedRuns {
  struct Run {
    int y, x0, x1;  ///< pixels [x0, x1) of row y
  };
  struct Stats {
    int area, left, top, right, bottom;  ///< px; right / bottom exclusive
  };
  std::vector<Run> runs;
  std::vector<int> comp;     ///< per run: its component (index into stats)
  std::vector<Stats> stats;  ///< per component
  /// Throws cv::Exception on another type.
  void label(const cv::Mat& mask);
  /// The same for a packed image (its runs found 64 px at a time).
  void label(const BitImage& bits);
  /// *out = rect.size() CV_8UC1, 255 where component c's pixels fall into rect (mask coordinates).
  void paint(int c, const cv::Rect& rect, cv::Mat* out) const;
  /// *out = component c's runs, shifted by -origin (in raster order).
  void runs_of(int c, const cv::Point& origin, std::vector<Run>* out) const;

 private:
  void begin();
  // Appends run [x0, x1) of row y (rows in order, runs of a row in order) and joins it with
  // the previous row's runs it touches; row_begin / prev_* / p track the rows.
  void add_run(int y, int x0, int x1);
  void finish();
  std::vector<int> parent_;
  int row_y_ = -1, row_begin_ = 0, prev_begin_ = 0, prev_end_ = 0, p_ = 0;
};

struct ContourOptions {
  std::string mode = "gray";                   ///< "gray" (dark cable) | "hsv" (coloured cable)
  int gray_threshold = 100;                    ///< DN: cable = gray < this; 0 = Otsu
  std::array<int, 3> hsv_low{0, 100, 100};     ///< OpenCV HSV (H 0..179)
  std::array<int, 3> hsv_high{10, 255, 255};
  bool hsv_wrap_red = true;                    ///< also accept H in [180 - hsv_high[0], 179]
  cv::Rect roi;                                ///< empty = whole image
  int open_kernel_px = 3;                      ///< 0 = no opening
  int close_kernel_px = 5;                     ///< 0 = no closing
  int min_area_px = 400;                       ///< smallest candidate region
  double max_area_fraction = 0.3;              ///< of the ROI: beyond = not a cable
  double second_candidate_ratio = 0.25;        ///< second region >= ratio x largest: ambiguous
  double branch_tolerance_px = 0.0;            ///< 0 = max(1.2 x width, 6 px)
  bool subpixel = true;                        ///< step 5 refinement (false: pixel skeleton)
  int K = 100;                                 ///< output points, >= 2
  double min_length_px = 50.0;
  std::string first_end = "left";              ///< "left" | "right" | "top" | "bottom" (first frame)
  double max_jump_px = 80.0;                   ///< 0 = off
  double max_length_change = 0.25;             ///< 0 = off
  int reset_after_rejections = 5;              ///< >= 1
  bool track_roi = true;                       ///< while tracking, search around the previous contour
  /// px added on each side of the previous contour's bounding box; 0 = auto:
  /// max_jump_px (80 px when off) + 2 x the previous width + 48 px (work margin + morphology).
  double track_margin_px = 0.0;
  /// Returns false and sets *why naming the member and value if out of range.
  bool IsValid(std::string* why) const;
};

enum class ContourStatus { kOk, kNotFound, kAmbiguous, kRejected };
const char* to_string(ContourStatus s);

/// Where steps 2-5 of a frame ran.
enum class ContourSearch {
  kFull,        ///< whole image (or `roi`): not tracking, track_roi off, or nothing to gain
  kTrackedRoi,  ///< only the tracked rectangle; the result is the full-frame result
  kFallback     ///< tracked rectangle inconclusive or failed, then the whole image
};
const char* to_string(ContourSearch s);

/// CPU time (ms) of the calling thread in the pipeline's stages of one extract(), summed over
/// the attempts of a frame (a fallback runs steps 2-5 twice); OpenCV's worker threads are not
/// included (the component runs with one). CPU, not wall time, so that a loaded machine's
/// preemptions do not land in a stage. For the latency budget: the component logs their
/// percentiles, the benchmark reports them; they cost 9 reads of the thread's CPU clock.
struct ContourStageTimes {
  double segmentation = 0.0;  ///< step 1 on the whole image (threshold / HSV) + the pixel count
  double morphology = 0.0;    ///< step 2
  double labelling = 0.0;     ///< step 3: components, their stats, the guard's checks, the candidate mask
  double thinning = 0.0;      ///< step 4: width estimate, reduction, Zhang-Suen
  double path = 0.0;          ///< step 4: skeleton graph, geodesic diameter, branch check
  double geometry = 0.0;      ///< step 5: darkness image + blur, levels, re-centring, end extension
  double rest = 0.0;          ///< steps 6-8 and everything not above
  double total() const { return segmentation + morphology + labelling + thinning + path + geometry + rest; }
};

struct ContourResult {
  ContourStatus status = ContourStatus::kNotFound;
  std::string reason;                   ///< empty when kOk
  std::vector<cv::Point2d> points;      ///< px, K points, first end first; empty unless kOk
  double length_px = 0.0;               ///< polyline length of the centreline
  double width_px = 0.0;                ///< mean apparent cable width (area / length)
  ContourSearch search = ContourSearch::kFull;
  cv::Rect searched;                    ///< px, image coordinates: the rectangle of the last attempt
  std::string fallback_reason;          ///< kFallback: why the tracked rectangle was not used
  ContourStageTimes times;              ///< where this frame's time went
  bool ok() const { return status == ContourStatus::kOk; }
};

class ContourExtractor {
 public:
  /// Throws std::invalid_argument with ContourOptions::IsValid's message.
  explicit ContourExtractor(const ContourOptions& options);

  /// One frame: CV_8UC1 (gray) or CV_8UC3 (BGR). Other types, an empty image or a ROI outside
  /// the image give kRejected with the reason (no throw). HSV mode needs BGR.
  ContourResult extract(const cv::Mat& image);

  /// Drops the tracking state (the next frame is oriented by reference / first_end).
  void reset_tracking();
  /// Orientation for the first frame: the end nearest this point comes first.
  void set_reference_first_point(const cv::Point2d& p) { reference_ = p; }
  void clear_reference() { reference_.reset(); }
  bool tracking() const { return !previous_.empty(); }
  const ContourOptions& options() const { return options_; }

 private:
  // Steps 2-5 in `area` (coordinates of the segmented region `region`): the centreline in
  // region coordinates and the width, or a failure. With `guard` (a tracked rectangle
  // smaller than the region) an unprovable result sets *inconclusive with the reason.
  struct Candidate {
    ContourStatus status = ContourStatus::kNotFound;
    std::string reason;
    std::vector<cv::Point2d> pts;
    double width = 0.0;
  };
  Candidate find_candidate(const cv::Rect& area, const cv::Size& region, int raw_count, bool guard,
                           bool* inconclusive, ContourStageTimes* times);
  /// The tracked rectangle in region coordinates (region at `origin` of size `region`).
  cv::Rect tracked_rect(const cv::Point& origin, const cv::Size& region) const;
  ContourResult extract(const cv::Mat& image, ContourStageTimes* times);
  ContourResult fail(ContourStatus s, std::string reason);
  ContourOptions options_;
  std::vector<cv::Point2d> previous_;
  double previous_length_ = 0.0;
  double previous_width_ = 0.0;
  int consecutive_rejections_ = 0;
  std::optional<cv::Point2d> reference_;
  // Scratch buffers reused across frames.
  cv::Mat gray_, mask_, tmp_, tmp_small_, comp_, skel_;
  std::vector<float> tiles_;  // step 5's blurred tiles
  BitImage frame_bits_, bits_;  // step 1's mask of the region, step 2's result
  ConnectedRuns runs_;
  std::vector<ConnectedRuns::Run> cand_runs_;
};

/// cv::resize(mask, r, dst_size, 0, 0, cv::INTER_AREA) then cv::threshold(r, r, 127, 255,
/// THRESH_BINARY), bit for bit, for a 0/255 CV_8UC1 mask of src_size given by its foreground
/// runs (mask coordinates, sorted by row then x, disjoint): OpenCV 4's integer-ratio path
/// (block sums) and its general path (the float tap tables, accumulated in OpenCV's order; a
/// zero pixel adds an exact 0, so only the runs' pixels are visited) are reproduced (pinned by
/// a test against cv::resize on random masks, sizes and ratios). For downscaling only
/// (dst_size <= src_size). The thinning's reduction: cv::resize takes 0.4 ms (integer ratio) to
/// 1.4 ms (any other) on a tracked frame's work rectangle, this ~0.05 ms.
void area_reduce_binary(const std::vector<ConnectedRuns::Run>& runs, cv::Size src_size, cv::Size dst_size,
                        cv::Mat* out);

/// Zhang-Suen thinning of a CV_8UC1 mask (>= 128 = foreground) into a 0/255 skeleton: the
/// same result as cv::ximgproc::thinning(THINNING_ZHANGSUEN) (pinned by a test), but it visits
/// only foreground pixels (OpenCV's scans every pixel twice per pass): on a tracked frame
/// reduce + thin went from 2.6 to 0.7 ms. Throws cv::Exception on another type.
void thin_zhang_suen(const cv::Mat& binary, cv::Mat* skeleton);

/// Polyline utilities (px).
double polyline_length(const std::vector<cv::Point2d>& p);
/// K >= 2 points equally spaced in arc length along p (>= 2 points).
std::vector<cv::Point2d> resample_by_arc_length(const std::vector<cv::Point2d>& p, int K);
/// Distance from q to the polyline p (min over segments).
double distance_to_polyline(const cv::Point2d& q, const std::vector<cv::Point2d>& p);

}  // namespace pliant::sensing
