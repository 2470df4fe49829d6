// Scene assembly, the lookup grid and the pulse model.
#include "umwelt/sim/scene.hpp"

#include <algorithm>
#include <stdexcept>

namespace umwelt::sim {

namespace {
// The bounds of a convex polytope from its vertices (at most a few dozen planes, once per build).
void convex_bounds(const Convex& c, Vec3& lo, Vec3& hi) {
  lo = {kNoHit, kNoHit, kNoHit};
  hi = {-kNoHit, -kNoHit, -kNoHit};
  for (const Vec3& v : convex_vertices(c)) {
    lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
    hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
  }
}
}  // namespace

void Scene::add_convex(Convex c, std::uint32_t label, const std::vector<std::uint8_t>& face_labels) {
  Primitive p;
  p.kind = Primitive::convex;
  p.index = std::uint32_t(convex_.size());
  p.label = label;
  if (!face_labels.empty()) {
    p.per_face = true;
    for (std::size_t k = 0; k < face_labels.size() && k < p.face_labels.size(); ++k) p.face_labels[k] = face_labels[k];
  }
  Vec3 lo, hi;
  convex_bounds(c, lo, hi);
  p.xmin = lo.x, p.xmax = hi.x, p.ymin = lo.y, p.ymax = hi.y, p.zmax = hi.z;
  convex_.push_back(std::move(c));
  prims_.push_back(p);
}

void Scene::add_cylinder(Cylinder c, std::uint32_t label) {
  Primitive p;
  p.kind = Primitive::cylinder;
  p.index = std::uint32_t(cylinders_.size());
  p.label = label;
  const Vec3 e = c.p0 + c.len * c.a;
  p.xmin = std::min(c.p0.x, e.x) - c.rad, p.xmax = std::max(c.p0.x, e.x) + c.rad;
  p.ymin = std::min(c.p0.y, e.y) - c.rad, p.ymax = std::max(c.p0.y, e.y) + c.rad;
  p.zmax = std::max(c.p0.z, e.z) + c.rad;
  cylinders_.push_back(c);
  prims_.push_back(p);
}

void Scene::add_ellipsoid(Ellipsoid e, std::uint32_t label, double density, double block_probability) {
  Primitive p;
  p.kind = Primitive::ellipsoid;
  p.index = std::uint32_t(ellipsoids_.size());
  p.label = label;
  p.density = density;
  p.block_probability = block_probability;
  p.xmin = e.c.x - e.r.x, p.xmax = e.c.x + e.r.x, p.ymin = e.c.y - e.r.y, p.ymax = e.c.y + e.r.y;
  p.zmax = e.c.z + e.r.z;
  ellipsoids_.push_back(e);
  prims_.push_back(p);
}

void Scene::finish(double grid_cell) {
  if (terrain.nx < 2 || terrain.ny < 2) throw std::logic_error("Scene::finish: no terrain");
  terrain.finish();
  top_ = terrain.zmax;
  gcell_ = grid_cell;
  gx0_ = terrain.x0, gy0_ = terrain.y0;
  gnx_ = std::max(1, int(std::ceil((terrain.nx - 1) * terrain.cell / gcell_)));
  gny_ = std::max(1, int(std::ceil((terrain.ny - 1) * terrain.cell / gcell_)));
  const std::size_t cells = std::size_t(gnx_) * std::size_t(gny_);
  std::vector<std::uint32_t> count(cells + 1, 0);
  auto range = [&](const Primitive& p, int& x0, int& x1, int& y0, int& y1) {
    x0 = std::clamp(int(std::floor((p.xmin - gx0_) / gcell_)), 0, gnx_ - 1);
    x1 = std::clamp(int(std::floor((p.xmax - gx0_) / gcell_)), 0, gnx_ - 1);
    y0 = std::clamp(int(std::floor((p.ymin - gy0_) / gcell_)), 0, gny_ - 1);
    y1 = std::clamp(int(std::floor((p.ymax - gy0_) / gcell_)), 0, gny_ - 1);
  };
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    if (pass == 1) {
      cell_begin_.assign(cells + 1, 0);
      for (std::size_t c = 0; c < cells; ++c) cell_begin_[c + 1] = cell_begin_[c] + count[c];
      cell_items_.assign(cell_begin_[cells], 0);
      fill.assign(cell_begin_.begin(), cell_begin_.end() - 1);
    }
    for (std::uint32_t i = 0; i < prims_.size(); ++i) {
      const Primitive& p = prims_[i];
      if (pass == 0) top_ = std::max(top_, p.zmax);
      int x0, x1, y0, y1;
      range(p, x0, x1, y0, y1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const std::size_t c = std::size_t(y) * std::size_t(gnx_) + std::size_t(x);
          if (pass == 0) ++count[c];
          else cell_items_[fill[c]++] = i;
        }
    }
  }
  stamp_.assign(prims_.size(), 0);
  ray_id_ = 0;
}

std::uint32_t Scene::surface_at(double x, double y) const {
  const int ix = std::clamp(int(std::floor((x - terrain.x0) / terrain.cell + 0.5)), 0, terrain.nx - 1);
  const int iy = std::clamp(int(std::floor((y - terrain.y0) / terrain.cell + 0.5)), 0, terrain.ny - 1);
  return surface.empty() ? std::uint32_t(ground) : surface[std::size_t(iy) * std::size_t(terrain.nx) + std::size_t(ix)];
}

