// Ray-primitive intersections (see geometry.hpp for why these are analytic).
#include "umwelt/sim/geometry.hpp"

#include <algorithm>

namespace umwelt::sim {

Span intersect(const Convex& c, const Ray& r) {
  double t0 = -kNoHit, t1 = kNoHit;
  int face = -1;
  for (std::size_t k = 0; k < c.planes.size(); ++k) {
    const auto& p = c.planes[k];
    const double denom = p[0] * r.d.x + p[1] * r.d.y + p[2] * r.d.z;
    const double dist = p[3] - (p[0] * r.o.x + p[1] * r.o.y + p[2] * r.o.z);
    if (std::abs(denom) < 1e-15) {
      if (dist < 0) return {};  // parallel and outside
      continue;
    }
    const double t = dist / denom;
    if (denom < 0) {
      if (t > t0) {
        t0 = t;
        face = int(k);
      }
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return {};
  }
  if (t1 < 0 || face < 0) return {};
  return {std::max(t0, 0.0), t1, face};
}

std::vector<Vec3> convex_vertices(const Convex& c) {
  std::vector<Vec3> out;
  const auto& p = c.planes;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const Vec3 a{p[i][0], p[i][1], p[i][2]}, b{p[j][0], p[j][1], p[j][2]}, e{p[k][0], p[k][1], p[k][2]};
        const double det = dot(a, cross(b, e));
        if (std::abs(det) < 1e-12) continue;
        const Vec3 v = (1.0 / det) * (p[i][3] * cross(b, e) + p[j][3] * cross(e, a) + p[k][3] * cross(a, b));
        bool inside = true;
        for (const auto& q : p) inside = inside && q[0] * v.x + q[1] * v.y + q[2] * v.z <= q[3] + 1e-9;
        if (inside) out.push_back(v);
      }
  return out;
}

Span intersect(const Cylinder& c, const Ray& r) {
  const Vec3 w = r.o - c.p0;
  const double da = dot(r.d, c.a), wa = dot(w, c.a);
  const Vec3 dp = r.d - da * c.a, wp = w - wa * c.a;
  double lo = kNoHit, hi = -kNoHit;
  auto take = [&](double t) {
    if (t < 0) return;
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  };
  const double A = dot(dp, dp), B = 2 * dot(dp, wp), C = dot(wp, wp) - c.rad * c.rad;
  if (A > 1e-18) {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      for (double t : {(-B - s) / (2 * A), (-B + s) / (2 * A)}) {
        const double axial = wa + t * da;
        if (axial >= 0 && axial <= c.len) take(t);
      }
    }
  }
  if (std::abs(da) > 1e-15)
    for (double end : {0.0, c.len}) {
      const double t = (end - wa) / da;
      const Vec3 q = wp + t * dp;
      if (dot(q, q) <= c.rad * c.rad) take(t);
    }
  if (lo == kNoHit) return {};
  return {lo, hi, 0};
}

Span intersect(const Ellipsoid& e, const Ray& r) {
  const Vec3 o{(r.o.x - e.c.x) / e.r.x, (r.o.y - e.c.y) / e.r.y, (r.o.z - e.c.z) / e.r.z};
  const Vec3 d{r.d.x / e.r.x, r.d.y / e.r.y, r.d.z / e.r.z};
  const double a = dot(d, d), b = 2 * dot(o, d), c = dot(o, o) - 1;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return {};
  const double s = std::sqrt(disc);
  const double t0 = (-b - s) / (2 * a), t1 = (-b + s) / (2 * a);
  if (t1 < 0) return {};
  return {std::max(t0, 0.0), t1, 0};
}

Convex make_box(Vec3 c, Vec3 h, double yaw) {
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  const Vec3 u{cs, sn, 0}, v{-sn, cs, 0};
  Convex b;
  b.planes = {{u.x, u.y, 0, dot(u, c) + h.x},   {-u.x, -u.y, 0, -dot(u, c) + h.x},
              {v.x, v.y, 0, dot(v, c) + h.y},   {-v.x, -v.y, 0, -dot(v, c) + h.y},
              {0, 0, 1, c.z + h.z},             {0, 0, -1, -(c.z - h.z)}};
  return b;
}

Convex make_gable(Vec3 c, double hx, double hy, double rise, double yaw) {
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  const Vec3 u{cs, sn, 0}, v{-sn, cs, 0}, z{0, 0, 1};
  Convex g;
  for (double side : {1.0, -1.0}) {
    const Vec3 n = normalized(rise * side * v + hy * z);
    const Vec3 eave = c + (side * hy) * v;
    g.planes.push_back({n.x, n.y, n.z, dot(n, eave)});
  }
  g.planes.push_back({u.x, u.y, 0, dot(u, c) + hx});
  g.planes.push_back({-u.x, -u.y, 0, -dot(u, c) + hx});
  g.planes.push_back({0, 0, -1, -c.z});
  return g;
}

