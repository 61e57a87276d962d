#include "sensing/camera_contours/contour_extractor.hpp"

#include <opencv2/imgproc.hpp>

#include <time.h>

#if defined(__SSE2__)
#include <emmintrin.h>  // SSE2 implies SSE (xmmintrin.h)
#endif

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <queue>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::sensing {

namespace {

// The calling thread's CPU time, ms.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Adds the thread CPU time since the previous lap (or construction) to a stage's total.
class Laps {
 public:
  void lap(double* stage) {
    const double now = thread_cpu_ms();
    *stage += now - last_;
    last_ = now;
  }

 private:
  double last_ = thread_cpu_ms();
};

// The profile source of step 5, blurred (Gaussian, sigma 1 px, 9 taps, borders reflected
// at the source's edges as cv::BORDER_REFLECT_101), computed lazily in 32 x 32 tiles: only the
// tiles a sample touches (a band of ~2 cable widths around the path) are filtered, not the
// whole work rectangle (a 3.3 MB float image per tracked frame before). Each output pixel is
// the same fixed sum wherever its tile lies (row pass, then column pass, taps in order), so a
// tracked and a full-frame frame give bit-identical profiles.
class LazyBlur {
 public:
  static constexpr int kTile = 32, kHalf = 4, kTaps = 2 * kHalf + 1, kTilePx = kTile * kTile;
  /// src: CV_8UC1; value = invert ? 255 - src : src. *pool: the tiles' storage (kept across
  /// frames by the caller, one contiguous 4 KiB block per computed tile: a sample touches one
  /// page, not four rows of a work-rectangle-wide float image).
  LazyBlur(const cv::Mat& src, bool invert, std::vector<float>* pool) : src_(src), invert_(invert), pool_(pool) {
    CV_Assert(src.type() == CV_8UC1);
    const cv::Mat k = cv::getGaussianKernel(kTaps, 1.0, CV_32F);
    for (int i = 0; i < kTaps; ++i) kernel_[i] = k.at<float>(i);
    tiles_x_ = (src.cols + kTile - 1) / kTile;
    tiles_y_ = (src.rows + kTile - 1) / kTile;
    index_.assign(static_cast<size_t>(tiles_x_) * tiles_y_, -1);
  }
  int cols() const { return src_.cols; }
  int rows() const { return src_.rows; }
  int tiles_done() const { return used_; }

  /// Bilinear sample at (x, y) (source coordinates); NaN outside. Inlined into the profile
  /// loops (tens of thousands of calls per frame).
  __attribute__((always_inline)) inline float sample(double x, double y) {
    const int cols = src_.cols, rows = src_.rows;
    if (cols < 2 || rows < 2 || x < 0 || y < 0 || x > cols - 1 || y > rows - 1)
      return std::numeric_limits<float>::quiet_NaN();
    const int x0 = std::min(static_cast<int>(x), cols - 2), y0 = std::min(static_cast<int>(y), rows - 2);
    const int ix = x0 & (kTile - 1), iy = y0 & (kTile - 1);
    float v00, v01, v10, v11;
    if (ix < kTile - 1 && iy < kTile - 1) {  // the four pixels in one tile
      const float* t = tile(x0 / kTile, y0 / kTile) + iy * kTile + ix;
      v00 = t[0];
      v01 = t[1];
      v10 = t[kTile];
      v11 = t[kTile + 1];
    } else {
      v00 = at(x0, y0);
      v01 = at(x0 + 1, y0);
      v10 = at(x0, y0 + 1);
      v11 = at(x0 + 1, y0 + 1);
    }
    return bilerp(x - x0, y - y0, v00, v01, v10, v11);
  }

  /// Step 5's profile march from p along sgn * nrm: steps k = 1, 2, ... while 0.25 k <= reach,
  /// q_k = p + (sgn * 0.25 k) * nrm (as cv::Point2d computes it); at the first sample v <= level
  /// the edge offset sgn * (0.25 k - 0.25 (level - v) / (prev - v)) (prev: the step before, c0
  /// at p); NaN when a sample is NaN (outside) or none drops. march_scalar is the reference loop.
  double march_scalar(const cv::Point2d& p, const cv::Point2d& nrm, double sgn, double reach, float c0, float level) {
    float prev = c0;
    for (double s = 0.25; s <= reach; s += 0.25) {
      const cv::Point2d q = p + sgn * s * nrm;
      const float v = sample(q.x, q.y);
      if (!std::isfinite(v)) break;
      if (v <= level) return sgn * (s - 0.25 * (level - v) / (prev - v));
      prev = v;
    }
    return std::numeric_limits<double>::quiet_NaN();
  }
  /// The same march, kBlock steps at a time when their bilinear cells all lie inside the tile of
  /// the block's first step (no tile lookup, bounds check or exit branch per sample: the values
  /// are computed first, with the same operations as sample(), then scanned in order); other
  /// steps go one by one through sample(). Same results (pinned by a test), same tiles computed.
  /// The coordinates along the line are monotonic in k (sgn * 0.25 k is exact, a product with
  /// and a sum with a fixed number round monotonically, and so do the truncation and the min),
  /// so the block's first and last steps bound all of its cells.
  double march(const cv::Point2d& p, const cv::Point2d& nrm, double sgn, double reach, float c0, float level) {
    constexpr int kBlock = 4;  // even (two steps per SSE2 vector)
    const int cols = src_.cols, rows = src_.rows;
    float prev = c0;
    int k = 1;
    while (0.25 * k <= reach) {
      if (cols >= 2 && rows >= 2 && 0.25 * (k + kBlock - 1) <= reach) {
        const double da = sgn * (0.25 * k), db = sgn * (0.25 * (k + kBlock - 1));
        const double xa = p.x + da * nrm.x, ya = p.y + da * nrm.y, xb = p.x + db * nrm.x, yb = p.y + db * nrm.y;
        if (xa >= 0 && ya >= 0 && xa <= cols - 1 && ya <= rows - 1 && xb >= 0 && yb >= 0 && xb <= cols - 1 &&
            yb <= rows - 1) {
          const int xa0 = std::min(static_cast<int>(xa), cols - 2), ya0 = std::min(static_cast<int>(ya), rows - 2);
          const int xb0 = std::min(static_cast<int>(xb), cols - 2), yb0 = std::min(static_cast<int>(yb), rows - 2);
          const int tx = xa0 / kTile, ty = ya0 / kTile;
          const int lox = std::min(xa0, xb0) - tx * kTile, hix = std::max(xa0, xb0) - tx * kTile;
          const int loy = std::min(ya0, yb0) - ty * kTile, hiy = std::max(ya0, yb0) - ty * kTile;
          if (lox >= 0 && hix < kTile - 1 && loy >= 0 && hiy < kTile - 1) {
            const float* t = tile(tx, ty);
            alignas(16) float v[kBlock];
#if defined(__SSE2__)
            // Two steps per vector, each lane the scalar operations of sample(): d = sgn * (0.25 k),
            // x = p.x + d * nrm.x, x0 = min(trunc(x), cols - 2), fx = x - x0, the bilinear sum in
            // the same order; the float pairs (v00, v01) and (v10, v11) loaded 8 bytes at a time.
            const __m128d sg = _mm_set1_pd(sgn), px = _mm_set1_pd(p.x), py = _mm_set1_pd(p.y);
            const __m128d nx = _mm_set1_pd(nrm.x), ny = _mm_set1_pd(nrm.y), one = _mm_set1_pd(1.0);
            const __m128i limx = _mm_set1_epi32(cols - 2), limy = _mm_set1_epi32(rows - 2);
            static_assert(kTile == 32, "the offsets below shift by 5");
            const __m128i base = _mm_set1_epi32(ty * kTile * kTile + tx * kTile);
            for (int j = 0; j < kBlock; j += 2) {
              const __m128d d = _mm_mul_pd(sg, _mm_mul_pd(_mm_set1_pd(0.25), _mm_set_pd(k + j + 1, k + j)));
              const __m128d x = _mm_add_pd(px, _mm_mul_pd(d, nx)), y = _mm_add_pd(py, _mm_mul_pd(d, ny));
              __m128i x0 = _mm_cvttpd_epi32(x), y0 = _mm_cvttpd_epi32(y);
              const __m128i gx = _mm_cmpgt_epi32(x0, limx), gy = _mm_cmpgt_epi32(y0, limy);
              x0 = _mm_or_si128(_mm_and_si128(gx, limx), _mm_andnot_si128(gx, x0));
              y0 = _mm_or_si128(_mm_and_si128(gy, limy), _mm_andnot_si128(gy, y0));
              const __m128d fx = _mm_sub_pd(x, _mm_cvtepi32_pd(x0)), fy = _mm_sub_pd(y, _mm_cvtepi32_pd(y0));
              const __m128i off = _mm_sub_epi32(_mm_add_epi32(_mm_slli_epi32(y0, 5), x0), base);
              const float* ca = t + _mm_cvtsi128_si32(off);
              const float* cb = t + _mm_cvtsi128_si32(_mm_shuffle_epi32(off, 1));
              const __m128 top = _mm_unpacklo_ps(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(ca)),
                                                 _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(cb)));
              const __m128 bot =
                  _mm_unpacklo_ps(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(ca + kTile)),
                                  _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(cb + kTile)));
              const __m128d v00 = _mm_cvtps_pd(top), v01 = _mm_cvtps_pd(_mm_movehl_ps(top, top));
              const __m128d v10 = _mm_cvtps_pd(bot), v11 = _mm_cvtps_pd(_mm_movehl_ps(bot, bot));
              const __m128d ox = _mm_sub_pd(one, fx), oy = _mm_sub_pd(one, fy);
              const __m128d r0 = _mm_add_pd(_mm_mul_pd(ox, v00), _mm_mul_pd(fx, v01));
              const __m128d r1 = _mm_add_pd(_mm_mul_pd(ox, v10), _mm_mul_pd(fx, v11));
              const __m128 r = _mm_cvtpd_ps(_mm_add_pd(_mm_mul_pd(oy, r0), _mm_mul_pd(fy, r1)));
              _mm_storel_pi(reinterpret_cast<__m64*>(v + j), r);
            }
#else
            for (int j = 0; j < kBlock; ++j) {
              const double d = sgn * (0.25 * (k + j));
              const double x = p.x + d * nrm.x, y = p.y + d * nrm.y;
              const int x0 = std::min(static_cast<int>(x), cols - 2), y0 = std::min(static_cast<int>(y), rows - 2);
              const float* c = t + (y0 - ty * kTile) * kTile + (x0 - tx * kTile);
              v[j] = bilerp(x - x0, y - y0, c[0], c[1], c[kTile], c[kTile + 1]);
            }
#endif
            for (int j = 0; j < kBlock; ++j) {
              if (!std::isfinite(v[j])) return std::numeric_limits<double>::quiet_NaN();
              if (v[j] <= level) return sgn * (0.25 * (k + j) - 0.25 * (level - v[j]) / (prev - v[j]));
              prev = v[j];
            }
            k += kBlock;
            continue;
          }
        }
      }
      const double s = 0.25 * k;
      const cv::Point2d q = p + sgn * s * nrm;
      const float v = sample(q.x, q.y);
      if (!std::isfinite(v)) break;
      if (v <= level) return sgn * (s - 0.25 * (level - v) / (prev - v));
      prev = v;
      ++k;
    }
    return std::numeric_limits<double>::quiet_NaN();
  }

 private:
  static float bilerp(double fx, double fy, float v00, float v01, float v10, float v11) {
    return static_cast<float>((1 - fy) * ((1 - fx) * v00 + fx * v01) + fy * ((1 - fx) * v10 + fx * v11));
  }
  static int reflect(int i, int n) {
    if (n == 1) return 0;
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
    return i;
  }
  float at(int x, int y) { return tile(x / kTile, y / kTile)[(y % kTile) * kTile + x % kTile]; }
  const float* tile(int tx, int ty) {
    int& k = index_[static_cast<size_t>(ty) * tiles_x_ + tx];
    if (k < 0) {
      k = used_++;
      if (pool_->size() < static_cast<size_t>(used_) * kTilePx) pool_->resize(static_cast<size_t>(used_ + 16) * kTilePx);
      compute(tx, ty, pool_->data() + static_cast<size_t>(k) * kTilePx);
    }
    return pool_->data() + static_cast<size_t>(k) * kTilePx;
  }
  // The tile's pixels: row pass then column pass, taps in order (the accumulators of 8
  // outputs stay in registers; per pixel the same operations in the same order as ever).
  void compute(int tx, int ty, float* out) {
    constexpr int W = kTile + 2 * kHalf;
    alignas(16) float in[W][W], rows[W][kTile];
    const int x0 = tx * kTile - kHalf, y0 = ty * kTile - kHalf;
    std::uint8_t raw[W][W];
    if (x0 >= 0 && x0 + W <= src_.cols) {  // no column reflected
      for (int i = 0; i < W; ++i) std::memcpy(raw[i], src_.ptr<std::uint8_t>(reflect(y0 + i, src_.rows)) + x0, W);
    } else {
      int xs[W];
      for (int j = 0; j < W; ++j) xs[j] = reflect(x0 + j, src_.cols);
      for (int i = 0; i < W; ++i) {
        const std::uint8_t* s = src_.ptr<std::uint8_t>(reflect(y0 + i, src_.rows));
        for (int j = 0; j < W; ++j) raw[i][j] = s[xs[j]];
      }
    }
    const float a = invert_ ? -1.0f : 1.0f, b = invert_ ? 255.0f : 0.0f;
    for (int i = 0; i < W; ++i)
      for (int j = 0; j < W; ++j) in[i][j] = a * static_cast<float>(raw[i][j]) + b;  // exact: integers
#if defined(__SSE2__)
    // out = k0 * v0; out = out + k * v for the other taps: _mm_mul_ps / _mm_add_ps are the
    // scalar float operations, four lanes at a time.
    constexpr int B = 8;
    for (int i = 0; i < W; ++i)
      for (int x = 0; x < kTile; x += B) {
        __m128 lo = _mm_mul_ps(_mm_set1_ps(kernel_[0]), _mm_loadu_ps(&in[i][x]));
        __m128 hi = _mm_mul_ps(_mm_set1_ps(kernel_[0]), _mm_loadu_ps(&in[i][x + 4]));
        for (int k = 1; k < kTaps; ++k) {
          const __m128 kk = _mm_set1_ps(kernel_[k]);
          lo = _mm_add_ps(lo, _mm_mul_ps(kk, _mm_loadu_ps(&in[i][x + k])));
          hi = _mm_add_ps(hi, _mm_mul_ps(kk, _mm_loadu_ps(&in[i][x + k + 4])));
        }
        _mm_store_ps(&rows[i][x], lo);
        _mm_store_ps(&rows[i][x + 4], hi);
      }
    for (int y = 0; y < kTile; ++y)
      for (int x = 0; x < kTile; x += B) {
        __m128 lo = _mm_mul_ps(_mm_set1_ps(kernel_[0]), _mm_load_ps(&rows[y][x]));
        __m128 hi = _mm_mul_ps(_mm_set1_ps(kernel_[0]), _mm_load_ps(&rows[y][x + 4]));
        for (int k = 1; k < kTaps; ++k) {
          const __m128 kk = _mm_set1_ps(kernel_[k]);
          lo = _mm_add_ps(lo, _mm_mul_ps(kk, _mm_load_ps(&rows[y + k][x])));
          hi = _mm_add_ps(hi, _mm_mul_ps(kk, _mm_load_ps(&rows[y + k][x + 4])));
        }
        _mm_storeu_ps(out + y * kTile + x, lo);
        _mm_storeu_ps(out + y * kTile + x + 4, hi);
      }
#else
    for (int i = 0; i < W; ++i)
      for (int x = 0; x < kTile; ++x) {
        float acc = kernel_[0] * in[i][x];
        for (int k = 1; k < kTaps; ++k) acc += kernel_[k] * in[i][x + k];
        rows[i][x] = acc;
      }
    for (int y = 0; y < kTile; ++y)
      for (int x = 0; x < kTile; ++x) {
        float acc = kernel_[0] * rows[y][x];
        for (int k = 1; k < kTaps; ++k) acc += kernel_[k] * rows[y + k][x];
        out[y * kTile + x] = acc;
      }
#endif
  }

  cv::Mat src_;
  bool invert_;
  std::vector<float>* pool_;
  float kernel_[kTaps];
  int tiles_x_ = 0, tiles_y_ = 0, used_ = 0;
  std::vector<int> index_;
};

