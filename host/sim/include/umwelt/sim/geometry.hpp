#pragma once
// Analytic ray-primitive intersection for the simulator.
//
// Why analytic primitives rather than meshes (or Embree): every thesis scene is
// made of shapes with closed-form intersections (terrain height fields, boxes,
// prisms, cylinders, ellipsoids), so the intersections are exact, need no mesh
// import, and cost a few dozen flops each; the scene is seedable and stays
// small in memory. Embree would add a dependency and a tessellation step for
// scenes that are analytic anyway.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::sim {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(Vec3 a) { return (1.0 / norm(a)) * a; }

struct Ray {
  Vec3 o, d;  // d is unit length
  Vec3 at(double t) const { return o + t * d; }
};

inline constexpr double kNoHit = std::numeric_limits<double>::infinity();

// An interval [t0, t1] of the ray inside a solid; t0 = kNoHit when missed.
struct Span {
  double t0 = kNoHit, t1 = kNoHit;
  int face = -1;  // convex polytopes: the plane that was entered
  bool hit() const { return t0 != kNoHit; }
};

// A convex polytope as the intersection of half-spaces n.p <= d (Kay-Kajiya slabs
// generalised): boxes, and the gabled prisms of pitched roofs.
struct Convex {
  std::vector<std::array<double, 4>> planes;  // nx, ny, nz, d (outward normals)
};
UMWELT_API Span intersect(const Convex& c, const Ray& r);
// The corners of a bounded polytope: every meeting point of three planes that
// satisfies all of them (duplicates where more than three planes meet).
UMWELT_API std::vector<Vec3> convex_vertices(const Convex& c);

// A finite cylinder from p0 along unit axis a for length len, radius rad, with caps.
struct Cylinder {
  Vec3 p0, a;
  double len = 0, rad = 0;
};
UMWELT_API Span intersect(const Cylinder& c, const Ray& r);

// An axis-aligned ellipsoid.
struct Ellipsoid {
  Vec3 c, r;
};
UMWELT_API Span intersect(const Ellipsoid& e, const Ray& r);

// An oriented box: centre, half sizes, yaw about z.
UMWELT_API Convex make_box(Vec3 centre, Vec3 half, double yaw);
// A house's gabled roof: the prism over the footprint (centre, half sizes in x/y of
// the footprint frame, yaw), from z0 up to the ridge at z0 + rise, ridge along x.
// Faces 0, 1 are the roof slopes, 2, 3 the gable ends, 4 the bottom.
UMWELT_API Convex make_gable(Vec3 centre_bottom, double half_x, double half_y, double rise, double yaw);

// A height field on a regular grid, bilinear between samples.
struct UMWELT_API HeightField {
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<float> h;
  double zmin = 0, zmax = 0;
  double gradient_bound = 0;  // max |grad h| of the bilinear surface
  // The same bound per block of kBlock x kBlock cells, taken over the block and its
  // eight neighbours: a step that moves at most one block sideways stays inside them.
  static constexpr int kBlock = 16;
  int bnx = 0, bny = 0;
  std::vector<float> block_gradient;
  // Fills zmin, zmax and the gradient bounds from h.
  void finish();
  double height(double x, double y) const;
  // First t in [t_begin, t_end] where the ray goes below the surface: marching in
  // steps that cannot jump over the surface (gap / the largest closing rate the
  // slope allows), at least `step` + `step_per_metre` * t, then regula falsi to 1e-5 m.
  // step_per_metre > 0 lets far, grazing rays (a camera's) skip features thinner
  // than their footprint instead of creeping up to the surface. kNoHit if none.
  double intersect(const Ray& r, double t_begin, double t_end, double step, double step_per_metre = 0) const;
};

}  // namespace umwelt::sim