double HeightField::height(double x, double y) const {
  double fx = std::clamp((x - x0) / cell, 0.0, double(nx - 1));
  double fy = std::clamp((y - y0) / cell, 0.0, double(ny - 1));
  const int ix = std::min(int(fx), nx - 2), iy = std::min(int(fy), ny - 2);
  fx -= ix;
  fy -= iy;
  const float* p = &h[std::size_t(iy) * std::size_t(nx) + std::size_t(ix)];
  const double a = p[0] + (p[1] - p[0]) * fx;
  const double b = p[nx] + (p[nx + 1] - p[nx]) * fx;
  return a + (b - a) * fy;
}

void HeightField::finish() {
  zmin = *std::min_element(h.begin(), h.end());
  zmax = *std::max_element(h.begin(), h.end());
  bnx = (nx + kBlock - 1) / kBlock, bny = (ny + kBlock - 1) / kBlock;
  std::vector<float> own(std::size_t(bnx) * std::size_t(bny), 0.f);
  double d = 0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      // An edge between two samples bounds the slope of the (up to two) cells it borders;
      // each cell counts in the block of its lower corner.
      const std::size_t i = std::size_t(y) * std::size_t(nx) + std::size_t(x);
      auto count = [&](int cx, int cy, float m) {
        float& b = own[std::size_t(cy / kBlock) * std::size_t(bnx) + std::size_t(cx / kBlock)];
        b = std::max(b, m);
        d = std::max(d, double(m));
      };
      if (x + 1 < nx) {
        const float m = std::abs(h[i + 1] - h[i]);
        count(x, y, m);
        if (y > 0) count(x, y - 1, m);
      }
      if (y + 1 < ny) {
        const float m = std::abs(h[i + std::size_t(nx)] - h[i]);
        count(x, y, m);
        if (x > 0) count(x - 1, y, m);
      }
    }
  gradient_bound = std::sqrt(2.0) * d / cell;
  block_gradient.assign(own.size(), 0.f);
  for (int by = 0; by < bny; ++by)
    for (int bx = 0; bx < bnx; ++bx) {
      float m = 0;
      for (int j = std::max(0, by - 1); j <= std::min(bny - 1, by + 1); ++j)
        for (int i = std::max(0, bx - 1); i <= std::min(bnx - 1, bx + 1); ++i)
          m = std::max(m, own[std::size_t(j) * std::size_t(bnx) + std::size_t(i)]);
      // sqrt 2: the gradient of a bilinear cell, at most each axis's largest edge difference.
      block_gradient[std::size_t(by) * std::size_t(bnx) + std::size_t(bx)] = float(std::sqrt(2.0) * m / cell) * 1.0001f;
    }
}

double HeightField::intersect(const Ray& r, double t_begin, double t_end, double step, double step_per_metre) const {
  // The slope bounds how fast the gap to the surface can close, so a step of
  // gap / closing-rate cannot jump over the surface. The bound is the local one
  // (per block and its neighbours), and a step moves at most one block sideways.
  const double hxy = std::hypot(r.d.x, r.d.y), down = std::max(0.0, -r.d.z);
  const double max_side_step = hxy > 1e-12 ? kBlock * cell / hxy : kNoHit;
  double t = t_begin;
  Vec3 p = r.at(t);
  double f = p.z - height(p.x, p.y);
  if (f <= 0) return t;
  while (t < t_end) {
    if (r.d.z >= 0 && p.z > zmax) return kNoHit;  // rising above everything
    const int bx = std::clamp(int((p.x - x0) / cell) / kBlock, 0, bnx - 1);
    const int by = std::clamp(int((p.y - y0) / cell) / kBlock, 0, bny - 1);
    const double closing = down + block_gradient[std::size_t(by) * std::size_t(bnx) + std::size_t(bx)] * hxy;
    const double min_step = step + step_per_metre * t;
    const double dt = std::min(max_side_step, std::max(min_step, closing > 0 ? f / closing : max_side_step));
    const double tn = std::min(t + dt, t_end);
    p = r.at(tn);
    const double fn = p.z - height(p.x, p.y);
    if (fn <= 0) {
      // The crossing is bracketed: refine by regula falsi with the Illinois fix
      // (a few height look-ups on a bilinear surface), falling back to bisection.
      double a = t, b = tn, fa = f, fb = fn;
      int side = 0;
      for (int it = 0; it < 60 && b - a > 1e-5; ++it) {
        double m = fa - fb > 0 ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
        if (!(m > a && m < b) || it % 8 == 7) m = 0.5 * (a + b);
        const Vec3 q = r.at(m);
        const double fm = q.z - height(q.x, q.y);
        if (std::abs(fm) < 1e-7) return m;
        if (fm > 0) {
          a = m, fa = fm;
          if (side == 1) fb *= 0.5;
          side = 1;
        } else {
          b = m, fb = fm;
          if (side == -1) fa *= 0.5;
          side = -1;
        }
      }
      return b;
    }
    t = tn;
    f = fn;
  }
  return kNoHit;
}

}  // namespace umwelt::sim