double median(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Moving average of a polyline (window +-half), ends kept.
std::vector<cv::Point2d> smooth(const std::vector<cv::Point2d>& p, int half) {
  const int n = static_cast<int>(p.size());
  std::vector<cv::Point2d> out(p.size());
  for (int i = 0; i < n; ++i) {
    const int h = std::min({half, i, n - 1 - i});
    cv::Point2d s(0, 0);
    for (int k = -h; k <= h; ++k) s += p[i + k];
    out[i] = s * (1.0 / (2 * h + 1));
  }
  return out;
}

// Drops `amount` px of arc length from the front of p (keeps >= 2 points).
void trim_front(std::vector<cv::Point2d>* p, double amount) {
  double acc = 0.0;
  size_t k = 0;
  while (k + 2 < p->size()) {
    const double d = cv::norm((*p)[k + 1] - (*p)[k]);
    if (acc + d > amount) break;
    acc += d;
    ++k;
  }
  p->erase(p->begin(), p->begin() + static_cast<long>(k));
}

struct Graph {
  std::vector<cv::Point> px;  // skeleton pixels (local coordinates)
  cv::Mat index;              // CV_32S, -1 = not skeleton
};

// Dijkstra over the 8-connected skeleton from `sources`; returns distances (+parents).
std::vector<double> geodesic(const Graph& g, const std::vector<int>& sources, std::vector<int>* parent) {
  const int n = static_cast<int>(g.px.size());
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  if (parent) parent->assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (int s : sources) {
    dist[s] = 0.0;
    q.push({0.0, s});
  }
  static const int dx[8] = {1, -1, 0, 0, 1, 1, -1, -1}, dy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  static const double w[8] = {1, 1, 1, 1, M_SQRT2, M_SQRT2, M_SQRT2, M_SQRT2};
  while (!q.empty()) {
    const auto [d, u] = q.top();
    q.pop();
    if (d > dist[u]) continue;
    const cv::Point p = g.px[u];
    for (int k = 0; k < 8; ++k) {
      const int x = p.x + dx[k], y = p.y + dy[k];
      if (x < 0 || y < 0 || x >= g.index.cols || y >= g.index.rows) continue;
      const int v = g.index.at<int>(y, x);
      if (v < 0) continue;
      const double nd = d + w[k];
      if (nd < dist[v]) {
        dist[v] = nd;
        if (parent) (*parent)[v] = u;
        q.push({nd, v});
      }
    }
  }
  return dist;
}


}  // namespace

std::vector<double> profile_edges(const cv::Mat& src, bool invert, const std::vector<ProfileLine>& lines, double reach,
                                  float level, bool fast) {
  std::vector<float> pool;
  LazyBlur blur(src, invert, &pool);
  std::vector<double> out;
  out.reserve(lines.size());
  for (const auto& l : lines) {
    const float c0 = blur.sample(l.p.x, l.p.y);
    out.push_back(fast ? blur.march(l.p, l.nrm, l.sgn, reach, c0, level)
                       : blur.march_scalar(l.p, l.nrm, l.sgn, reach, c0, level));
  }
  return out;
}

