#pragma once
// A scene of analytic primitives over a height-field terrain, and the lidar
// pulse model that casts rays into it (multiple returns through porous volumes).
#include <cstdint>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/sim/geometry.hpp"
#include "umwelt/sim/labels.hpp"
#include "umwelt/sim/random.hpp"

namespace umwelt::sim {

// Solid primitives stop a pulse. Porous ones (canopies, shrubs) are clouds of
// leaves: along the ray, leaf hits follow a Poisson process of rate `density`
// (1/m); each hit returns an echo, and stops the pulse with `block_probability`.
struct Primitive {
  enum Kind : std::uint8_t { convex, cylinder, ellipsoid };
  Kind kind = convex;
  std::uint32_t index = 0;  // into the scene's list of that kind
  std::uint32_t label = ground;
  std::array<std::uint8_t, 8> face_labels{};  // convex: label per plane (when per_face)
  bool per_face = false;
  double density = 0;  // 0: solid
  double block_probability = 0;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0, zmax = 0;  // bounds
};

struct PulseOptions {
  int max_returns = 5;
  double min_separation = 1.0;  // m: echoes closer than this merge (the earlier one is kept)
  double grass_cover = 0.8;     // chance that a pulse onto a meadow returns from the grass
  double grass_height = 0.3;    // m
  std::uint32_t grass_label = low_vegetation;  // the surface class that is grass over soil
  std::uint32_t soil_label = ground;           // what a pulse through the grass returns from
  double terrain_step_per_metre = 0;           // see HeightField::intersect
};

struct Return {
  double t;
  std::uint32_t label;
};

class UMWELT_API Scene {
 public:
  HeightField terrain;
  // The terrain's surface class per height-field sample (ground, paved or
  // low_vegetation for meadows).
  std::vector<std::uint8_t> surface;

  void add_convex(Convex c, std::uint32_t label, const std::vector<std::uint8_t>& face_labels = {});
  void add_cylinder(Cylinder c, std::uint32_t label);
  void add_ellipsoid(Ellipsoid e, std::uint32_t label, double density = 0, double block_probability = 0);
  // Builds the lookup grid; call after the last add and after `terrain` is filled.
  void finish(double grid_cell = 4.0);

  std::uint32_t surface_at(double x, double y) const;
  std::size_t primitive_count() const { return prims_.size(); }

  // Casts one pulse up to range t_max; writes up to options.max_returns returns
  // in range order, returns their count. Uses `rng` for the porous process, so the
  // same seed gives the same returns. Not thread-safe (a per-scene visit stamp).
  int cast(const Ray& ray, double t_max, Rng& rng, const PulseOptions& options, Return* out);

 private:
  void bound(Primitive& p);
  std::vector<Primitive> prims_;
  std::vector<Convex> convex_;
  std::vector<Cylinder> cylinders_;
  std::vector<Ellipsoid> ellipsoids_;
  double top_ = 0;  // highest z of anything
  // Grid of primitive indices over the terrain's extent (CSR).
  double gx0_ = 0, gy0_ = 0, gcell_ = 4;
  int gnx_ = 0, gny_ = 0;
  std::vector<std::uint32_t> cell_begin_, cell_items_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t ray_id_ = 0;
};

}  // namespace umwelt::sim
