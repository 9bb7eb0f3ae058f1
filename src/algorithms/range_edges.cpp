#include "depal/algorithms/range_edges.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <future>
#include <span>
#include <stdexcept>
#include <utility>

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double micros_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Scratch buffers reused across lines so the scan does not allocate per line.
struct LineScratch {
  std::vector<int> pixel_buf;    // gathered lines: profile point -> pixel index
  std::vector<Vec3> points_buf;  // gathered lines: 3D points of the valid pixels
  std::span<const int> pixel;    // the current line's pixel indices (in pixel_buf)
  std::span<const Vec3> points;  // the current line's points (in points_buf)
  std::vector<Vec2> profile;
  std::vector<double>
      ranges;                // per point: distance (m) from its ray origin (range-dependent noise)
  std::vector<double> jump;  // per point: jump threshold at its range (mm)
  std::vector<double> run_jump;  // per point: jump threshold at its run's range (mm)
  std::vector<double> sorted;    // a run's ranges, for their quantile
  ScanLineWorkspace workspace;
  ScanLineResult result;
};

constexpr int kColumnBlock = 16;  // columns gathered together
// Rows ahead whose part of a column block is prefetched while gathering: a block's 16 points of
// a row (6 cache lines) lie a row stride (15 KB for 640 columns) after the previous row's, a
// pattern the hardware prefetcher does not follow, so every line would miss the cache.
constexpr int kPrefetchRows = 6;

// One scan direction (rows or columns): its own flags and counters, so that the two directions
// can run on different threads and be merged afterwards without depending on the scheduling.
struct LineScanner {
  const OrganizedCloud& cloud;
  const RangeEdgeConfig& config;
  ScanLineConfig scan_config;  // config.scan with the depth axis of (position, depth) profiles
  std::uint8_t* flags;         // per pixel, this direction's EdgeFlag bits
  std::uint8_t jump_flag, crease_flag;
  int lines_scanned = 0, segments = 0, rejected_points = 0;
  LineScratch s{};
  double min_jump = 0.0;              // jump strength that makes an edge on the current run (mm)
  int run_first = -1, run_last = -1;  // the last segmented run's first / last segment ends

  void rows() {
    const int w = cloud.width;
    s.pixel_buf.resize(static_cast<size_t>(w));
    s.points_buf.resize(static_cast<size_t>(w));
    for (int r = 0; r < cloud.height; ++r) {
      const Vec3* row = cloud.points_mm.data() + static_cast<ptrdiff_t>(r) * w;
      size_t n = 0;
      for (int c = 0; c < w; ++c) {
        if (!OrganizedCloud::valid(row[c])) continue;
        s.pixel_buf[n] = r * w + c;
        s.points_buf[n++] = row[c];
      }
      s.pixel = {s.pixel_buf.data(), n};
      s.points = {s.points_buf.data(), n};
      scan();
    }
  }

  // Columns are gathered a block at a time, row by row: reading a column alone strides through
  // the image and misses the cache on every pixel. Column j of a block is gathered at j * height
  // in the buffers. The blocks are taken from `next_block` (shared by the threads scanning
  // columns; each column is scanned once, by one of them).
  void columns(std::atomic<int>& next_block) {
    const int w = cloud.width, h = cloud.height;
    const size_t hs = static_cast<size_t>(h);
    s.pixel_buf.resize(kColumnBlock * hs);
    s.points_buf.resize(kColumnBlock * hs);
    std::array<size_t, kColumnBlock> count{};
    for (int c0; (c0 = kColumnBlock * next_block.fetch_add(1)) < w;) {
      const int nb = std::min(kColumnBlock, w - c0);
      count.fill(0);
      const Vec3* block = cloud.points_mm.data() + c0;
      const auto prefetch_row = [&](int r) {
        const char* first = reinterpret_cast<const char*>(block + static_cast<ptrdiff_t>(r) * w);
        const char* last =
            reinterpret_cast<const char*>(block + static_cast<ptrdiff_t>(r) * w + nb);
        for (const char* q = first; q < last; q += 64) __builtin_prefetch(q);
        __builtin_prefetch(last - 1);
      };
      for (int r = 0; r < std::min(kPrefetchRows, h); ++r) prefetch_row(r);
      for (int r = 0; r < h; ++r) {
        if (r + kPrefetchRows < h) prefetch_row(r + kPrefetchRows);
        const Vec3* row = block + static_cast<ptrdiff_t>(r) * w;
        for (int j = 0; j < nb; ++j) {
          if (!OrganizedCloud::valid(row[j])) continue;
          const size_t at = static_cast<size_t>(j) * hs + count[static_cast<size_t>(j)]++;
          s.pixel_buf[at] = r * w + c0 + j;
          s.points_buf[at] = row[j];
        }
      }
      for (int j = 0; j < nb; ++j) {
        const size_t first = static_cast<size_t>(j) * hs;
        s.pixel = {s.pixel_buf.data() + first, count[static_cast<size_t>(j)]};
        s.points = {s.points_buf.data() + first, count[static_cast<size_t>(j)]};
        scan();
      }
    }
  }