void ConnectedRuns::begin() {
  runs.clear();
  comp.clear();
  stats.clear();
  parent_.clear();
  row_y_ = -1;
  row_begin_ = prev_begin_ = prev_end_ = p_ = 0;
}

void ConnectedRuns::add_run(int y, int x0, int x1) {
  if (y != row_y_) {  // a new row: the previous row's runs are the last row's if adjacent
    if (y == row_y_ + 1) {
      prev_begin_ = row_begin_;
      prev_end_ = static_cast<int>(runs.size());
    } else {
      prev_begin_ = prev_end_ = static_cast<int>(runs.size());
    }
    row_begin_ = static_cast<int>(runs.size());
    p_ = prev_begin_;
    row_y_ = y;
  }
  auto find = [&](int i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  };
  const int idx = static_cast<int>(runs.size());
  runs.push_back({y, x0, x1});
  parent_.push_back(idx);
  // Runs of the previous row touching [x0 - 1, x1] (8-connectivity).
  while (p_ < prev_end_ && runs[p_].x1 < x0) ++p_;
  for (int q = p_; q < prev_end_ && runs[q].x0 <= x1; ++q) {
    const int ra = find(idx), rb = find(q);
    if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
  }
}

void ConnectedRuns::finish() {
  auto find = [&](int i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  };
  comp.resize(runs.size());
  for (size_t i = 0; i < runs.size(); ++i) comp[i] = find(static_cast<int>(i));
  std::vector<int> index(runs.size(), -1);  // root run -> component, in raster order
  for (size_t i = 0; i < runs.size(); ++i) {
    const int r = comp[i];
    if (index[r] < 0) {
      index[r] = static_cast<int>(stats.size());
      stats.push_back({0, runs[i].x0, runs[i].y, runs[i].x1, runs[i].y + 1});
    }
    comp[i] = index[r];
    Stats& st = stats[index[r]];
    st.area += runs[i].x1 - runs[i].x0;
    st.left = std::min(st.left, runs[i].x0);
    st.right = std::max(st.right, runs[i].x1);
    st.bottom = runs[i].y + 1;  // rows come in order
  }
}

void ConnectedRuns::label(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  begin();
  for (int y = 0; y < mask.rows; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    int x = 0;
    while (x < mask.cols) {
      if (x + 8 <= mask.cols) {  // skip background 8 px at a time
        std::uint64_t w;
        std::memcpy(&w, m + x, 8);
        if (w == 0) {
          x += 8;
          continue;
        }
      }
      if (!m[x]) {
        ++x;
        continue;
      }
      const int x0 = x;
      while (x < mask.cols && m[x]) ++x;
      add_run(y, x0, x);
    }
  }
  finish();
}

void ConnectedRuns::label(const BitImage& bits) {
  begin();
  const int W = bits.cols, nw = bits.words;
  for (int y = 0; y < bits.rows; ++y) {
    const std::uint64_t* r = bits.row(y);
    int x = 0;
    while (x < W) {
      // Next set bit at or after x.
      int q = x >> 6;
      std::uint64_t w = r[q] & (~0ull << (x & 63));
      while (!w && ++q < nw) w = r[q];
      if (!w) break;
      const int x0 = (q << 6) + __builtin_ctzll(w);
      if (x0 >= W) break;
      // Next clear bit after x0.
      q = x0 >> 6;
      w = ~r[q] & (~0ull << (x0 & 63));
      while (!w && ++q < nw) w = ~r[q];
      const int x1 = w ? std::min(W, (q << 6) + __builtin_ctzll(w)) : W;
      add_run(y, x0, x1);
      x = x1;
    }
  }
  finish();
}

void BitImage::reset(int cols_, int rows_, int pad_rows_) {
  cols = cols_;
  rows = rows_;
  pad_rows = pad_rows_;
  words = (cols + 63) / 64;
  stride = words + 2;
  data.resize(static_cast<size_t>(stride) * (rows + 2 * pad_rows));
}

void BitImage::unpack(cv::Mat* out) const {
  out->create(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y) {
    const std::uint64_t* r = row(y);
    std::uint8_t* o = out->ptr<std::uint8_t>(y);
    for (int x = 0; x < cols; ++x) o[x] = (r[x >> 6] >> (x & 63) & 1) ? 255 : 0;
  }
}

namespace {

// A structuring element as horizontal spans: out(y, x) = op over its (dy, dx) of
// in(y + dy, x + dx), OpenCV's convention for erosion and dilation (anchor at the centre).
struct Spans {
  std::vector<std::array<int, 2>> h;  // distinct [dx0, dx1] (inclusive)
  std::vector<std::array<int, 2>> v;  // per kernel row with pixels: dy, index into h
  int reach_y = 0;
};

Spans ellipse_spans(int k) {
  const cv::Mat e = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k));
  const int ax = e.cols / 2, ay = e.rows / 2;  // cv::normalizeAnchor of (-1, -1)
  Spans sp;
  for (int i = 0; i < e.rows; ++i) {
    const std::uint8_t* r = e.ptr<std::uint8_t>(i);
    for (int j = 0; j < e.cols; ++j) {
      if (!r[j]) continue;
      int j1 = j;
      while (j1 + 1 < e.cols && r[j1 + 1]) ++j1;
      const std::array<int, 2> span{j - ax, j1 - ax};
      const auto it = std::find(sp.h.begin(), sp.h.end(), span);
      const int hi = static_cast<int>(it - sp.h.begin());
      if (it == sp.h.end()) sp.h.push_back(span);
      sp.v.push_back({i - ay, hi});
      sp.reach_y = std::max(sp.reach_y, std::abs(i - ay));
      j = j1;
    }
  }
  return sp;
}

// Pixels x + dx of the 64 pixels of word w (wl, wr: its neighbours), |dx| < 64.
inline std::uint64_t shifted(std::uint64_t wl, std::uint64_t w, std::uint64_t wr, int dx) {
  if (dx == 0) return w;
  if (dx > 0) return (w >> dx) | (wr << (64 - dx));
  return (w << -dx) | (wl >> (64 + dx));
}

// Margin rows, margin words and the bits of x >= cols of every data row := v (a border).
void set_border(BitImage* b, bool v) {
  const std::uint64_t fill = v ? ~0ull : 0ull;
  for (int y = -b->pad_rows; y < b->rows + b->pad_rows; ++y) {
    std::uint64_t* r = b->row(y);
    if (y < 0 || y >= b->rows) {
      std::fill(r - 1, r + b->words + 1, fill);
      continue;
    }
    r[-1] = r[b->words] = fill;
    if (const int t = b->cols & 63) {
      const std::uint64_t keep = (1ull << t) - 1;
      r[b->words - 1] = v ? (r[b->words - 1] | ~keep) : (r[b->words - 1] & keep);
    }
  }
}

// One erosion (AND) or dilation (OR) of `in` (its borders set) into the data rows of *out:
// per input row the OR / AND over each distinct horizontal span, then per output row the
// combination of the kernel rows' spans. Words whose neighbourhood is uniform are skipped, and
// an output row is combined only over the words where its kernel rows can give a 1.
//
// in_rows[y] = [lo, up): the data words of input row y that may be non-zero (outside them its
// data bits are 0); *out_rows gets the same for the output. A word whose data bits and whose
// neighbours' are 0 gives 0 in both operations (every span of an ellipse holds its centre
// column), so a data row is swept only over [lo - 1, up + 1); margin rows are swept whole.
void morph_op(const BitImage& in, const std::vector<std::array<int, 2>>& in_rows, const Spans& k, bool erode,
              BitImage* out, std::vector<std::array<int, 2>>* out_rows, std::vector<std::uint64_t>* hbuf,
              std::vector<std::array<int, 2>>* ranges) {
  const int nw = in.words, rows = in.rows, ry = k.reach_y, hr = rows + 2 * ry;
  const int nh = static_cast<int>(k.h.size());
  hbuf->resize(static_cast<size_t>(nh) * hr * nw);
  ranges->resize(static_cast<size_t>(nh) * hr);  // per span row: its non-zero words [lo, hi)
  constexpr int kMaxSpans = 32;  // distinct spans of an ellipse <= 51 px: <= 26
  CV_Assert(nh <= kMaxSpans);
  for (int y = -ry; y < rows + ry; ++y) {  // all spans of a row in one sweep of its words
    const std::uint64_t* r = in.row(y);
    std::uint64_t* h[kMaxSpans];
    int lo[kMaxSpans], up[kMaxSpans];
    for (int hi = 0; hi < nh; ++hi) {
      h[hi] = &(*hbuf)[(static_cast<size_t>(hi) * hr + (y + ry)) * nw];
      lo[hi] = nw;
      up[hi] = 0;
    }
    int q0 = 0, q1 = nw;
    if (y >= 0 && y < rows) {
      const auto& rg = in_rows[y];
      q0 = rg[0] < rg[1] ? std::max(0, rg[0] - 1) : 0;
      q1 = rg[0] < rg[1] ? std::min(nw, rg[1] + 1) : 0;
      for (int hi = 0; hi < nh; ++hi) {
        std::fill(h[hi], h[hi] + q0, 0ull);
        std::fill(h[hi] + q1, h[hi] + nw, 0ull);
      }
    }
    for (int q = q0; q < q1; ++q) {
      const std::uint64_t wl = r[q - 1], w = r[q], wr = r[q + 1];
      if ((wl | w | wr) == 0) {
        for (int hi = 0; hi < nh; ++hi) h[hi][q] = 0;
        continue;
      }
      const bool ones = (wl & w & wr) == ~0ull;
      for (int hi = 0; hi < nh; ++hi) {
        std::uint64_t acc = ~0ull;
        if (!ones) {
          const int dx0 = k.h[hi][0], dx1 = k.h[hi][1];
          acc = shifted(wl, w, wr, dx0);
          for (int dx = dx0 + 1; dx <= dx1; ++dx) {
            const std::uint64_t s = shifted(wl, w, wr, dx);
            acc = erode ? (acc & s) : (acc | s);
          }
        }
        h[hi][q] = acc;
        if (acc) {
          lo[hi] = std::min(lo[hi], q);
          up[hi] = q + 1;
        }
      }
    }
    for (int hi = 0; hi < nh; ++hi)
      (*ranges)[static_cast<size_t>(hi) * hr + (y + ry)] = {lo[hi], std::max(lo[hi], up[hi])};
  }
  // Per output row: outside the union (dilation) / intersection (erosion) of its kernel rows'
  // non-zero words the result is 0.
  out_rows->resize(rows);
  for (int y = 0; y < rows; ++y) {
    std::uint64_t* o = out->row(y);
    int lo = erode ? 0 : nw, up = erode ? nw : 0;
    for (const auto& v : k.v) {
      const auto& rg = (*ranges)[static_cast<size_t>(v[1]) * hr + (y + v[0] + ry)];
      if (rg[0] >= rg[1]) {
        if (erode) lo = up = 0;
        continue;
      }
      lo = erode ? std::max(lo, rg[0]) : std::min(lo, rg[0]);
      up = erode ? std::min(up, rg[1]) : std::max(up, rg[1]);
    }
    std::fill(o, o + nw, 0ull);
    (*out_rows)[y] = {lo, std::max(lo, up)};
    if (lo >= up) continue;
    const std::uint64_t* h0 = &(*hbuf)[(static_cast<size_t>(k.v[0][1]) * hr + (y + k.v[0][0] + ry)) * nw];
    std::copy(h0 + lo, h0 + up, o + lo);
    for (size_t i = 1; i < k.v.size(); ++i) {
      const std::uint64_t* h = &(*hbuf)[(static_cast<size_t>(k.v[i][1]) * hr + (y + k.v[i][0] + ry)) * nw];
      if (erode)
        for (int q = lo; q < up; ++q) o[q] &= h[q];
      else
        for (int q = lo; q < up; ++q) o[q] |= h[q];
    }
  }
}

