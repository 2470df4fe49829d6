// CPU implementation of the raycast family: the shared ray walker of
// umwelt_ray.h / umwelt_raycast.h (the same calls the devices make, so the
// same voxels), oneTBB over rays, relaxed 32-bit atomic adds / max (integer
// updates commute, so the grids do not depend on thread order).
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "parallel.hpp"
#include "umwelt_raycast.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;
using abi::umw_i64;

// Rays per task: a ray costs tens to hundreds of steps.
constexpr std::uint32_t kGrainRays = 256;

inline void atomic_add(std::uint32_t& w, std::uint32_t v) {
  std::atomic_ref<std::uint32_t>(w).fetch_add(v, std::memory_order_relaxed);
}

inline std::uint32_t atomic_max(std::uint32_t& w, std::uint32_t v) {
  std::atomic_ref<std::uint32_t> a(w);
  std::uint32_t old = a.load(std::memory_order_relaxed);
  while (old < v && !a.compare_exchange_weak(old, v, std::memory_order_relaxed)) {
  }
  return old;
}

// The grid geometry of RayParams, decoded once per call.
struct Geometry {
  std::uint32_t word[3], dim[3], ring[3], nbx, nby, bz_shift;
  explicit Geometry(const abi::RayParams& p) {
    const std::uint32_t w[3] = {p.grid_x, p.grid_y, p.grid_z};
    for (int i = 0; i < 3; ++i) {
      word[i] = w[i];
      dim[i] = abi::umw_grid_dim(w[i]);
      ring[i] = abi::umw_grid_ring(w[i]);
    }
    nbx = abi::umw_grid_bricks(dim[0]);
    nby = abi::umw_grid_bricks(dim[1]);
    bz_shift = abi::umw_grid_bz_shift(p.grid_z);
  }
  std::uint32_t index(const int v[3]) const {
    return abi::umw_grid_voxel(static_cast<std::uint32_t>(v[0]), static_cast<std::uint32_t>(v[1]),
                               static_cast<std::uint32_t>(v[2]), word[0], word[1], word[2]);
  }
};

// Counters a task accumulates before adding them to stats once.
struct LocalStats {
  std::uint32_t c[UMW_STAT_COUNT] = {};
  void count(std::uint32_t flags) {
    ++c[UMW_STAT_RAYS];
    for (std::uint32_t k = 0; k < 6; ++k)
      if (flags & (1u << k)) ++c[k + 1];
  }
  void flush(std::uint32_t* stats, bool rays) const {
    for (std::uint32_t k = rays ? 0u : UMW_STAT_TOUCHED; k < UMW_STAT_COUNT; ++k)
      if (c[k]) atomic_add(stats[k], c[k]);
  }
};

// Ray i on the walker of umwelt_ray.h, as the devices run it.
struct Walker {
  abi::UmwRay ray;
  std::uint32_t flags;
  bool end_counts;

  // Prepares ray i; true when a walk inside the ROI follows, else `flags` is final.
  bool begin(const abi::RayParams& p, const Geometry& g, const float* pts, const float* org, std::uint32_t i) {
    const float* q = pts + 3u * std::size_t{i};
    const float* o = org + ((p.flags & UMW_RAYF_ORIGIN_ONE) ? 0u : 3u * std::size_t{i});
    umw_i64 q0[3] = {0, 0, 0}, q1[3] = {0, 0, 0};
    flags = abi::umw_ray_prepare(q[0], q[1], q[2], o[0], o[1], o[2], p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.r_min,
                                 p.r_max, q0, q1);
    if (flags & UMW_RAY_DROPPED) return false;
    if (!abi::umw_ray_begin(&ray, q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], g.dim[0], g.dim[1], g.dim[2], g.ring[0],
                            g.ring[1], g.ring[2])) {
      flags |= UMW_RAY_MISSED;
      return false;
    }
    end_counts = !(flags & UMW_RAY_CUT) && !(p.flags & UMW_RAYF_IGNORE_END);
    return true;
  }

  // One visit: visit(storage_index, is_hit). False when the ray is done.
  template <class Visit>
  bool next(const Geometry& g, Visit& visit) {
    const std::uint32_t cell = abi::umw_ray_cell(&ray, g.nbx, g.nby, g.bz_shift);
    const int k = abi::umw_ray_step(&ray, g.dim[0], g.dim[1], g.dim[2]);
    if (k == 2) {
      if (end_counts) visit(cell, true);
      return false;
    }
    visit(cell, false);
    return k == 1;
  }
};