  // Scans the line whose valid pixels (in order) and points are in s.pixel / s.points; flags jump
  // and crease edges.
  void scan() {
    const int n = static_cast<int>(s.points.size());
    if (n < config.min_line_points) return;
    Vec3 centroid = Vec3::Zero();
    for (const Vec3& p : s.points) centroid += p;
    centroid /= n;
    // Profile axes: depth = viewing direction, position = the line's principal direction made
    // orthogonal to it. The line's pixels (nearly) share a plane with their rays, so this 2D
    // projection keeps the segments straight and the jumps along the depth axis.
    Vec3 depth = centroid - config.rays.origin_for(centroid);
    if (depth.norm() < 1e-9) return;
    depth.normalize();
    // The six distinct sums of the outer products (the same products, in the same order).
    double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
    for (const Vec3& p : s.points) {
      const double x = p.x() - centroid.x(), y = p.y() - centroid.y(), z = p.z() - centroid.z();
      xx += x * x, xy += x * y, xz += x * z, yy += y * y, yz += y * z, zz += z * z;
    }
    Mat3 scatter;
    scatter << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(scatter);
    Vec3 along = es.eigenvectors().col(2);
    along -= along.dot(depth) * depth;
    if (along.norm() < 1e-6) return;
    along.normalize();
    if (along.dot(s.points.back() - s.points.front()) < 0.0) along = -along;
    s.profile.resize(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const Vec3 d = s.points[static_cast<size_t>(i)] - centroid;
      s.profile[static_cast<size_t>(i)] = Vec2(along.dot(d), depth.dot(d));
    }
    ++lines_scanned;
    if (!config.noise.range_dependent()) {
      min_jump = config.min_jump_mm;
      segment_run(0, n);
    } else {
      segment_by_range(n);
    }
    mark_narrow_gaps(n);
  }

  // Segments the profile points [first, last) and marks the edges between their segments; the
  // run's first and last segment end points (profile indices) go to run_first / run_last (-1:
  // no segment).
  void segment_run(int first, int last) {
    const std::span<const Vec2> run(s.profile.data() + first, static_cast<size_t>(last - first));
    segment_scan_line(run, scan_config, s.workspace, s.result);
    segments += static_cast<int>(s.result.segments.size());
    rejected_points += s.result.rejected_points;
    run_first = s.result.segments.empty() ? -1 : first + s.result.segments.front().first;
    run_last = s.result.segments.empty() ? -1 : first + s.result.segments.back().last;
    for (const ScanLineEdge& e : s.result.edges) {
      const ScanLineSegment& a = s.result.segments[static_cast<size_t>(e.left)];
      const ScanLineSegment& b = s.result.segments[static_cast<size_t>(e.right)];
      const int ia = first + a.last, ib = first + b.first;
      const Vec2& pa = s.profile[static_cast<size_t>(ia)];
      const Vec2& pb = s.profile[static_cast<size_t>(ib)];
      int mark = -1;
      std::uint8_t flag = 0;
      if (std::abs(pa.y() - pb.y()) >= min_jump && e.jump_mm >= min_jump) {
        // Only the near side of a jump is an object boundary; the far side is a shadow edge.
        mark = pa.y() < pb.y() ? ia : ib;
        flag = jump_flag;
      } else if (e.crease_deg >= config.min_crease_deg) {
        // The crease pixel is the end point nearer to the intersection of the two segments.
        const auto x = intersect(a.line, b.line);
        mark = (!x || (*x - pa).squaredNorm() <= (*x - pb).squaredNorm()) ? ia : ib;
        flag = crease_flag;
      }
      if (mark >= 0) flags[static_cast<size_t>(s.pixel[static_cast<size_t>(mark)])] |= flag;
    }
  }