// Set bits of a word (SWAR: the build targets plain x86-64, where the builtin is a library
// call); background words are skipped by the callers.
inline int popcount64(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0F0F0F0F0F0F0F0Full;
  return static_cast<int>((v * 0x0101010101010101ull) >> 56);
}

// 64 bytes -> 64 bits (bit k = byte k != 0).
inline std::uint64_t pack64(const std::uint8_t* p) {
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  std::uint64_t v = 0;
  for (int i = 0; i < 4; ++i) {
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * i));
    const std::uint64_t z = static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(b, zero)));
    v |= (~z & 0xFFFFull) << (16 * i);
  }
  return v;
#else
  std::uint64_t v = 0;
  for (int g = 0; g < 8; ++g) {
    std::uint64_t raw;
    std::memcpy(&raw, p + 8 * g, 8);
    const std::uint64_t hi = (((raw & 0x7F7F7F7F7F7F7F7Full) + 0x7F7F7F7F7F7F7F7Full) | raw) & 0x8080808080808080ull;
    v |= (((hi >> 7) * 0x0102040810204080ull) >> 56) << (8 * g);
  }
  return v;
#endif
}

}  // namespace

namespace {

// open_close_binary's work for a W x H region at `ofs` of a parent of size `whole` (the
// parent's pixels around the region are the first operation's input there; outside the parent
// its border value): fast(py, px) = the 64 parent pixels px.. of row py (all inside the
// parent), pixel(py, px) = one parent pixel.
template <class Fast, class Pixel>
void open_close_impl(int W, int H, cv::Size whole, cv::Point ofs, int open_px, int close_px, const Fast& fast,
                     const Pixel& pixel, BitImage* out, int* raw_count) {
  CV_Assert(open_px >= 0 && open_px <= 51 && close_px >= 0 && close_px <= 51);
  struct Op {
    Spans k;
    bool erode;
  };
  std::vector<Op> ops;
  if (open_px > 0) {
    const Spans k = ellipse_spans(open_px);
    ops.push_back({k, true});
    ops.push_back({k, false});
  }
  if (close_px > 0) {
    const Spans k = ellipse_spans(close_px);
    ops.push_back({k, false});
    ops.push_back({k, true});
  }
  int pad = 1;
  for (const Op& op : ops) pad = std::max(pad, op.k.reach_y);
  const bool outside = !ops.empty() && ops[0].erode;
  static thread_local BitImage a, b;
  static thread_local std::vector<std::uint64_t> hbuf;
  static thread_local std::vector<std::array<int, 2>> ranges, rows_a, rows_b;
  BitImage* src = ops.empty() ? out : &a;
  src->reset(W, H, pad);
  rows_a.assign(H, {0, 0});  // the input's possibly non-zero data words per row
  int count = 0;
  for (int y = -pad; y < H + pad; ++y) {
    std::uint64_t* r = src->row(y);
    const int py = ofs.y + y;
    if (py < 0 || py >= whole.height) {
      std::fill(r - 1, r + src->words + 1, outside ? ~0ull : 0ull);
      continue;
    }
    // Words [q_fast0, q_fast1) lie inside the parent's row.
    const int q_fast0 = std::max(-1, (-ofs.x + 63) >> 6), q_fast1 = std::min(src->words + 1, (whole.width - ofs.x) >> 6);
    for (int q = -1; q <= src->words; ++q) {
      const int x0 = 64 * q;
      std::uint64_t v = 0;
      if (q >= q_fast0 && q < q_fast1) {
        v = fast(py, ofs.x + x0);
      } else {
        for (int k = 0; k < 64; ++k) {
          const int px = ofs.x + x0 + k;
          const bool on = (px < 0 || px >= whole.width) ? outside : pixel(py, px);
          v |= static_cast<std::uint64_t>(on) << k;
        }
      }
      r[q] = v;
      if (y >= 0 && y < H && q >= 0 && q < src->words) {
        const int valid = std::min(64, W - x0);
        if (v) {
          count += popcount64(valid == 64 ? v : v & ((1ull << valid) - 1));
          auto& rg = rows_a[y];
          if (rg[0] >= rg[1]) rg[0] = q;
          rg[1] = q + 1;
        }
      }
    }
  }
  if (raw_count) *raw_count = count;
  BitImage* in = src;
  for (size_t i = 0; i < ops.size(); ++i) {
    if (i > 0) set_border(in, ops[i].erode);  // the previous result, with the border outside it
    BitImage* dst = i + 1 == ops.size() ? out : (in == &a ? &b : &a);
    dst->reset(W, H, pad);
    std::vector<std::array<int, 2>>& in_rows = i % 2 ? rows_b : rows_a;
    morph_op(*in, in_rows, ops[i].k, ops[i].erode, dst, i % 2 ? &rows_a : &rows_b, &hbuf, &ranges);
    in = dst;
  }
}

}  // namespace

void open_close_binary(const cv::Mat& mask_roi, int open_px, int close_px, BitImage* out, int* raw_count) {
  CV_Assert(mask_roi.type() == CV_8UC1);
  const int W = mask_roi.cols, H = mask_roi.rows;
  cv::Size whole(W, H);
  cv::Point ofs(0, 0);
  if (open_px > 0) mask_roi.locateROI(whole, ofs);  // without an opening: the closing of a copy
  // Row py of the parent (pointer arithmetic from the ROI's first pixel: the parent's rows
  // share its step).
  const auto parent_row = [&](int py) {
    return mask_roi.data + static_cast<std::ptrdiff_t>(py - ofs.y) * static_cast<std::ptrdiff_t>(mask_roi.step[0]) -
           ofs.x;
  };
  open_close_impl(
      W, H, whole, ofs, open_px, close_px, [&](int py, int px) { return pack64(parent_row(py) + px); },
      [&](int py, int px) { return parent_row(py)[px] != 0; }, out, raw_count);
}

void open_close_binary(const BitImage& mask, const cv::Rect& area, int open_px, int close_px, BitImage* out,
                       int* raw_count) {
  CV_Assert(area.x >= 0 && area.y >= 0 && area.x + area.width <= mask.cols && area.y + area.height <= mask.rows);
  const cv::Size whole = open_px > 0 ? cv::Size(mask.cols, mask.rows) : area.size();
  const cv::Point ofs = open_px > 0 ? area.tl() : cv::Point(0, 0);
  const cv::Point base = area.tl() - ofs;  // parent coordinates -> mask coordinates
  open_close_impl(
      area.width, area.height, whole, ofs, open_px, close_px,
      [&](int py, int px) {
        const std::uint64_t* r = mask.row(py + base.y);
        const int pos = px + base.x, i = pos >> 6, sh = pos & 63;
        return sh ? (r[i] >> sh) | (r[i + 1] << (64 - sh)) : r[i];
      },
      [&](int py, int px) {
        const int pos = px + base.x;
        return (mask.row(py + base.y)[pos >> 6] >> (pos & 63) & 1) != 0;
      },
      out, raw_count);
}

int pack_below(const cv::Mat& gray, int threshold, BitImage* out) {
  CV_Assert(gray.type() == CV_8UC1 && threshold >= 1 && threshold <= 256);
  out->reset(gray.cols, gray.rows, 0);
  int count = 0;
  const int full = gray.cols / 64;
#if defined(__SSE2__)
  const __m128i t = _mm_set1_epi8(static_cast<char>(threshold - 1));
#endif
  for (int y = 0; y < gray.rows; ++y) {
    const std::uint8_t* g = gray.ptr<std::uint8_t>(y);
    std::uint64_t* r = out->row(y);
    for (int q = 0; q < full; ++q) {
      std::uint64_t v = 0;
#if defined(__SSE2__)
      for (int i = 0; i < 4; ++i) {  // g <= threshold - 1  <=>  min(g, threshold - 1) == g
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(g + 64 * q + 16 * i));
        v |= static_cast<std::uint64_t>(static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_min_epu8(b, t), b))))
             << (16 * i);
      }
#else
      for (int k = 0; k < 64; ++k) v |= static_cast<std::uint64_t>(g[64 * q + k] < threshold) << k;