// Walks rays order[k] (or begin + k) for k in [b, e), counting every ray's
// flags in s. visit(storage_index, is_hit). (Two rays stepped alternately, to
// overlap their dependency chains, measured no faster: the loop is bound by
// its instruction count and by the grid's cache misses.)
template <class Visit>
void walk_rays(const abi::RayParams& p, const Geometry& g, const float* pts, const float* org,
               const std::vector<std::uint32_t>& order, std::uint32_t begin, std::uint32_t b, std::uint32_t e,
               LocalStats& s, Visit&& visit) {
  Walker w;
  for (std::uint32_t k = b; k < e; ++k) {
    if (w.begin(p, g, pts, org, order.empty() ? begin + k : order[k]))
      while (w.next(g, visit)) {
      }
    s.count(w.flags);
  }
}

// Rays in an order that keeps neighbouring rays together (speed only: the
// updates commute, so any order gives the same grids). Key: the Morton code of
// the ray direction on an octahedral map, 10 bits per coordinate. Returns an
// empty list (identity) for small batches.
std::vector<std::uint32_t> ray_order(const abi::RayParams& p, const float* pts, const float* org, std::uint32_t begin,
                                     std::uint32_t end) {
  std::vector<std::uint32_t> order;
  const std::uint32_t n = end - begin;
  if (n < 4096) return order;
  std::vector<std::uint64_t> keys(n);
  parallel_range(0, n, 4096, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t k = b; k < e; ++k) {
      const std::uint32_t i = begin + k;
      const float* q = pts + 3u * std::size_t{i};
      const float* o = org + ((p.flags & UMW_RAYF_ORIGIN_ONE) ? 0u : 3u * std::size_t{i});
      float d[3] = {q[0] - o[0], q[1] - o[1], q[2] - o[2]};
      const float s = std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]);
      std::uint32_t key = 0;
      if (s > 0.f && std::isfinite(s)) {
        float u = d[0] / s, v = d[1] / s;
        if (d[2] < 0.f) {
          const float uu = (1.f - std::fabs(v)) * (u < 0.f ? -1.f : 1.f);
          v = (1.f - std::fabs(u)) * (v < 0.f ? -1.f : 1.f);
          u = uu;
        }
        const auto x = static_cast<std::uint32_t>(std::clamp((u + 1.f) * 511.5f, 0.f, 1023.f));
        const auto y = static_cast<std::uint32_t>(std::clamp((v + 1.f) * 511.5f, 0.f, 1023.f));
        for (std::uint32_t bit = 0; bit < 10; ++bit)
          key |= ((x >> bit) & 1u) << (2 * bit) | ((y >> bit) & 1u) << (2 * bit + 1);
        key |= (d[2] < 0.f ? 1u : 0u) << 20;
      }
      keys[k] = std::uint64_t{key} << 32 | i;
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  order.resize(n);
  for (std::uint32_t k = 0; k < n; ++k) order[k] = static_cast<std::uint32_t>(keys[k]);
  return order;
}

// Pass updates are collected a few dozen at a time with a write prefetch each,
// then applied: the walk runs ahead of the cache misses of the grid.
template <class Apply>
struct PassBuffer {
  static constexpr int kSize = 64;
  std::uint32_t cells[kSize];
  int n = 0;
  const std::uint32_t* base;
  Apply apply;
  PassBuffer(const std::uint32_t* b, Apply a) : base(b), apply(a) {}
  void add(std::uint32_t cell) {
    __builtin_prefetch(base + cell, 1);
    cells[n++] = cell;
    if (n == kSize) flush();
  }
  void flush() {
    for (int k = 0; k < n; ++k) apply(cells[k]);
    n = 0;
  }
};

}  // namespace