  // A depth camera's noise grows with range^2: one profile may cross a box top at 1.7 m and the
  // floor at 3 m, whose noise (and jump threshold) is three times larger. The profile is cut into
  // runs where consecutive points jump by more than the jump threshold at the farther one's range
  // (noise cannot do that at either range); each run is segmented with the noise at its own
  // range, and a cut between two runs' segments is a jump edge (near side) when it exceeds the
  // threshold at the farther run's range.
  void segment_by_range(int n) {
    s.ranges.resize(static_cast<size_t>(n));
    s.jump.resize(static_cast<size_t>(n));
    s.run_jump.resize(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const Vec3& p = s.points[static_cast<size_t>(i)];
      const double r_m = (p - config.rays.origin_for(p)).norm() / 1000.0;
      s.ranges[static_cast<size_t>(i)] = r_m;
      s.jump[static_cast<size_t>(i)] =
          std::max(config.min_jump_mm, config.noise.jump_errors * noise_at(r_m).sum());
    }
    int prev_last = -1;
    for (int start = 0; start < n;) {
      int end = start + 1;
      while (end < n &&
             std::abs(s.profile[static_cast<size_t>(end)].y() -
                      s.profile[static_cast<size_t>(end - 1)].y()) <= pair_jump(end - 1, end))
        ++end;
      set_noise_for_range(start, end);
      std::fill(s.run_jump.begin() + start, s.run_jump.begin() + end, min_jump);
      if (end - start >= config.min_line_points) {
        segment_run(start, end);
        if (prev_last >= 0 && run_first >= 0) {
          const Vec2& pa = s.profile[static_cast<size_t>(prev_last)];
          const Vec2& pb = s.profile[static_cast<size_t>(run_first)];
          if (std::abs(pa.y() - pb.y()) >= run_pair_jump(prev_last, run_first))
            flags[static_cast<size_t>(
                s.pixel[static_cast<size_t>(pa.y() < pb.y() ? prev_last : run_first)])] |=
                jump_flag;
        }
        if (run_last >= 0) prev_last = run_last;
      } else {
        rejected_points += end - start;
      }
      start = end;
    }
  }

  // Jump threshold between profile points i and j (mm): at the farther one's range.
  double pair_jump(int i, int j) const {
    return std::max(s.jump[static_cast<size_t>(i)], s.jump[static_cast<size_t>(j)]);
  }

  // Jump threshold between profile points i and j of segmented runs (mm): at the farther run's
  // range (the line's for a line scanner).
  double run_pair_jump(int i, int j) const {
    if (!config.noise.range_dependent()) return min_jump;
    return std::max(s.run_jump[static_cast<size_t>(i)], s.run_jump[static_cast<size_t>(j)]);
  }

  // Resolution and random error (mm) of a depth camera at range r_m (metres).
  Vec2 noise_at(double r_m) const {
    return Vec2(config.scan.resolution_mm + config.noise.resolution_per_m2 * r_m * r_m,
                config.scan.random_error_mm + config.noise.random_error_per_m2 * r_m * r_m);
  }

  // Noise settings of a depth camera at the range of the profile points [first, last)
  // (RangeNoise::range_quantile of their ranges).
  void set_noise_for_range(int first, int last) {
    s.sorted.assign(s.ranges.begin() + first, s.ranges.begin() + last);
    const double q = std::clamp(config.noise.range_quantile, 0.0, 1.0);
    const auto k = static_cast<long>(q * static_cast<double>(s.sorted.size() - 1));
    std::nth_element(s.sorted.begin(), s.sorted.begin() + k, s.sorted.end());
    const Vec2 noise = noise_at(s.sorted[static_cast<size_t>(k)]);
    scan_config.resolution_mm = noise.x();
    scan_config.random_error_mm = noise.y();
    min_jump = std::max(config.min_jump_mm, config.noise.jump_errors * noise.sum());
  }