int Scene::cast(const Ray& ray, double t_max, Rng& rng, const PulseOptions& opt, Return* out) {
  // Where the ray enters the slab below the highest object, and where it meets the terrain.
  double t_top = 0;
  if (ray.o.z > top_) {
    if (ray.d.z >= 0) return 0;
    t_top = (ray.o.z - top_) / -ray.d.z;
  }
  if (t_top >= t_max) return 0;
  double t_terrain_begin = t_top;
  if (ray.o.z > terrain.zmax && ray.d.z < 0) t_terrain_begin = std::max(t_top, (ray.o.z - terrain.zmax) / -ray.d.z);
  const double t_ground = terrain.intersect(ray, t_terrain_begin, t_max, 0.05, opt.terrain_step_per_metre);
  const double t_end = std::min(t_ground, t_max);

  // Walk the grid cells the ray crosses between t_top and t_end (2-D DDA).
  if (++ray_id_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    ray_id_ = 1;
  }
  double t_solid = t_ground;
  std::uint32_t solid_label = ground;
  if (t_ground != kNoHit) {
    const Vec3 g = ray.at(t_ground);
    solid_label = surface_at(g.x, g.y);
    if (solid_label == opt.grass_label) {
      // Meadow: the pulse returns from the grass above the soil with grass_cover, else from the soil.
      if (rng.chance(opt.grass_cover) && ray.d.z < -0.1) t_solid -= rng.uniform(0.1, 1.0) * opt.grass_height / -ray.d.z;
      else solid_label = opt.soil_label;
    }
  }
  struct Porous {
    double t0, t1, next, density, block;
    std::uint32_t label;
  };
  // At most 16 porous volumes per pulse (more would be a pulse through a forest's
  // depth; it stops at a leaf long before).
  Porous porous[16];
  int n_porous = 0;
  double t_first_leaf = kNoHit;
  const Vec3 p0 = ray.at(t_top);
  const double tx_end = std::isfinite(t_end) ? t_end : t_max;
  int cx = int(std::floor((p0.x - gx0_) / gcell_)), cy = int(std::floor((p0.y - gy0_) / gcell_));
  const int sx = ray.d.x > 0 ? 1 : -1, sy = ray.d.y > 0 ? 1 : -1;
  auto boundary = [&](double o, double d, int c, int s, double g0) {
    if (std::abs(d) < 1e-15) return kNoHit;
    return ((g0 + (c + (s > 0 ? 1 : 0)) * gcell_) - o) / d;
  };
  double tnx = boundary(ray.o.x, ray.d.x, cx, sx, gx0_), tny = boundary(ray.o.y, ray.d.y, cy, sy, gy0_);
  const double dtx = std::abs(ray.d.x) < 1e-15 ? kNoHit : gcell_ / std::abs(ray.d.x);
  const double dty = std::abs(ray.d.y) < 1e-15 ? kNoHit : gcell_ / std::abs(ray.d.y);
  for (int guard = 0; guard < 100000; ++guard) {
    if (cx >= 0 && cy >= 0 && cx < gnx_ && cy < gny_) {
      const std::size_t c = std::size_t(cy) * std::size_t(gnx_) + std::size_t(cx);
      for (std::uint32_t k = cell_begin_[c]; k < cell_begin_[c + 1]; ++k) {
        const std::uint32_t i = cell_items_[k];
        if (stamp_[i] == ray_id_) continue;
        stamp_[i] = ray_id_;
        const Primitive& p = prims_[i];
        Span s;
        if (p.kind == Primitive::convex) s = intersect(convex_[p.index], ray);
        else if (p.kind == Primitive::cylinder) s = intersect(cylinders_[p.index], ray);
        else s = intersect(ellipsoids_[p.index], ray);
        if (!s.hit() || s.t0 >= t_solid) continue;
        if (p.density > 0) {
          if (n_porous < 16) {
            porous[n_porous] = {s.t0, s.t1, s.t0 + rng.exponential(p.density), p.density, p.block_probability, p.label};
            // With one echo wanted, a leaf hit inside its span ends the search as a solid would.
            if (opt.max_returns == 1 && porous[n_porous].next < s.t1) t_first_leaf = std::min(t_first_leaf, porous[n_porous].next);
            ++n_porous;
          }
        } else {
          t_solid = s.t0;
          solid_label = p.per_face && s.face >= 0 ? p.face_labels[std::size_t(s.face)] : p.label;
        }
      }
    }
    const double t_next = std::min(tnx, tny);
    if (t_next > tx_end || t_next > t_solid || t_next > t_first_leaf) break;
    if (ray.d.z > 0 && ray.o.z + t_next * ray.d.z > top_) break;  // rising above everything
    if (tnx < tny) {
      cx += sx;
      tnx += dtx;
    } else {
      cy += sy;
      tny += dty;
    }
  }

  // Echoes in range order: leaf hits (Poisson along each porous span), then the solid.
  int n = 0;
  auto echo = [&](double t, std::uint32_t label) {
    if (t > t_max) return;
    if (n > 0 && t - out[n - 1].t < opt.min_separation) return;  // merged into the previous echo
    out[n++] = {t, label};
  };
  bool stopped = false;
  while (n < opt.max_returns) {
    int best = -1;
    for (int k = 0; k < n_porous; ++k)
      if (porous[k].next < porous[k].t1 && (best < 0 || porous[k].next < porous[best].next)) best = k;
    if (best < 0 || porous[best].next >= t_solid) break;
    Porous& p = porous[best];
    echo(p.next, p.label);
    if (rng.chance(p.block)) {
      stopped = true;
      break;
    }
    p.next += rng.exponential(p.density);
  }
  if (!stopped && n < opt.max_returns && t_solid != kNoHit) echo(t_solid, solid_label);
  return n;
}

}  // namespace umwelt::sim