void ray_count(const CpuCall& c) {
  const auto& p = params<abi::RayParams>(c);
  const Geometry g(p);
  const float* pts = buffer<const float>(c, 0) + p.pts_off;
  const float* org = buffer<const float>(c, 1) + p.org_off;
  std::uint32_t* hits = buffer<std::uint32_t>(c, 2) + p.a_off;
  std::uint32_t* passes = buffer<std::uint32_t>(c, 3) + p.b_off;
  std::uint32_t* stats = buffer<std::uint32_t>(c, 4) + p.stats_off;
  const std::vector<std::uint32_t> order = ray_order(p, pts, org, c.begin, c.end);
  parallel_range(0, c.end - c.begin, kGrainRays, [&](std::uint32_t b, std::uint32_t e) {
    LocalStats s;
    auto add_pass = [passes](std::uint32_t cell) { atomic_add(passes[cell], 1u); };
    PassBuffer<decltype(add_pass)> buf(passes, add_pass);
    walk_rays(p, g, pts, org, order, c.begin, b, e, s, [&](std::uint32_t cell, bool hit) {
      if (hit) {
        atomic_add(hits[cell], 1u);
        ++s.c[UMW_STAT_HITS];
      } else {
        buf.add(cell);
        ++s.c[UMW_STAT_PASSES];
      }
    });
    buf.flush();
    s.flush(stats, true);
  });
}

void ray_mark(const CpuCall& c) {
  const auto& p = params<abi::RayParams>(c);
  const Geometry g(p);
  const float* pts = buffer<const float>(c, 0) + p.pts_off;
  const float* org = buffer<const float>(c, 1) + p.org_off;
  std::uint32_t* marks = buffer<std::uint32_t>(c, 2) + p.a_off;
  std::uint32_t* touched = buffer<std::uint32_t>(c, 3) + p.b_off;
  std::uint32_t* stats = buffer<std::uint32_t>(c, 4) + p.stats_off;
  const std::uint32_t scan2 = p.extra, cap = p.c_off;
  const std::vector<std::uint32_t> order = ray_order(p, pts, org, c.begin, c.end);
  parallel_range(0, c.end - c.begin, kGrainRays, [&](std::uint32_t b, std::uint32_t e) {
    LocalStats s;
    // First touches are claimed in blocks: one shared counter bumped per
    // voxel made both threads fight over its cache line (6x slower). The
    // list's order does not matter (one update per listed voxel).
    constexpr std::size_t kBlock = 1024;
    std::uint32_t pending[kBlock];
    std::size_t npending = 0;
    auto claim = [&]() {
      const std::uint32_t n = static_cast<std::uint32_t>(npending);
      const std::uint32_t slot =
          std::atomic_ref<std::uint32_t>(stats[UMW_STAT_TOUCHED]).fetch_add(n, std::memory_order_relaxed);
      const std::uint32_t fit = slot >= cap ? 0u : std::min(n, cap - slot);
      std::copy(pending, pending + fit, touched + slot);
      s.c[UMW_STAT_OVERFLOW] += n - fit;
      npending = 0;
    };
    auto mark = [&](std::uint32_t cell, std::uint32_t value) {
      if (atomic_max(marks[cell], value) >= scan2) return;  // already touched in this scan
      pending[npending++] = cell;
      if (npending == kBlock) claim();
    };
    auto mark_pass = [&](std::uint32_t cell) { mark(cell, scan2); };
    PassBuffer<decltype(mark_pass)> buf(marks, mark_pass);
    walk_rays(p, g, pts, org, order, c.begin, b, e, s, [&](std::uint32_t cell, bool hit) {
      ++s.c[hit ? UMW_STAT_HITS : UMW_STAT_PASSES];
      if (hit)
        mark(cell, scan2 + 1u);
      else
        buf.add(cell);
    });
    buf.flush();
    if (npending) claim();
    s.flush(stats, (p.flags & UMW_RAYF_STATS) != 0u);
  });
}