#endif
      r[q] = v;
      if (v) count += popcount64(v);
    }
    if (full < out->words) {  // the tail: bits of x >= cols stay 0
      std::uint64_t v = 0;
      for (int x = 64 * full; x < gray.cols; ++x) v |= static_cast<std::uint64_t>(g[x] < threshold) << (x - 64 * full);
      r[full] = v;
      count += popcount64(v);
    }
  }
  return count;
}

void ConnectedRuns::paint(int c, const cv::Rect& rect, cv::Mat* out) const {
  out->create(rect.size(), CV_8UC1);
  out->setTo(0);
  for (size_t i = 0; i < runs.size(); ++i) {
    if (comp[i] != c) continue;
    const Run& r = runs[i];
    if (r.y < rect.y || r.y >= rect.y + rect.height) continue;
    const int a = std::max(r.x0, rect.x), b = std::min(r.x1, rect.x + rect.width);
    if (a < b) std::memset(out->ptr<std::uint8_t>(r.y - rect.y) + (a - rect.x), 255, b - a);
  }
}

void ConnectedRuns::runs_of(int c, const cv::Point& origin, std::vector<Run>* out) const {
  out->clear();
  for (size_t i = 0; i < runs.size(); ++i)
    if (comp[i] == c) out->push_back({runs[i].y - origin.y, runs[i].x0 - origin.x, runs[i].x1 - origin.x});
}

namespace {

// One axis of OpenCV's general area resampling: destination index, source index and weight of
// every overlap of a destination cell with a source pixel, ordered by destination then source
// (the same bounds in double, epsilons and float weights as OpenCV's table).
struct AreaTap {
  int d, s;
  float alpha;
};
void area_taps(int ssize, int dsize, double scale, std::vector<AreaTap>* tab) {
  tab->clear();
  for (int d = 0; d < dsize; ++d) {
    const double f1 = d * scale, f2 = f1 + scale;
    const double cell = std::min(scale, ssize - f1);
    int s2 = static_cast<int>(std::floor(f2));
    s2 = std::min(s2, ssize - 1);
    const int s1 = std::min(static_cast<int>(std::ceil(f1)), s2);
    if (s1 - f1 > 1e-3) tab->push_back({d, s1 - 1, static_cast<float>((s1 - f1) / cell)});
    for (int s = s1; s < s2; ++s) tab->push_back({d, s, static_cast<float>(1.0 / cell)});
    if (f2 - s2 > 1e-3) tab->push_back({d, s2, static_cast<float>(std::min(std::min(f2 - s2, 1.0), cell) / cell)});
  }
}

}  // namespace

void area_reduce_binary(const std::vector<ConnectedRuns::Run>& runs, cv::Size src, cv::Size dst, cv::Mat* out) {
  CV_Assert(src.width > 0 && src.height > 0 && dst.width > 0 && dst.height > 0 && dst.width <= src.width &&
            dst.height <= src.height);
  out->create(dst, CV_8UC1);
  out->setTo(0);
  // cv::resize's scale: recomputed from the sizes, 1 / (dst / src).
  const double scale_x = 1.0 / (static_cast<double>(dst.width) / src.width);
  const double scale_y = 1.0 / (static_cast<double>(dst.height) / src.height);
  const int iscale_x = cv::saturate_cast<int>(scale_x), iscale_y = cv::saturate_cast<int>(scale_y);
  const bool fast = std::abs(scale_x - iscale_x) < DBL_EPSILON && std::abs(scale_y - iscale_y) < DBL_EPSILON;
  if (fast) {
    // Integer ratio: destination = round(block sum * (1 / area)); the blocks tile the source.
    const int area = iscale_x * iscale_y;
    const float inv_area = 1.f / static_cast<float>(area);
    std::vector<int> count(static_cast<size_t>(dst.width) * dst.height, 0);
    for (const auto& r : runs)
      for (int x = r.x0; x < r.x1; ++x) ++count[static_cast<size_t>(r.y / iscale_y) * dst.width + x / iscale_x];
    for (int dy = 0; dy < dst.height; ++dy) {
      std::uint8_t* o = out->ptr<std::uint8_t>(dy);
      const int* c = &count[static_cast<size_t>(dy) * dst.width];
      for (int dx = 0; dx < dst.width; ++dx)
        if (c[dx] && cvRound(static_cast<float>(255 * c[dx]) * inv_area) > 127) o[dx] = 255;
    }
    return;
  }
  // General ratio: per destination row, sum += beta * buf over its source rows (table order),
  // buf = sum of S * alpha over the source row's taps (table order); zero pixels add +0.
  std::vector<AreaTap> xtab, ytab;
  area_taps(src.width, dst.width, scale_x, &xtab);
  area_taps(src.height, dst.height, scale_y, &ytab);
  std::vector<int> xfirst(src.width, -1);  // first tap of each source column (taps are sorted by s)
  for (int k = static_cast<int>(xtab.size()) - 1; k >= 0; --k) xfirst[xtab[k].s] = k;
  std::vector<int> row_begin(src.height + 1, 0);  // runs of row y: [row_begin[y], row_begin[y + 1])
  for (const auto& r : runs) ++row_begin[r.y + 1];
  for (int y = 0; y < src.height; ++y) row_begin[y + 1] += row_begin[y];
  std::vector<float> buf(dst.width, 0.f), sum(dst.width, 0.f);
  std::vector<std::uint8_t> in_row(dst.width, 0), in_dst(dst.width, 0);
  std::vector<int> row_dx, dst_dx;
  auto flush = [&](int dy) {
    std::uint8_t* o = out->ptr<std::uint8_t>(dy);
    for (const int dx : dst_dx) {
      if (cvRound(sum[dx]) > 127) o[dx] = 255;
      sum[dx] = 0.f;
      in_dst[dx] = 0;
    }
    dst_dx.clear();
  };
  int dy_prev = ytab.empty() ? 0 : ytab[0].d;
  for (const AreaTap& yt : ytab) {
    if (yt.d != dy_prev) {
      flush(dy_prev);
      dy_prev = yt.d;
    }
    const int b = row_begin[yt.s], e = row_begin[yt.s + 1];
    if (b == e) continue;
    for (int i = b; i < e; ++i) {
      const int x0 = runs[i].x0, x1 = runs[i].x1;
      for (int k = xfirst[x0]; k < static_cast<int>(xtab.size()) && xtab[k].s < x1; ++k) {
        const int dx = xtab[k].d;
        buf[dx] += 255.f * xtab[k].alpha;
        if (!in_row[dx]) {
          in_row[dx] = 1;
          row_dx.push_back(dx);
        }
      }
    }
    const float beta = yt.alpha;
    for (const int dx : row_dx) {
      sum[dx] += beta * buf[dx];
      buf[dx] = 0.f;
      in_row[dx] = 0;
      if (!in_dst[dx]) {
        in_dst[dx] = 1;
        dst_dx.push_back(dx);
      }
    }
    row_dx.clear();
  }
  flush(dy_prev);
}

void thin_zhang_suen(const cv::Mat& binary, cv::Mat* skeleton) {
  CV_Assert(binary.type() == CV_8UC1);
  cv::Mat img;
  cv::threshold(binary, img, 127, 1, cv::THRESH_BINARY);  // = ximgproc's `processed /= 255`
  const int cols = img.cols;
  std::uint8_t* p = img.ptr<std::uint8_t>(0);  // continuous (freshly allocated)
  std::vector<int> fg, del;
  for (int i = 1; i < img.rows - 1; ++i)
    for (int j = 1; j < cols - 1; ++j)
      if (p[i * cols + j]) fg.push_back(i * cols + j);  // border pixels are never removed
  bool changed = true;
  while (changed) {
    changed = false;
    for (int iter = 0; iter < 2; ++iter) {
      del.clear();
      for (const int k : fg) {
        const int p2 = p[k - cols], p3 = p[k - cols + 1], p4 = p[k + 1], p5 = p[k + cols + 1], p6 = p[k + cols],
                  p7 = p[k + cols - 1], p8 = p[k - 1], p9 = p[k - cols - 1];
        const int A = (p2 == 0 && p3 == 1) + (p3 == 0 && p4 == 1) + (p4 == 0 && p5 == 1) + (p5 == 0 && p6 == 1) +
                      (p6 == 0 && p7 == 1) + (p7 == 0 && p8 == 1) + (p8 == 0 && p9 == 1) + (p9 == 0 && p2 == 1);
        const int B = p2 + p3 + p4 + p5 + p6 + p7 + p8 + p9;
        const int m1 = iter == 0 ? (p2 * p4 * p6) : (p2 * p4 * p8);
        const int m2 = iter == 0 ? (p4 * p6 * p8) : (p2 * p6 * p8);
        if (A == 1 && B >= 2 && B <= 6 && m1 == 0 && m2 == 0) del.push_back(k);
      }
      if (del.empty()) continue;
      changed = true;
      for (const int k : del) p[k] = 0;  // all decided on the sub-iteration's input, then applied
      fg.erase(std::remove_if(fg.begin(), fg.end(), [&](int k) { return p[k] == 0; }), fg.end());
    }
  }
  img *= 255;
  *skeleton = img;
}

namespace {

// Work rectangle margin around the candidate (profiles), px, and the distance a cable-sized
// region must keep from a tracked rectangle's inner edges (work margin + opening/closing reach).
constexpr int kWorkMargin = 40;
constexpr int kGuardCushion = kWorkMargin + 8;

}  // namespace

const char* to_string(ContourSearch s) {
  switch (s) {
    case ContourSearch::kFull: return "full";
    case ContourSearch::kTrackedRoi: return "tracked roi";
    case ContourSearch::kFallback: return "fallback";
  }
  return "?";
}

const char* to_string(ContourStatus s) {
  switch (s) {
    case ContourStatus::kOk: return "ok";
    case ContourStatus::kNotFound: return "not found";
    case ContourStatus::kAmbiguous: return "ambiguous";
    case ContourStatus::kRejected: return "rejected";
  }
  return "?";
}