  // A gap narrower than a few pixels between two surfaces at about the same depth (touching
  // boxes, a neat layer's joints) is a run of deep points too short for a segment: the
  // segmentation drops it and merges both sides. Both flanks are near sides of a jump.
  void mark_narrow_gaps(int n) {
    for (int i = 1; i + 1 < n; ++i) {
      const double left = s.profile[static_cast<size_t>(i - 1)].y();
      if (s.profile[static_cast<size_t>(i)].y() - left < run_pair_jump(i - 1, i)) continue;
      int j = i;
      while (j + 1 < n && j - i + 1 < config.max_gap_pixels &&
             s.profile[static_cast<size_t>(j + 1)].y() - left >= run_pair_jump(i - 1, j + 1))
        ++j;
      if (j + 1 >= n) break;
      const double right = s.profile[static_cast<size_t>(j + 1)].y();
      bool dip = true;
      for (int k = i; k <= j && dip; ++k)
        dip = s.profile[static_cast<size_t>(k)].y() - right >= run_pair_jump(k, j + 1);
      if (dip) {
        flags[static_cast<size_t>(s.pixel[static_cast<size_t>(i - 1)])] |= jump_flag;
        flags[static_cast<size_t>(s.pixel[static_cast<size_t>(j + 1)])] |= jump_flag;
      }
      i = j;
    }
  }
};

}  // namespace

RangeEdgeResult detect_range_edges(const OrganizedCloud& cloud, const RangeEdgeConfig& config) {
  if (cloud.width < 0 || cloud.height < 0 ||
      cloud.points_mm.size() !=
          static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("edge detection: cloud size does not match width x height");
  RangeEdgeResult out;
  out.map.width = cloud.width;
  out.map.height = cloud.height;
  out.map.flags.assign(cloud.points_mm.size(), 0);
  ScanLineConfig scan_config = config.scan;
  scan_config.depth = DepthAxis::kY;
  scan_config.stage_timings = false;  // not reported per profile
  std::vector<std::uint8_t> col_flags(cloud.points_mm.size(), 0);
  LineScanner rows{cloud, config, scan_config, out.map.flags.data(), kRowJump, kRowCrease};
  // The columns are scanned on a second thread; the rows' thread, when done, takes its share of
  // the columns left (a column's flags are written by the one scan of that column).
  LineScanner cols{cloud, config, scan_config, col_flags.data(), kColJump, kColCrease};
  LineScanner cols_after_rows{cloud, config, scan_config, col_flags.data(), kColJump, kColCrease};
  std::atomic<int> next_block{0};
  const auto t0 = Clock::now();
  std::future<void> columns_done;
  if (config.parallel)
    columns_done = std::async(std::launch::async, [&] { cols.columns(next_block); });
  rows.rows();
  out.rows_us = micros_since(t0);
  cols_after_rows.columns(next_block);
  if (config.parallel) columns_done.get();
  out.cols_us = micros_since(t0) - (config.parallel ? 0.0 : out.rows_us);
  {
    // Through local pointers: a byte store through the vector could change its own data pointer,
    // which the loop would then reload for every byte.
    std::uint8_t* const to = out.map.flags.data();
    const std::uint8_t* const from = col_flags.data();
    for (size_t i = 0; i < col_flags.size(); ++i) to[i] |= from[i];
  }
  out.lines_scanned = rows.lines_scanned + cols.lines_scanned + cols_after_rows.lines_scanned;
  out.segments = rows.segments + cols.segments + cols_after_rows.segments;
  out.rejected_points =
      rows.rejected_points + cols.rejected_points + cols_after_rows.rejected_points;
  for (std::uint8_t f : out.map.flags) {
    if (f & (kRowJump | kColJump))
      ++out.jump_pixels;
    else if (f != 0)
      ++out.crease_pixels;
  }
  return out;
}

}  // namespace depal::algo