void ray_visits(const CpuCall& c) {
  const auto& p = params<abi::RayParams>(c);
  const Geometry g(p);
  const float* pts = buffer<const float>(c, 0) + p.pts_off;
  const float* org = buffer<const float>(c, 1) + p.org_off;
  std::uint32_t* visits = buffer<std::uint32_t>(c, 2) + p.a_off;
  std::uint32_t* info = buffer<std::uint32_t>(c, 3) + p.b_off;
  std::uint32_t* stats = buffer<std::uint32_t>(c, 4) + p.stats_off;
  const std::uint32_t max_visits = p.extra;
  parallel_range(c.begin, c.end, kGrainRays, [&](std::uint32_t b, std::uint32_t e) {
    LocalStats s;
    for (std::uint32_t i = b; i < e; ++i) {
      std::uint32_t n = 0, extra = 0;
      std::uint32_t* out = visits + std::size_t{i} * max_visits * 3u;
      Walker w;
      if (w.begin(p, g, pts, org, i)) {
        int k = 1;
        while (k == 1) {
          int v[3];
          for (int a = 0; a < 3; ++a) v[a] = abi::umw_ray_roi(&w.ray, a, g.dim[a], g.ring[a]);
          k = abi::umw_ray_step(&w.ray, g.dim[0], g.dim[1], g.dim[2]);
          const bool hit = k == 2;
          if (hit && !w.end_counts) break;
          if (n < max_visits)
            for (int a = 0; a < 3; ++a) out[3u * n + std::uint32_t(a)] = static_cast<std::uint32_t>(v[a]);
          ++n;
          ++s.c[hit ? UMW_STAT_HITS : UMW_STAT_PASSES];
          if (hit) extra |= UMW_RAY_HIT;
        }
      }
      std::uint32_t f = w.flags | extra;
      if (n > max_visits) f |= UMW_RAY_TRUNCATED;
      info[2u * i] = n;
      info[2u * i + 1u] = f;
      s.count(f);
    }
    s.flush(stats, true);
  });
}

void point_count(const CpuCall& c) {
  const auto& p = params<abi::RayParams>(c);
  const Geometry g(p);
  const float* pts = buffer<const float>(c, 0) + p.pts_off;
  std::uint32_t* hits = buffer<std::uint32_t>(c, 1) + p.a_off;
  std::uint32_t* stats = buffer<std::uint32_t>(c, 2) + p.stats_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    LocalStats s;
    for (std::uint32_t i = b; i < e; ++i) {
      const float* q = pts + 3u * std::size_t{i};
      umw_i64 gq[3] = {0, 0, 0};
      const std::uint32_t f = abi::umw_ray_quantize(q[0], q[1], q[2], p.roi_x, p.roi_y, p.roi_z, p.inv_res, gq);
      if (f) {
        s.count(f);
        continue;
      }
      const int v[3] = {abi::umw_ray_voxel(gq[0]), abi::umw_ray_voxel(gq[1]), abi::umw_ray_voxel(gq[2])};
      bool inside = true;
      for (int a = 0; a < 3; ++a) inside = inside && v[a] >= 0 && v[a] < static_cast<int>(g.dim[a]);
      if (!inside) {
        s.count(UMW_RAY_MISSED);
        continue;
      }
      s.count(0u);
      ++s.c[UMW_STAT_HITS];
      atomic_add(hits[g.index(v)], 1u);
    }
    s.flush(stats, true);
  });
}

void scan_logodds(const CpuCall& c) {
  const auto& p = params<abi::ScanLogoddsParams>(c);
  const std::uint32_t* marks = buffer<const std::uint32_t>(c, 0) + p.marks_off;
  const std::uint32_t* touched = buffer<const std::uint32_t>(c, 1) + p.touched_off;
  const std::uint32_t* stats = buffer<const std::uint32_t>(c, 2) + p.stats_off;
  float* logodds = buffer<float>(c, 3) + p.logodds_off;
  const bool overflow = stats[UMW_STAT_OVERFLOW] != 0u;
  if (overflow != (p.full != 0u)) return;  // exactly one of the two passes does the work
  // The devices' grid-stride loop of p.items invocations covers [0, limit);
  // here the first part of a launch does it all, in contiguous chunks.
  if (c.begin != 0) return;
  const std::uint32_t limit = p.full ? p.size : std::min(stats[UMW_STAT_TOUCHED], p.touched_cap);
  parallel_range(0, limit, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint32_t cell = p.full ? i : touched[i];
      const std::uint32_t m = marks[cell];
      if (m != p.scan2 && m != p.scan2 + 1u) continue;
      logodds[cell] = abi::umw_scan_logodds(logodds[cell], m == p.scan2 + 1u, p.l_occ, p.l_free, p.l_min, p.l_max);
    }
  });
}

}  // namespace umwelt::detail::cpu