bool ContourOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (mode != "gray" && mode != "hsv") return fail(fmt::format("mode '{}' must be gray or hsv", mode));
  if (gray_threshold < 0 || gray_threshold > 255)
    return fail(fmt::format("gray_threshold {} must be in [0, 255]", gray_threshold));
  for (int i = 0; i < 3; ++i) {
    const int hi = i == 0 ? 179 : 255;
    if (hsv_low[i] < 0 || hsv_high[i] > hi || hsv_low[i] > hsv_high[i])
      return fail(fmt::format("hsv range component {}: [{}, {}] must be within [0, {}] and ordered", i, hsv_low[i],
                              hsv_high[i], hi));
  }
  if (open_kernel_px < 0 || open_kernel_px > 51 || close_kernel_px < 0 || close_kernel_px > 51)
    return fail(fmt::format("morphology kernels ({}, {}) px must be in [0, 51]", open_kernel_px, close_kernel_px));
  if (min_area_px < 1) return fail(fmt::format("min_area_px {} must be >= 1", min_area_px));
  if (!(max_area_fraction > 0.0 && max_area_fraction <= 1.0))
    return fail(fmt::format("max_area_fraction {} must be in (0, 1]", max_area_fraction));
  if (!(second_candidate_ratio > 0.0 && second_candidate_ratio <= 1.0))
    return fail(fmt::format("second_candidate_ratio {} must be in (0, 1]", second_candidate_ratio));
  if (branch_tolerance_px < 0.0) return fail(fmt::format("branch_tolerance_px {} must be >= 0", branch_tolerance_px));
  if (K < 2 || K > 100000) return fail(fmt::format("K {} must be in [2, 100000]", K));
  if (!(min_length_px >= 0.0)) return fail(fmt::format("min_length_px {} must be >= 0", min_length_px));
  if (first_end != "left" && first_end != "right" && first_end != "top" && first_end != "bottom")
    return fail(fmt::format("first_end '{}' must be left, right, top or bottom", first_end));
  if (max_jump_px < 0.0 || max_length_change < 0.0)
    return fail(fmt::format("max_jump_px {} and max_length_change {} must be >= 0", max_jump_px, max_length_change));
  if (reset_after_rejections < 1)
    return fail(fmt::format("reset_after_rejections {} must be >= 1", reset_after_rejections));
  if (!(track_margin_px >= 0.0 && track_margin_px <= 1e6))
    return fail(fmt::format("track_margin_px {} must be in [0, 1e6] (0 = auto)", track_margin_px));
  return true;
}

double polyline_length(const std::vector<cv::Point2d>& p) {
  double l = 0.0;
  for (size_t i = 1; i < p.size(); ++i) l += cv::norm(p[i] - p[i - 1]);
  return l;
}

std::vector<cv::Point2d> resample_by_arc_length(const std::vector<cv::Point2d>& p, int K) {
  if (p.size() < 2 || K < 2) throw std::invalid_argument("resample_by_arc_length: needs >= 2 points and K >= 2");
  std::vector<double> s(p.size(), 0.0);
  for (size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + cv::norm(p[i] - p[i - 1]);
  std::vector<cv::Point2d> out(K);
  size_t seg = 0;
  for (int k = 0; k < K; ++k) {
    const double t = s.back() * k / (K - 1);
    while (seg + 2 < p.size() && s[seg + 1] < t) ++seg;
    const double len = s[seg + 1] - s[seg];
    const double u = len > 0 ? std::clamp((t - s[seg]) / len, 0.0, 1.0) : 0.0;
    out[k] = p[seg] + u * (p[seg + 1] - p[seg]);
  }
  return out;
}

double distance_to_polyline(const cv::Point2d& q, const std::vector<cv::Point2d>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    const cv::Point2d ab = p[i + 1] - p[i];
    const double l2 = ab.dot(ab);
    const double t = l2 > 0 ? std::clamp((q - p[i]).dot(ab) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, cv::norm(q - (p[i] + t * ab)));
  }
  if (p.size() == 1) best = cv::norm(q - p[0]);
  return best;
}

ContourExtractor::ContourExtractor(const ContourOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

void ContourExtractor::reset_tracking() {
  previous_.clear();
  previous_length_ = 0.0;
  previous_width_ = 0.0;
  consecutive_rejections_ = 0;
}

ContourResult ContourExtractor::fail(ContourStatus s, std::string reason) {
  ContourResult r;
  r.status = s;
  r.reason = std::move(reason);
  return r;
}

ContourExtractor::Candidate ContourExtractor::find_candidate(const cv::Rect& area, const cv::Size& region,
                                                             int raw_count, bool guard, bool* inconclusive,
                                                             ContourStageTimes* times) {
  const ContourOptions& o = options_;
  Laps laps;
  auto bad = [](ContourStatus s, std::string reason) {
    Candidate c;
    c.status = s;
    c.reason = std::move(reason);
    return c;
  };
  // 2. Morphology (of the raw mask in `area`), on packed bits; the count of its raw pixels
  // comes with the packing.
  int raw_in_area = 0;
  open_close_binary(frame_bits_, area, o.open_kernel_px, o.close_kernel_px, &bits_, &raw_in_area);
  laps.lap(&times->morphology);

  // 3. Candidates.
  ConnectedRuns& cc = runs_;
  cc.label(bits_);
  const int ncomp = static_cast<int>(cc.stats.size());
  if (guard) {
    // The tracked result must be the full-frame one: nothing cable-sized may be outside `area`
    // or cross one of its edges that is not the region's (kGuardCushion px: the 40 px work
    // margin + the morphology's reach), see the header.
    const int guard_area = std::max(1, o.min_area_px / 4);
    const int outside = raw_count - raw_in_area;
    if (outside >= guard_area) {
      *inconclusive = true;
      return bad(ContourStatus::kRejected,
                 fmt::format("{} cable-coloured px outside the tracked ROI (limit {})", outside, guard_area));
    }
    const bool inner_l = area.x > 0, inner_t = area.y > 0, inner_r = area.x + area.width < region.width,
               inner_b = area.y + area.height < region.height;
    for (const auto& st : cc.stats) {
      if (st.area < guard_area) continue;
      if ((inner_l && st.left < kGuardCushion) || (inner_t && st.top < kGuardCushion) ||
          (inner_r && st.right > area.width - kGuardCushion) || (inner_b && st.bottom > area.height - kGuardCushion)) {
        *inconclusive = true;
        return bad(ContourStatus::kRejected,
                   fmt::format("a region of {} px reaches the tracked ROI's edge (cable moved out of it?)", st.area));
      }
    }
  }
  std::vector<std::pair<int, int>> cands;  // (area, component)
  for (int i = 0; i < ncomp; ++i) {
    const int a = cc.stats[i].area;
    if (a >= o.min_area_px) cands.push_back({a, i});
  }
  if (cands.empty())
    return bad(ContourStatus::kNotFound, fmt::format("no cable-coloured region of >= {} px (blank frame?)", o.min_area_px));
  std::sort(cands.rbegin(), cands.rend());
  if (cands.size() >= 2 && cands[1].first >= o.second_candidate_ratio * cands[0].first)
    return bad(ContourStatus::kAmbiguous,
                fmt::format("{} cable-sized regions (areas {} and {} px): two cables or a cut cable?", cands.size(),
                            cands[0].first, cands[1].first));
  const int label = cands[0].second, area_px = cands[0].first;
  const ConnectedRuns::Stats& cst = cc.stats[label];
  const cv::Rect bb(cst.left + area.x, cst.top + area.y, cst.right - cst.left, cst.bottom - cst.top);
  // Work rect: the candidate with a margin for profiles (region coordinates; inside `area`:
  // with the guard by the edge check above, else area is the whole region).
  const int margin = kWorkMargin;
  const cv::Rect work = cv::Rect(bb.x - margin, bb.y - margin, bb.width + 2 * margin, bb.height + 2 * margin) &
                        cv::Rect(0, 0, region.width, region.height) & area;
  cc.paint(label, work - area.tl(), &comp_);  // 255 inside the candidate
  laps.lap(&times->labelling);

  // 4. Topology: skeleton and its geodesic diameter. Thinning is the costly step (one full
  // pass per pixel of half-width): with the sub-pixel step on, it runs on the mask reduced by
  // `scale` (apparent width ~5 px), since it only has to give the path, not its accuracy.
  int scale = 1;
  if (o.subpixel) {
    std::vector<std::vector<cv::Point>> outline;
    // Only the candidate's box + 1 px of zeros (the same outline: comp_ is zero around it),
    // not the whole work rectangle.
    const cv::Rect box = (cv::Rect(bb.x - work.x - 1, bb.y - work.y - 1, bb.width + 2, bb.height + 2) &
                          cv::Rect(0, 0, comp_.cols, comp_.rows));
    cv::findContours(comp_(box), outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double perimeter = 0.0;
    for (const auto& c : outline) perimeter += cv::arcLength(c, true);
    const double width_guess = perimeter > 0 ? 2.0 * area_px / perimeter : 1.0;
    scale = std::clamp(static_cast<int>(width_guess / 5.0), 1, 4);
  }
  if (scale > 1) {
    // = cv::resize(comp_, INTER_AREA) + threshold 127, from the candidate's runs only.
    cc.runs_of(label, work.tl() - area.tl(), &cand_runs_);
    area_reduce_binary(cand_runs_, comp_.size(),
                       cv::Size((comp_.cols + scale - 1) / scale, (comp_.rows + scale - 1) / scale), &tmp_small_);
    thin_zhang_suen(tmp_small_, &skel_);
  } else {
    thin_zhang_suen(comp_, &skel_);
  }
  laps.lap(&times->thinning);
  Graph g;
  g.index.create(skel_.size(), CV_32S);
  g.index.setTo(-1);
  for (int y = 0; y < skel_.rows; ++y) {
    const std::uint8_t* r = skel_.ptr<std::uint8_t>(y);
    for (int x = 0; x < skel_.cols; ++x)
      if (r[x]) {
        g.index.at<int>(y, x) = static_cast<int>(g.px.size());
        g.px.emplace_back(x, y);
      }
  }
  if (g.px.size() < 3) return bad(ContourStatus::kRejected, "candidate region has no skeleton");
  std::vector<double> d0 = geodesic(g, {0}, nullptr);
  int a_end = 0;
  for (int i = 0; i < static_cast<int>(d0.size()); ++i)
    if (std::isfinite(d0[i]) && d0[i] > d0[a_end]) a_end = i;
  std::vector<int> parent;
  std::vector<double> da = geodesic(g, {a_end}, &parent);
  int b_end = a_end;
  for (int i = 0; i < static_cast<int>(da.size()); ++i) {
    if (!std::isfinite(da[i]))
      return bad(ContourStatus::kRejected, "skeleton is disconnected");
    if (da[i] > da[b_end]) b_end = i;
  }
  std::vector<int> path_idx;
  for (int v = b_end; v >= 0; v = parent[v]) path_idx.push_back(v);
  std::reverse(path_idx.begin(), path_idx.end());
  const double path_len = da[b_end] * scale;
  const double width = area_px / std::max(path_len, 1.0);
  const double branch_tol = o.branch_tolerance_px > 0 ? o.branch_tolerance_px : std::max(1.2 * width, 6.0);
  {
    const std::vector<double> dp = geodesic(g, path_idx, nullptr);
    const double worst = *std::max_element(dp.begin(), dp.end()) * scale;
    if (worst > branch_tol)
      return bad(ContourStatus::kRejected,
                  fmt::format("branching: a side branch of {:.0f} px off the cable path (tolerance {:.0f} px): crossing, "
                              "loop or attached object",
                              worst, branch_tol));
  }
  if (path_len + width < o.min_length_px)
    return bad(ContourStatus::kRejected,
                fmt::format("centreline of {:.0f} px is shorter than min_length_px {:.0f}", path_len + width,
                            o.min_length_px));

  laps.lap(&times->path);

  // 5. Geometry (work-rect coordinates until the end).
  std::vector<cv::Point2d> pts;
  pts.reserve(path_idx.size());
  // Pixel centres of the reduced grid map back to (x + 0.5) * scale - 0.5.
  for (int v : path_idx) pts.emplace_back((g.px[v].x + 0.5) * scale - 0.5, (g.px[v].y + 0.5) * scale - 0.5);
  if (o.subpixel) {
    trim_front(&pts, width);
    std::reverse(pts.begin(), pts.end());
    trim_front(&pts, width);
    std::reverse(pts.begin(), pts.end());
    if (pts.size() >= 2 && polyline_length(pts) > 4.0) {
      pts = smooth(pts, 3);
      const int n2 = std::max(2, static_cast<int>(std::round(polyline_length(pts) / 2.0)) + 1);
      pts = resample_by_arc_length(pts, n2);
      // Profile source: darkness (gray) or the blurred colour mask (hsv), with its levels.
      LazyBlur dark(o.mode == "gray" ? gray_(work) : mask_(work), o.mode == "gray", &tiles_);
      // Levels: darkness on the path, and beside the cable (width/2 + 4 px off the path).
      std::vector<float> inside, outside;
      for (size_t i = 0; i < pts.size(); ++i) {
        const float v = dark.sample(pts[i].x, pts[i].y);
        if (std::isfinite(v)) inside.push_back(v);
        if (i % 2 || i + 1 >= pts.size()) continue;
        cv::Point2d t = pts[i + 1] - pts[i];
        t *= 1.0 / std::max(cv::norm(t), 1e-12);
        const cv::Point2d nrm(-t.y, t.x);
        for (double sgn : {-1.0, 1.0}) {
          const cv::Point2d q = pts[i] + sgn * (0.5 * width + 4.0) * nrm;
          const int qx = static_cast<int>(std::lround(q.x)), qy = static_cast<int>(std::lround(q.y));
          if (qx < 0 || qy < 0 || qx >= comp_.cols || qy >= comp_.rows || comp_.at<std::uint8_t>(qy, qx)) continue;
          const float w = dark.sample(q.x, q.y);
          if (std::isfinite(w)) outside.push_back(w);
        }
      }
      if (inside.empty() || outside.empty())
        return bad(ContourStatus::kRejected, "no contrast profile around the candidate (touches the image border?)");
      const float level = static_cast<float>(0.5 * (median(inside) + median(outside)));
      const double reach = width + 4.0;
      // Lateral re-centring of points [b, e) of p (ends keep their neighbour's correction).
      auto recentre = [&](std::vector<cv::Point2d>& p, size_t b, size_t e) {
        std::vector<cv::Point2d> refined = p;
        for (size_t i = b; i < e; ++i) {
          const size_t ia = i > 0 ? i - 1 : 0, ib = std::min(i + 1, p.size() - 1);
          cv::Point2d t = p[ib] - p[ia];
          t *= 1.0 / std::max(cv::norm(t), 1e-12);
          const cv::Point2d nrm(-t.y, t.x);
          const float c0 = dark.sample(p[i].x, p[i].y);
          if (!(c0 > level)) continue;
          const double edge[2] = {dark.march(p[i], nrm, -1.0, reach, c0, level),
                                  dark.march(p[i], nrm, 1.0, reach, c0, level)};
          if (std::isfinite(edge[0]) && std::isfinite(edge[1])) {
            const double off = 0.5 * (edge[0] + edge[1]);
            if (std::abs(off) < 0.5 * width + 1.0) refined[i] = p[i] + off * nrm;
          }
        }
        p.swap(refined);
      };
      recentre(pts, 0, pts.size());
      pts = smooth(pts, 1);
      // End extension along a quadratic fit of the last ~3 widths.
      auto extend = [&](std::vector<cv::Point2d>* p) {  // extends the back of *p
        const size_t n = p->size();
        const double span = 3.0 * width, skip = 0.3 * width;
        size_t first = n - 1, last = n - 1;  // fit window [skip, span] of arc length from the end
        double acc = 0.0;
        while (first > 0 && acc < span) {
          acc += cv::norm((*p)[first] - (*p)[first - 1]);
          --first;
          if (acc < skip) last = first;
        }
        const cv::Point2d end = (*p)[n - 1];
        cv::Point2d t = (*p)[last] - (*p)[first];
        if (cv::norm(t) < 1e-9) return;
        t *= 1.0 / cv::norm(t);
        const cv::Point2d nrm(-t.y, t.x);
        // Fit the lateral offset y(u) = c2 u^2 + c1 u + c0, u = along the tangent from `end`.
        const int m = static_cast<int>(last - first + 1);
        cv::Mat A(m, 3, CV_64F), bvec(m, 1, CV_64F);
        for (size_t i = first; i <= last; ++i) {
          const cv::Point2d d = (*p)[i] - end;
          const double u = d.dot(t);
          A.at<double>(static_cast<int>(i - first), 0) = u * u;
          A.at<double>(static_cast<int>(i - first), 1) = u;
          A.at<double>(static_cast<int>(i - first), 2) = 1.0;
          bvec.at<double>(static_cast<int>(i - first), 0) = d.dot(nrm);
        }
        cv::Mat coef;
        if (m < 4 || !cv::solve(A, bvec, coef, cv::DECOMP_SVD)) coef = cv::Mat::zeros(3, 1, CV_64F);
        const double c2 = coef.at<double>(0), c1 = coef.at<double>(1), c0 = coef.at<double>(2);
        auto curve = [&](double u) { return end + u * t + (c2 * u * u + c1 * u + c0) * nrm; };
        // Drop the points in the skipped stretch; march from the fitted curve at the end.
        p->resize(last + 1);
        float prev = dark.sample(end.x, end.y);
        if (!(prev > level)) return;
        double u_end = 0.0;
        for (double u = 0.25; u <= 4.0 * width + 10.0; u += 0.25) {
          const cv::Point2d q = curve(u);
          const float v = dark.sample(q.x, q.y);
          if (!std::isfinite(v)) break;
          if (v <= level) {
            u_end = u - 0.25 * (level - v) / (prev - v);
            break;
          }
          prev = v;
          u_end = u;
        }
        const double u_last = ((*p)[last] - end).dot(t);
        for (double u = u_last + 2.0; u < u_end; u += 2.0) p->push_back(curve(u));
        if (u_end > 0.0) p->push_back(curve(u_end));
      };
      // The ends were trimmed and extrapolated over ~1.5 widths: re-centre those stretches
      // again (the cap point takes its neighbour's correction), then smooth lightly.
      const size_t before_back = pts.size();
      extend(&pts);
      const size_t added_back = pts.size() - std::min(before_back, pts.size());
      std::reverse(pts.begin(), pts.end());
      const size_t before_front = pts.size();
      extend(&pts);
      const size_t added_front = pts.size() - std::min(before_front, pts.size());
      std::reverse(pts.begin(), pts.end());
      const size_t span_pts = static_cast<size_t>(std::ceil(2.0 * width / 2.0)) + 2;
      // Within one width of an end the cross profile can meet whatever ends the cable (a
      // gripper's jaw cut obliquely in the image, a flat cap) on one side before the cable's
      // edge: its mid-point is pulled sideways (measured: up to 3.7 px at jaw-occluded ends,
      // varying with the noise). Those points keep the fitted extension, shifted by the
      // correction of the first point a width in, which sees only the cable's two edges.
      const size_t guard = static_cast<size_t>(std::ceil(width / 2.0)) + 1;
      if (pts.size() > 2 * guard + 4) {
        const size_t f = std::min(pts.size() - 1 - guard, std::max(guard + 1, added_front + span_pts));
        const size_t bl = pts.size() - 1 - guard;  // last back point re-centred
        const size_t b = pts.size() - 1 - std::min(pts.size() - 1 - guard, std::max(guard + 1, added_back + span_pts));
        const cv::Point2d front_anchor = pts[guard], back_anchor = pts[bl];
        recentre(pts, guard, f);
        recentre(pts, std::max(b, guard), bl + 1);
        const cv::Point2d df = pts[guard] - front_anchor, db = pts[bl] - back_anchor;
        for (size_t i = 0; i < guard; ++i) pts[i] += df;
        for (size_t i = bl + 1; i < pts.size(); ++i) pts[i] += db;
      } else if (pts.size() > 4) {
        const size_t f = std::min(pts.size() - 1, added_front + span_pts);
        const size_t b = pts.size() - 1 - std::min(pts.size() - 1, added_back + span_pts);
        const cv::Point2d first0 = pts.front(), second0 = pts[1], last0 = pts.back(), prev0 = pts[pts.size() - 2];
        recentre(pts, 1, f);
        recentre(pts, std::max<size_t>(b, 1), pts.size() - 1);
        pts.front() = first0 + (pts[1] - second0);
        pts.back() = last0 + (pts[pts.size() - 2] - prev0);
      }
    }
  }
  laps.lap(&times->geometry);
  if (pts.size() < 2) return bad(ContourStatus::kRejected, "centreline degenerated to a point");
  for (auto& p : pts) p += cv::Point2d(work.x, work.y);
  Candidate c;
  c.status = ContourStatus::kOk;
  c.pts = std::move(pts);
  c.width = width;
  return c;
}

cv::Rect ContourExtractor::tracked_rect(const cv::Point& origin, const cv::Size& region) const {
  const ContourOptions& o = options_;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& p : previous_) {
    x0 = std::min(x0, p.x - origin.x);
    y0 = std::min(y0, p.y - origin.y);
    x1 = std::max(x1, p.x - origin.x);
    y1 = std::max(y1, p.y - origin.y);
  }
  const double margin = o.track_margin_px > 0
                            ? o.track_margin_px
                            : (o.max_jump_px > 0 ? o.max_jump_px : 80.0) + 2.0 * previous_width_ + kGuardCushion;
  auto clampi = [](double v, int hi) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(hi))); };
  const int l = clampi(std::floor(x0 - margin), region.width), t = clampi(std::floor(y0 - margin), region.height);
  const int r = clampi(std::ceil(x1 + margin) + 1, region.width), b = clampi(std::ceil(y1 + margin) + 1, region.height);
  return cv::Rect(l, t, std::max(0, r - l), std::max(0, b - t));
}

ContourResult ContourExtractor::extract(const cv::Mat& image) {
  const double t0 = thread_cpu_ms();
  ContourStageTimes times;
  ContourResult r = extract(image, &times);
  r.times = times;
  r.times.rest = std::max(0.0, thread_cpu_ms() - t0 - times.total());
  return r;
}

ContourResult ContourExtractor::extract(const cv::Mat& image, ContourStageTimes* times) {
  const ContourOptions& o = options_;
  Laps laps;
  if (image.empty()) return fail(ContourStatus::kRejected, "empty image");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    return fail(ContourStatus::kRejected, fmt::format("unsupported image type {} (need mono8 or bgr8)", image.type()));
  if (o.mode == "hsv" && image.channels() != 3) return fail(ContourStatus::kRejected, "hsv mode needs a bgr8 image");
  cv::Rect roi = o.roi.area() > 0 ? o.roi : cv::Rect(0, 0, image.cols, image.rows);
  if ((roi & cv::Rect(0, 0, image.cols, image.rows)) != roi)
    return fail(ContourStatus::kRejected,
                fmt::format("ROI {}x{}+{}+{} is not inside the {}x{} image", roi.width, roi.height, roi.x, roi.y,
                            image.cols, image.rows));
  const cv::Mat view = image(roi);

  // 1. Segmentation of the whole region into frame_bits_ (packed, cable = 1) with its count;
  // in hsv mode also mask_ (0 / 255: the hsv profile source). Gray mode with a fixed threshold
  // packs the gray image directly (no byte mask).
  cv::Mat source;  // CV_8U: high = cable-like
  int raw_count = 0;
  if (o.mode == "gray") {
    if (view.channels() == 3)
      cv::cvtColor(view, gray_, cv::COLOR_BGR2GRAY);
    else
      gray_ = view;
    if (o.gray_threshold == 0) {
      const double t = cv::threshold(gray_, mask_, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
      // mask = gray <= t (t integer for 8 bits): the same bits as packing mask_.
      raw_count = pack_below(gray_, static_cast<int>(t) + 1, &frame_bits_);
    } else {
      raw_count = pack_below(gray_, o.gray_threshold, &frame_bits_);
    }
  } else {
    cv::cvtColor(view, tmp_, cv::COLOR_BGR2HSV);
    cv::inRange(tmp_, cv::Scalar(o.hsv_low[0], o.hsv_low[1], o.hsv_low[2]),
                cv::Scalar(o.hsv_high[0], o.hsv_high[1], o.hsv_high[2]), mask_);
    if (o.hsv_wrap_red) {
      cv::Mat wrap;
      cv::inRange(tmp_, cv::Scalar(179 - o.hsv_high[0], o.hsv_low[1], o.hsv_low[2]),
                  cv::Scalar(179, o.hsv_high[1], o.hsv_high[2]), wrap);
      mask_ |= wrap;
    }
    open_close_binary(mask_, 0, 0, &frame_bits_, &raw_count);  // packed; mask_ stays the profile source
  }
  const double roi_area = static_cast<double>(roi.area());
  const double raw_fraction = raw_count / roi_area;
  laps.lap(&times->segmentation);
  if (raw_fraction > o.max_area_fraction)
    return fail(ContourStatus::kNotFound,
                fmt::format("{:.0f} % of the image is cable-coloured (limit {:.0f} %): dark or saturated frame",
                            100.0 * raw_fraction, 100.0 * o.max_area_fraction));
  const cv::Rect whole(0, 0, roi.width, roi.height);
  ContourSearch search = ContourSearch::kFull;
  cv::Rect searched = whole;
  std::string fallback;
  Candidate cand;
  if (o.track_roi && !previous_.empty()) {
    const cv::Rect track = tracked_rect(roi.tl(), roi.size());
    if (track.area() > 0 && track != whole) {
      bool inconclusive = false;
      cand = find_candidate(track, roi.size(), raw_count, true, &inconclusive, times);
      if (cand.status == ContourStatus::kOk && !inconclusive) {
        search = ContourSearch::kTrackedRoi;
        searched = track;
      } else {
        search = ContourSearch::kFallback;
        fallback = inconclusive ? cand.reason : fmt::format("{}: {}", to_string(cand.status), cand.reason);
      }
    }
  }
  if (search != ContourSearch::kTrackedRoi) cand = find_candidate(whole, roi.size(), raw_count, false, nullptr, times);
  auto failed = [&](ContourStatus s, std::string why) {
    ContourResult r = fail(s, std::move(why));
    r.search = search;
    r.searched = searched + roi.tl();
    r.fallback_reason = fallback;
    return r;
  };
  if (cand.status != ContourStatus::kOk) return failed(cand.status, cand.reason);
  std::vector<cv::Point2d> pts = std::move(cand.pts);
  const double width = cand.width;
  for (auto& p : pts) p += cv::Point2d(roi.x, roi.y);

  // 6. Ordering.
  const cv::Point2d e0 = pts.front(), e1 = pts.back();
  bool flip = false;
  if (!previous_.empty()) {
    flip = cv::norm(e1 - previous_.front()) < cv::norm(e0 - previous_.front());
  } else if (reference_) {
    flip = cv::norm(e1 - *reference_) < cv::norm(e0 - *reference_);
  } else if (o.first_end == "left") {
    flip = e1.x < e0.x;
  } else if (o.first_end == "right") {
    flip = e1.x > e0.x;
  } else if (o.first_end == "top") {
    flip = e1.y < e0.y;
  } else {
    flip = e1.y > e0.y;
  }
  if (flip) std::reverse(pts.begin(), pts.end());

  // 7. Resampling.
  ContourResult r;
  r.length_px = polyline_length(pts);
  r.width_px = width;
  r.points = resample_by_arc_length(pts, o.K);

  // 8. Checks against the previous accepted contour.
  if (r.length_px < o.min_length_px)
    return failed(ContourStatus::kRejected,
                fmt::format("centreline of {:.0f} px is shorter than min_length_px {:.0f}", r.length_px, o.min_length_px));
  if (!previous_.empty()) {
    std::string why;
    if (o.max_length_change > 0 && std::abs(r.length_px - previous_length_) > o.max_length_change * previous_length_)
      why = fmt::format("length changed from {:.0f} to {:.0f} px (limit {:.0f} %)", previous_length_, r.length_px,
                        100.0 * o.max_length_change);
    if (why.empty() && o.max_jump_px > 0) {
      double jump = 0.0;
      for (int k = 0; k < o.K; ++k) jump += cv::norm(r.points[k] - previous_[k]);
      jump /= o.K;
      if (jump > o.max_jump_px)
        why = fmt::format("contour jumped by {:.0f} px on average from the previous one (limit {:.0f} px)", jump,
                          o.max_jump_px);
    }
    if (!why.empty()) {
      if (++consecutive_rejections_ >= o.reset_after_rejections) {
        why += fmt::format("; {} consecutive rejections: tracking reset", consecutive_rejections_);
        reset_tracking();
      }
      return failed(ContourStatus::kRejected, why);
    }
  }
  consecutive_rejections_ = 0;
  previous_ = r.points;
  previous_length_ = r.length_px;
  previous_width_ = width;
  r.status = ContourStatus::kOk;
  r.search = search;
  r.searched = searched + roi.tl();
  r.fallback_reason = fallback;
  return r;
}

}  // namespace pliant::sensing
