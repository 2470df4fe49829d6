// Landing-zone patches (thesis ch. 4.4.1, Table 4.1) with the obstacle catalogue of
// 4.4.2, and the landing area of Fig. 4.15 with its ground truth.
#include "umwelt/sim/lz.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/sim/picture.hpp"
#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
float f32(double v) { return static_cast<float>(v); }

// ---- The obstacle catalogue ---------------------------------------------------------

// A model in its own frame: the base centre at the origin, z up; parts may reach a
// little below z = 0 so that the model sits in an uneven ground without a gap.
struct Shape {
  std::vector<Convex> convex;
  std::vector<Cylinder> cylinders;
};

struct Entry {
  LzObstacleModel model;
  Shape shape;
};

Convex translated(Convex c, Vec3 t) {
  for (auto& p : c.planes) p[3] += p[0] * t.x + p[1] * t.y + p[2] * t.z;
  return c;
}

// Height (top z) and `across` (twice the largest horizontal distance from the origin)
// from the parts' corners: polytope vertices and points on the cylinders' cap rims.
void measure(const Shape& s, double& height, double& across) {
  double top = -kNoHit, reach = 0;
  auto take = [&](Vec3 v) {
    top = std::max(top, v.z);
    reach = std::max(reach, std::hypot(v.x, v.y));
  };
  for (const Convex& c : s.convex)
    for (const Vec3& v : convex_vertices(c)) take(v);
  for (const Cylinder& c : s.cylinders) {
    const Vec3 u = normalized(std::abs(c.a.z) < 0.9 ? cross(c.a, {0, 0, 1}) : cross(c.a, {1, 0, 0}));
    const Vec3 w = cross(c.a, u);
    for (int k = 0; k < 64; ++k) {
      const double t = 2 * kPi * k / 64;
      const Vec3 rim = c.rad * std::cos(t) * u + c.rad * std::sin(t) * w;
      take(c.p0 + rim);
      take(c.p0 + c.len * c.a + rim);
    }
  }
  height = top;
  across = 2 * reach;
}

// A rock: the intersection of 18 tangent half-spaces of an ellipsoid (semi-axes a, b
// and 1.15 x height, its centre below the ground), each pulled in by up to 18 %, so
// faceted and irregular; cut 6 cm below the ground; shifted so that its top is
// `height` above the base and its footprint is centred.
Shape make_rock(double height, double a, double b, std::uint64_t seed) {
  constexpr double skirt = 0.06;
  Shape s;
  for (int attempt = 0; attempt < 20; ++attempt) {
    Rng rng(seed);
    const double c = 1.15 * height, zc = height - c;
    Convex cv;
    for (int k = 0; k < 18; ++k) {
      const double nz = 1 - 2 * (k + 0.5) / 18 + rng.uniform(-0.05, 0.05);
      const double phi = k * 2.399963 + rng.uniform(-0.3, 0.3), r = std::sqrt(std::max(0.0, 1 - nz * nz));
      const Vec3 n = normalized({r * std::cos(phi), r * std::sin(phi), nz});
      const double support = std::sqrt(a * a * n.x * n.x + b * b * n.y * n.y + c * c * n.z * n.z);
      cv.planes.push_back({n.x, n.y, n.z, n.z * zc + support * rng.uniform(0.82, 1.0)});
    }
    cv.planes.push_back({0, 0, -1, skirt});
    double top = -kNoHit;
    for (const Vec3& v : convex_vertices(cv)) top = std::max(top, v.z);
    cv = translated(cv, {0, 0, height - top});
    cv.planes.back()[3] = skirt;
    double x0 = kNoHit, x1 = -kNoHit, y0 = kNoHit, y1 = -kNoHit;
    for (const Vec3& v : convex_vertices(cv))
      x0 = std::min(x0, v.x), x1 = std::max(x1, v.x), y0 = std::min(y0, v.y), y1 = std::max(y1, v.y);
    cv = translated(cv, {-(x0 + x1) / 2, -(y0 + y1) / 2, 0});
    s.convex = {cv};
    double h, across;
    measure(s, h, across);
    if (across <= 0.48) return s;
    a *= 0.95, b *= 0.95;  // too wide: the same facets on a narrower ellipsoid
  }
  return s;
}

// A tire: a torus (ring radius R, tube radius r) as a ring of 16 cylinders along the
// chords, each lengthened by r tan(pi/16) so the joints close; lying flat or standing
// upright (its ring in the x-z plane), 1 cm in the ground.
Shape make_tire(double R, double r, bool standing) {
  constexpr int n = 16;
  const double sink = 0.01, extend = r * std::tan(kPi / n);
  const Vec3 centre{0, 0, (standing ? R + r : r) - sink};
  auto on_ring = [&](int k) {
    const double t = 2 * kPi * k / n;
    return standing ? centre + Vec3{R * std::cos(t), 0, R * std::sin(t)} : centre + Vec3{R * std::cos(t), R * std::sin(t), 0};
  };
  Shape s;
  for (int k = 0; k < n; ++k) {
    const Vec3 p = on_ring(k), q = on_ring(k + 1), a = normalized(q - p);
    s.cylinders.push_back({p - extend * a, a, norm(q - p) + 2 * extend, r});
  }
  return s;
}

// A cinder block, 0.39 x 0.19 x 0.19 m with two square holes through it (walls and
// webs 3 cm): a union of five boxes. Lying, the holes are vertical; standing on its
// end (0.39 m high), they run along y.
Shape make_block(bool standing) {
  constexpr double L = 0.39, W = 0.19, t = 0.03, sink = 0.01;
  Shape s;
  auto box = [&](Vec3 lo, Vec3 hi) {  // in the lying block's frame (x long, z up), then turned if standing
    if (standing) {  // (x, y, z) -> (z - L/2 centred, y, x + L/2): the long axis up
      lo = {lo.z - W / 2, lo.y, lo.x + L / 2}, hi = {hi.z - W / 2, hi.y, hi.x + L / 2};
    }
    if (lo.z <= 0) lo.z = -sink;  // the parts on the ground reach into it
    const Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    s.convex.push_back(make_box(c, h, 0));
  };
  // Long walls at y = +-(W/2 - t/2), webs at both ends and in the middle.
  box({-L / 2, -W / 2, 0}, {L / 2, -W / 2 + t, W});
  box({-L / 2, W / 2 - t, 0}, {L / 2, W / 2, W});
  for (double x : {-L / 2, -t / 2, L / 2 - t}) box({x, -W / 2 + t, 0}, {x + t, W / 2 - t, W});
  return s;
}

std::vector<Entry> build_catalogue() {
  std::vector<Entry> c;
  auto add = [&](LzPatchParams::Obstacle kind, const char* name, bool validation, Shape s) {
    double h, across;
    measure(s, h, across);
    c.push_back({{kind, name, h, across, validation}, std::move(s)});
  };
  // Rocks 0-6 train, 7-10 validate; heights spread over 0.15-0.40 m in both sets.
  const double rocks[11][3] = {{0.16, 0.20, 0.14}, {0.20, 0.16, 0.15}, {0.24, 0.22, 0.13}, {0.28, 0.18, 0.16},
                               {0.32, 0.21, 0.19}, {0.36, 0.17, 0.12}, {0.39, 0.20, 0.18}, {0.18, 0.21, 0.17},
                               {0.26, 0.15, 0.14}, {0.33, 0.22, 0.15}, {0.38, 0.19, 0.17}};
  for (int k = 0; k < 11; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "rock_%02d", k);
    add(LzPatchParams::rock, name, k >= 7, make_rock(rocks[k][0], rocks[k][1], rocks[k][2], mix_seed(0x70c4, std::uint64_t(k))));
  }
  add(LzPatchParams::tire, "tire_a", false, make_tire(0.155, 0.085, false));  // lying flat, 0.16 m high
  add(LzPatchParams::tire, "tire_b", true, make_tire(0.13, 0.06, true));     // standing, 0.37 m high
  add(LzPatchParams::cinder_block, "block_a", false, make_block(false));     // lying, 0.19 m high
  add(LzPatchParams::cinder_block, "block_b", true, make_block(true));       // on its end, 0.39 m high
  // The original 0.15 m cube, 0.15 m above the ground (1 cm more below).
  add(LzPatchParams::box, "box", false, Shape{{make_box({0, 0, 0.07}, {0.075, 0.075, 0.08}, 0)}, {}});
  return c;
}

const std::vector<Entry>& catalogue() {
  static const std::vector<Entry> c = build_catalogue();
  return c;
}

// ---- Ground and grass, shared by the patches and the area ---------------------------

// A height field of value noise in +/- amplitude over [lo, hi]^2, 5 cm samples.
void make_ground(HeightField& hf, double lo, double hi, double amplitude, std::uint64_t seed) {
  hf.cell = 0.05;
  hf.x0 = hf.y0 = lo;
  hf.nx = hf.ny = int(std::ceil((hi - lo) / hf.cell)) + 1;
  hf.h.resize(std::size_t(hf.nx) * std::size_t(hf.ny));
  const std::uint64_t ns = mix_seed(seed, 0x6e);
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) {
      const double x = hf.x0 + i * hf.cell, y = hf.y0 + j * hf.cell;
      const double n = 0.65 * value_noise(ns, x / 0.6, y / 0.6) + 0.35 * value_noise(ns + 1, x / 0.2, y / 0.2);
      hf.h[std::size_t(j) * std::size_t(hf.nx) + std::size_t(i)] = float(amplitude * n);
    }
  hf.finish();
}

// Grass: a homogeneous Poisson process of thin slanted cylinders over [lo, hi]^2.
void add_grass(Scene& sc, double lo, double hi, double blades_per_m2, double width, double height,
               const LzConfig& cfg, Rng& rng) {
  const double side = hi - lo;
  const std::uint64_t blades = rng.poisson(blades_per_m2 * side * side);
  const double incl_sigma = cfg.inclination_sigma_deg * kPi / 180;
  for (std::uint64_t b = 0; b < blades; ++b) {
    const double x = rng.uniform(lo, hi), y = rng.uniform(lo, hi);
    const double h = std::max(0.02, rng.normal(height, cfg.height_spread * height));
    const double incl = std::min(std::abs(rng.normal(0, incl_sigma)), 1.2), az = rng.uniform(0, 2 * kPi);
    const Vec3 axis{std::sin(incl) * std::cos(az), std::sin(incl) * std::sin(az), std::cos(incl)};
    sc.add_cylinder({{x, y, sc.terrain.height(x, y) - 0.01}, axis, h / axis.z + 0.01, width / 2}, low_vegetation);
  }
}

// One lidar return into a cloud (the same fields for patches and the area).
void push_point(io::PointCloud& pc, Vec3 q, Vec3 o, double r, std::uint32_t label, double t, Rng& rng) {
  pc.x.push_back(f32(q.x)), pc.y.push_back(f32(q.y)), pc.z.push_back(f32(q.z));
  pc.origin_x.push_back(f32(o.x)), pc.origin_y.push_back(f32(o.y)), pc.origin_z.push_back(f32(o.z));
  pc.range.push_back(f32(r));
  pc.intensity.push_back(std::clamp(kReflectance[label] * float(1 + 0.08 * rng.normal()), 0.0f, 1.0f));
  pc.return_number.push_back(1), pc.num_returns.push_back(1);
  pc.timestamp.push_back(t);
  pc.label.push_back(label);
}

const char* model_name(const LzPatchParams& p) {
  if (p.obstacle == LzPatchParams::none) return "none";
  if (p.obstacle_model >= 0 && std::size_t(p.obstacle_model) < catalogue().size())
    return catalogue()[std::size_t(p.obstacle_model)].model.name.c_str();
  return lz_obstacle_kind_name(p.obstacle);
}
}  // namespace

const std::vector<LzObstacleModel>& lz_obstacle_models() {
  static const std::vector<LzObstacleModel> m = [] {
    std::vector<LzObstacleModel> v;
    for (const Entry& e : catalogue()) v.push_back(e.model);
    return v;
  }();
  return m;
}

const char* lz_obstacle_kind_name(LzPatchParams::Obstacle kind) {
  switch (kind) {
    case LzPatchParams::box: return "box";
    case LzPatchParams::rock: return "rock";
    case LzPatchParams::tire: return "tire";
    case LzPatchParams::cinder_block: return "cinder_block";
    default: return "none";
  }
}

const char* lz_split_name(LzSplit s) { return s == LzSplit::train ? "train" : s == LzSplit::validation ? "validation" : "all"; }

std::vector<int> lz_split_models(LzSplit split) {
  std::vector<int> out;
  for (std::size_t i = 0; i < catalogue().size(); ++i)
    if (split == LzSplit::all || catalogue()[i].model.validation == (split == LzSplit::validation)) out.push_back(int(i));
  return out;
}

void add_lz_obstacle(Scene& sc, int model, const Vec3& base, double yaw) {
  if (model < 0 || std::size_t(model) >= catalogue().size())
    throw Error(ErrorCode::invalid_argument, "lz obstacle: model " + std::to_string(model) + " is not in the catalogue (0.." +
                                                 std::to_string(catalogue().size() - 1) + ")");
  const Shape& s = catalogue()[std::size_t(model)].shape;
  const double cs = std::cos(yaw), sn = std::sin(yaw);
  auto turn = [&](Vec3 v) { return Vec3{cs * v.x - sn * v.y, sn * v.x + cs * v.y, v.z}; };
  for (const Convex& c : s.convex) {
    Convex w;
    for (const auto& p : c.planes) {
      const Vec3 n = turn({p[0], p[1], p[2]});
      w.planes.push_back({n.x, n.y, n.z, p[3] + dot(n, base)});
    }
    sc.add_convex(std::move(w), obstacle);
  }
  for (const Cylinder& c : s.cylinders) sc.add_cylinder({turn(c.p0) + base, turn(c.a), c.len, c.rad}, obstacle);
}

std::string LzPatch::tag() const {
  char b[240];
  std::snprintf(b, sizeof b, "%s;%s;model=%s;blades=%g;res_deg=%g;width_m=%g;height_m=%g;sensor_x=%g;sensor_z=%g",
                safe ? "safe" : "unsafe", lz_obstacle_kind_name(params.obstacle), model_name(params),
                params.blades_per_m2, params.resolution_deg, params.blade_width, params.blade_height, params.sensor_x,
                params.sensor_height);
  return b;
}

LzPatchParams lz_sweep(std::size_t i, std::uint64_t seed, LzSplit split) {
  static const double res[] = {0.05, 0.1, 0.2, 0.41}, width[] = {0.003, 0.005, 0.008}, height[] = {0.1, 0.2, 0.3};
  static const double sx[] = {-5.0, -10.0}, sz[] = {4.0, 8.0};
  // 1031 is prime and coprime with 2592 = 2^5 3^4, so this visits every combination.
  std::size_t c = (i / 2) * 1031 % 2592;
  LzPatchParams p;
  p.blades_per_m2 = 100.0 * double(c % 18 + 1), c /= 18;
  p.resolution_deg = res[c % 4], c /= 4;
  p.blade_width = width[c % 3], c /= 3;
  p.blade_height = height[c % 3], c /= 3;
  p.sensor_x = sx[c % 2], c /= 2;
  p.sensor_height = sz[c % 2];
  if (i % 2 == 1) {
    const std::vector<int> models = lz_split_models(split);
    p.obstacle_model = models[Rng(mix_seed(seed, 0x0b57ull + i)).below(models.size())];
    p.obstacle = catalogue()[std::size_t(p.obstacle_model)].model.kind;
  }
  return p;
}

LzPatch simulate_lz_patch(const LzConfig& cfg, const LzPatchParams& prm, std::uint64_t seed, double t0) {
  if (prm.obstacle_model >= 0) {
    if (std::size_t(prm.obstacle_model) >= catalogue().size())
      throw Error(ErrorCode::invalid_argument, "lz patch: obstacle_model " + std::to_string(prm.obstacle_model) +
                                                   " is not in the catalogue of " + std::to_string(catalogue().size()));
    if (catalogue()[std::size_t(prm.obstacle_model)].model.kind != prm.obstacle)
      throw Error(ErrorCode::invalid_argument, std::string("lz patch: obstacle_model ") + model_name(prm) + " is a " +
                                                   lz_obstacle_kind_name(catalogue()[std::size_t(prm.obstacle_model)].model.kind) +
                                                   ", not a " + lz_obstacle_kind_name(prm.obstacle));
  } else if (prm.obstacle == LzPatchParams::tire || prm.obstacle == LzPatchParams::cinder_block) {
    throw Error(ErrorCode::invalid_argument,
                std::string("lz patch: a ") + lz_obstacle_kind_name(prm.obstacle) + " needs an obstacle_model");
  }
  Rng rng(mix_seed(seed, 0x12));
  const double half = cfg.patch_size / 2, margin = 0.6;
  Scene sc;
  HeightField& hf = sc.terrain;
  make_ground(hf, -half - margin, half + margin, cfg.ground_amplitude, seed);
  add_grass(sc, -half - margin, half + margin, prm.blades_per_m2, prm.blade_width, prm.blade_height, cfg, rng);
  LzPatch out;
  // The obstacle, somewhere inside the patch.
  if (prm.obstacle != LzPatchParams::none) {
    const double reach = cfg.obstacle_reach > 0 ? std::min(cfg.obstacle_reach, half) : half - 0.3;
    const double x = rng.uniform(-reach, reach), y = rng.uniform(-reach, reach);
    const double g = hf.height(x, y);
    if (prm.obstacle_model >= 0) {
      out.obstacle_yaw = rng.uniform(0, 2 * kPi);
      add_lz_obstacle(sc, prm.obstacle_model, {x, y, g}, out.obstacle_yaw);
    } else if (prm.obstacle == LzPatchParams::box) {
      const double s = cfg.box_size / 2;
      out.obstacle_yaw = rng.uniform(0, kPi);
      sc.add_convex(make_box({x, y, g + s - 0.01}, {s, s, s}, out.obstacle_yaw), obstacle);
    } else {
      const double height = rng.uniform(cfg.rock_min, cfg.rock_max), rz = height * 1.3;
      sc.add_ellipsoid({{x, y, g + height - rz}, {height * rng.uniform(0.9, 1.5), height * rng.uniform(0.9, 1.5), rz}},
                       obstacle);
    }
  }
  sc.finish(0.1);

  // The nodding line scanner: lines across y at angular resolution `res`, the nod
  // sweeping the depression angle over the patch, back and forth, until the
  // density is reached over the patch.
  out.params = prm;
  out.safe = prm.obstacle == LzPatchParams::none;
  io::PointCloud& pc = out.cloud;
  const double res = prm.resolution_deg * kPi / 180;
  const double near = std::abs(-half - prm.sensor_x), far = std::abs(half - prm.sensor_x);
  const double el0 = std::atan2(prm.sensor_height, far) - 0.02, el1 = std::atan2(prm.sensor_height, near) + 0.02;
  const double az = std::atan2(half, near) + 0.02;
  const int per_line = int(std::ceil(2 * az / res));
  const std::size_t target = std::size_t(std::ceil(cfg.target_density * cfg.patch_size * cfg.patch_size));
  // Lines at the angular resolution, but at least ~4 sweeps to the target, so the
  // whole patch is covered even at the finest resolution (the nod is faster then).
  const double range = std::hypot(prm.sensor_height, prm.sensor_x);
  const double points_per_line = cfg.patch_size / (range * res);
  const int lines_per_sweep =
      std::max(8, std::min(int(std::ceil((el1 - el0) / res)), int(double(target) / (4 * points_per_line))));
  Vec3 o{prm.sensor_x, 0, prm.sensor_height};
  const double line_dt = per_line / cfg.pulse_rate;
  PulseOptions po;
  po.max_returns = 1;
  Return ret[2];
  std::uint64_t pulse = 0;  // time = t0 + pulse / rate (no drift from repeated sums)
  double t = t0;
  std::size_t inside = 0;
  for (int line = 0; inside < target; ++line) {
    if (line > 200000) throw Error(ErrorCode::invalid_argument, "lz patch: the scanner does not reach the patch");
    // Successive sweeps are offset by a fraction of a line so they interleave.
    const int sweep = line / lines_per_sweep, k = line % lines_per_sweep;
    const double f = (k + std::fmod(sweep * 0.618034, 1.0)) / lines_per_sweep;
    const double el = sweep % 2 == 0 ? el0 + f * (el1 - el0) : el1 - f * (el1 - el0);
    out.poses.push_back({t, o.x, o.y, o.z, 0, 0, 0, 1});  // the sensor frame is the world's (no rotation)
    for (int p = 0; p < per_line; ++p, t = t0 + double(++pulse) / cfg.pulse_rate) {
      const double a = -az + (p + 0.5) * res;
      const Ray ray{o, {std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), -std::sin(el)}};
      if (sc.cast(ray, 100, rng, po, ret) == 0) continue;
      const double r = ret[0].t + rng.normal(0, cfg.range_noise_sigma);
      const Vec3 q = ray.at(r);
      if (std::abs(q.x) > half || std::abs(q.y) > half) continue;
      ++inside;
      push_point(pc, q, o, r, ret[0].label, t, rng);
    }
    // The mount's pose drifts: a Gaussian random walk of sigma walk_sigma per sqrt(s).
    const double s = cfg.walk_sigma * std::sqrt(line_dt);
    o = o + Vec3{rng.normal(0, s), rng.normal(0, s), rng.normal(0, s)};
  }
  return out;
}

io::Calibration lz_calibration(const LzConfig& c) {
  io::Calibration cal;
  cal.sensor = "nodding line lidar (simulated, landing-zone patches)";
  cal.parameters = {{"patch_size_m", c.patch_size},       {"target_density_per_m2", c.target_density},
                    {"range_noise_sigma_m", c.range_noise_sigma}, {"walk_sigma_m_per_sqrt_s", c.walk_sigma},
                    {"pulse_rate_hz", c.pulse_rate},      {"ground_amplitude_m", c.ground_amplitude}};
  cal.label_names.assign(kLabelNames.begin(), kLabelNames.end());
  return cal;
}

// ---- The landing area ---------------------------------------------------------------

int LzAreaTruth::patches() const { return patch > 0 ? int(std::floor(size / patch + 1e-9)) : 0; }

bool LzAreaTruth::patch_safe(int i, int j) const {
  const int n = patches();
  if (i < 0 || j < 0 || i >= n || j >= n)
    throw Error(ErrorCode::invalid_argument, "lz area: patch (" + std::to_string(i) + ", " + std::to_string(j) +
                                                 ") is outside the area's " + std::to_string(n) + " x " +
                                                 std::to_string(n) + " patches");
  const double px0 = x0 + i * patch, px1 = px0 + patch, py0 = y0 + j * patch, py1 = py0 + patch;
  for (const LzAreaObstacle& o : obstacles) {
    // The distance from the footprint's centre to the patch square.
    const double dx = std::max({px0 - o.x, 0.0, o.x - px1}), dy = std::max({py0 - o.y, 0.0, o.y - py1});
    if (dx * dx + dy * dy < 0.25 * o.across * o.across) return false;
  }
  return true;
}

LzAreaTruth LzArea::truth(double patch) const {
  LzAreaTruth t;
  t.x0 = x0, t.y0 = y0, t.size = size, t.patch = patch;
  t.obstacles = obstacles;
  return t;
}

namespace {
void check_area_config(const LzAreaConfig& c) {
  auto bad = [](const std::string& what) { throw Error(ErrorCode::invalid_argument, "lz area config: " + what); };
  if (!(c.size >= 2 && c.size <= 100)) bad("`size` must be in [2, 100] m");
  if (c.scans < 1) bad("`scans` must be at least 1");
  if (c.obstacles < 0) bad("`obstacles` must not be negative");
  if (!(c.points_per_scan >= 1)) bad("`points_per_scan` must be at least 1");
  if (!(c.resolution_deg > 0) || !(c.blades_per_m2 >= 0) || !(c.blade_width > 0) || !(c.blade_height > 0))
    bad("the grass setting (resolution_deg, blades_per_m2, blade_width, blade_height) must be positive");
  if (!(c.end_distance > c.size / 2 + 0.5) || !(c.start_distance > c.size / 2 + 0.5))
    bad("`start_distance` and `end_distance` must keep the helicopter 0.5 m off the area (more than size / 2 + 0.5)");
  if (!(c.start_altitude > 1) || !(c.end_altitude > 1)) bad("`start_altitude` and `end_altitude` must be above 1 m");
  if (!(c.scan_period > 0)) bad("`scan_period` must be positive");
  if (!(c.patch.pulse_rate > 0)) bad("`pulse_rate` must be positive");
}
}  // namespace

LzArea simulate_lz_area(const LzAreaConfig& cfg, std::uint64_t seed, LzSplit split) {
  check_area_config(cfg);
  Rng rng(mix_seed(seed, 0xa4ea));
  const double half = cfg.size / 2, margin = 0.6;
  LzArea area;
  area.x0 = area.y0 = -half;
  area.size = cfg.size;
  Scene sc;
  HeightField& hf = sc.terrain;
  make_ground(hf, -half - margin, half + margin, cfg.patch.ground_amplitude, seed);
  add_grass(sc, -half - margin, half + margin, cfg.blades_per_m2, cfg.blade_width, cfg.blade_height, cfg.patch, rng);

  // Obstacles of the split, each model once before any repeats, apart by 10 cm.
  std::vector<int> pool = lz_split_models(split);
  for (std::size_t k = pool.size(); k > 1; --k) std::swap(pool[k - 1], pool[rng.below(k)]);
  for (int k = 0; k < cfg.obstacles; ++k) {
    const int model = pool[std::size_t(k) % pool.size()];
    const LzObstacleModel& m = catalogue()[std::size_t(model)].model;
    const double r = m.across / 2;
    bool placed = false;
    for (int attempt = 0; attempt < 1000 && !placed; ++attempt) {
      const double x = rng.uniform(-half + r, half - r), y = rng.uniform(-half + r, half - r);
      placed = true;
      for (const LzAreaObstacle& o : area.obstacles)
        placed = placed && std::hypot(o.x - x, o.y - y) >= r + o.across / 2 + 0.1;
      if (placed) area.obstacles.push_back({x, y, hf.height(x, y), m.height, m.across, rng.uniform(0, 2 * kPi), model});
    }
    if (!placed)
      throw Error(ErrorCode::invalid_argument, "lz area: cannot place " + std::to_string(cfg.obstacles) +
                                                   " obstacles apart in a " + std::to_string(cfg.size) + " m area");
  }
  for (const LzAreaObstacle& o : area.obstacles) add_lz_obstacle(sc, o.model, {o.x, o.y, o.ground_z}, o.yaw);
  sc.finish(0.1);

  // The helicopter flies along +x toward the area, descending linearly in time from
  // (start_distance, start_altitude) to (end_distance, end_altitude) over all scans.
  const double flight = cfg.scans * cfg.scan_period;
  auto track = [&](double t) {
    const double f = std::clamp(t / flight, 0.0, 1.0);
    return Vec3{-(cfg.start_distance + f * (cfg.end_distance - cfg.start_distance)), 0,
                cfg.start_altitude + f * (cfg.end_altitude - cfg.start_altitude)};
  };
  const double res = cfg.resolution_deg * kPi / 180;
  auto direction = [](double el, double a) {
    return Vec3{std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), -std::sin(el)};
  };
  // Where a pulse would meet a flat ground at z = 0; the pulses that would land well
  // off the area are not cast (their points would be dropped anyway).
  auto lands_near = [&](Vec3 o, Vec3 d, double pad) {
    if (d.z >= 0) return false;
    const double t = o.z / -d.z, x = o.x + t * d.x, y = o.y + t * d.y;
    return x >= -half - pad && x < half + pad && y >= -half - pad && y < half + pad;
  };
  PulseOptions po;
  po.max_returns = 1;
  Return ret[2];
  Vec3 walk{0, 0, 0};
  double t_free = 0;  // when the previous scan ended
  for (int k = 0; k < cfg.scans; ++k) {
    const double t0 = std::max(k * cfg.scan_period, t_free);
    const Vec3 o0 = track(t0) + walk;
    const double d = -o0.x;  // horizontal distance to the area's centre
    // The sweep spans the area from its far edge to its near edge, and its width at the near edge.
    const double el_far = std::atan2(o0.z, d + half) - 0.01, el_near = std::atan2(o0.z, d - half) + 0.01;
    const double az = std::atan2(half + std::abs(o0.y), d - half) + 0.01;
    const int per_line = int(std::ceil(2 * az / res));
    // As many lines as give points_per_scan on the area: counted on a flat ground over 64 trial lines.
    std::size_t trial = 0;
    for (int j = 0; j < 64; ++j)
      for (int p = 0; p < per_line; ++p)
        trial += lands_near(o0, direction(el_far + (j + 0.5) / 64 * (el_near - el_far), -az + (p + 0.5) * res), 0);
    const int lines = std::clamp(int(std::lround(64.0 * cfg.points_per_scan / std::max<double>(1, double(trial)))), 2,
                                 100000);
    // Successive sweeps are offset by a fraction of a line (so they interleave) and alternate in direction.
    const double offset = std::fmod(k * 0.618034, 1.0);
    const double line_dt = per_line / cfg.patch.pulse_rate;
    io::PointCloud pc;
    std::uint64_t pulse = 0;  // time = t0 + pulse / rate
    for (int j = 0; j < lines; ++j) {
      const double tl = t0 + double(pulse) / cfg.patch.pulse_rate;
      const Vec3 o = track(tl) + walk;
      const double f = (j + offset) / lines;
      const double el = k % 2 == 0 ? el_far + f * (el_near - el_far) : el_near - f * (el_near - el_far);
      area.poses.push_back({tl, o.x, o.y, o.z, 0, 0, 0, 1});  // the sensor frame is the world's (no rotation)
      for (int p = 0; p < per_line; ++p, ++pulse) {
        const Ray ray{o, direction(el, -az + (p + 0.5) * res)};
        if (!lands_near(o, ray.d, 1.0) || sc.cast(ray, 200, rng, po, ret) == 0) continue;
        const double r = ret[0].t + rng.normal(0, cfg.patch.range_noise_sigma);
        const Vec3 q = ray.at(r);
        if (q.x < -half || q.x >= half || q.y < -half || q.y >= half) continue;
        push_point(pc, q, o, r, ret[0].label, t0 + double(pulse) / cfg.patch.pulse_rate, rng);
      }
      // The mount's pose drifts about the track: a random walk of walk_sigma per sqrt(s).
      const double s = cfg.patch.walk_sigma * std::sqrt(line_dt);
      walk = walk + Vec3{rng.normal(0, s), rng.normal(0, s), rng.normal(0, s)};
    }
    t_free = t0 + double(pulse) / cfg.patch.pulse_rate;
    area.scans.push_back(std::move(pc));
  }
  return area;
}

io::Calibration lz_area_calibration(const LzAreaConfig& c) {
  io::Calibration cal;
  cal.sensor = "nodding line lidar on an approaching helicopter (simulated landing area)";
  cal.parameters = {{"area_size_m", c.size},
                    {"points_per_scan", c.points_per_scan},
                    {"resolution_deg", c.resolution_deg},
                    {"blades_per_m2", c.blades_per_m2},
                    {"blade_width_m", c.blade_width},
                    {"blade_height_m", c.blade_height},
                    {"start_distance_m", c.start_distance},
                    {"start_altitude_m", c.start_altitude},
                    {"end_distance_m", c.end_distance},
                    {"end_altitude_m", c.end_altitude},
                    {"scan_period_s", c.scan_period},
                    {"range_noise_sigma_m", c.patch.range_noise_sigma},
                    {"walk_sigma_m_per_sqrt_s", c.patch.walk_sigma},
                    {"pulse_rate_hz", c.patch.pulse_rate},
                    {"ground_amplitude_m", c.patch.ground_amplitude}};
  cal.label_names.assign(kLabelNames.begin(), kLabelNames.end());
  return cal;
}

// ---- The area's ground truth files ---------------------------------------------------

namespace {
constexpr const char* kObstacleHeader = "model,name,x,y,ground_z,height,across,yaw";

std::string slurp(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(ErrorCode::io, path + ": cannot open: " + (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof()) throw Error(ErrorCode::io, path + ": cannot read");
  return s.str();
}

double parse_number(const std::string& text, const std::string& where, const char* field) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw Error(ErrorCode::invalid_argument, where + ": `" + field + "` is not a finite number: `" + text + "`");
  return v;
}
}  // namespace

void write_lz_area_truth(const std::string& dir, const LzAreaTruth& truth) {
  const std::filesystem::path d(dir);
  std::string csv = std::string(kObstacleHeader) + "\n";
  for (const LzAreaObstacle& o : truth.obstacles) {
    if (o.model < 0 || std::size_t(o.model) >= catalogue().size())
      throw Error(ErrorCode::invalid_argument, (d / "obstacles.csv").string() + ": model " + std::to_string(o.model) +
                                                   " is not in the catalogue");
    char b[320];
    std::snprintf(b, sizeof b, "%d,%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", o.model,
                  catalogue()[std::size_t(o.model)].model.name.c_str(), o.x, o.y, o.ground_z, o.height, o.across, o.yaw);
    csv += b;
  }
  write_file((d / "obstacles.csv").string(), csv);
  char j[256];
  std::snprintf(j, sizeof j, "{\"x0\": %.9g, \"y0\": %.9g, \"size\": %.9g, \"patch\": %.9g}\n", truth.x0, truth.y0,
                truth.size, truth.patch);
  write_file((d / "area.json").string(), j);
}

LzAreaTruth read_lz_area_truth(const std::string& dir) {
  const std::filesystem::path d(dir);
  LzAreaTruth t;
  const std::string json_path = (d / "area.json").string();
  {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(slurp(json_path));
    } catch (const nlohmann::json::exception& e) {
      throw Error(ErrorCode::invalid_argument, json_path + ": not valid JSON: " + e.what());
    }
    if (!j.is_object()) throw Error(ErrorCode::invalid_argument, json_path + ": must be a JSON object");
    for (const auto& [key, value] : j.items())
      if (key != "x0" && key != "y0" && key != "size" && key != "patch")
        throw Error(ErrorCode::invalid_argument, json_path + ": unknown key `" + key + "` (known: x0, y0, size, patch)");
    auto get = [&](const char* key) {
      if (!j.contains(key)) throw Error(ErrorCode::invalid_argument, json_path + ": `" + key + "` is missing");
      if (!j[key].is_number() || !std::isfinite(j[key].get<double>()))
        throw Error(ErrorCode::invalid_argument, json_path + ": `" + key + "` must be a finite number, not " + j[key].dump());
      return j[key].get<double>();
    };
    t.x0 = get("x0"), t.y0 = get("y0"), t.size = get("size"), t.patch = get("patch");
    if (!(t.size > 0) || !(t.patch > 0) || t.patch > t.size)
      throw Error(ErrorCode::invalid_argument, json_path + ": `size` and `patch` must be positive, `patch` at most `size`");
  }
  const std::string csv_path = (d / "obstacles.csv").string();
  std::istringstream in(slurp(csv_path));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = csv_path + ":" + std::to_string(n);
    if (n == 1) {
      if (line != kObstacleHeader)
        throw Error(ErrorCode::invalid_argument, where + ": the header must be `" + kObstacleHeader + "`, not `" + line + "`");
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.push_back("");
    if (f.size() != 8)
      throw Error(ErrorCode::invalid_argument, where + ": " + std::to_string(f.size()) + " fields, not 8 (" + kObstacleHeader + ")");
    LzAreaObstacle o{};
    const double model = parse_number(f[0], where, "model");
    if (model != std::floor(model) || model < 0 || model >= double(catalogue().size()))
      throw Error(ErrorCode::invalid_argument, where + ": `model` " + f[0] + " is not a catalogue index (0.." +
                                                   std::to_string(catalogue().size() - 1) + ")");
    o.model = int(model);
    if (f[1] != catalogue()[std::size_t(o.model)].model.name)
      throw Error(ErrorCode::invalid_argument, where + ": model " + f[0] + " is `" +
                                                   catalogue()[std::size_t(o.model)].model.name + "`, not `" + f[1] + "`");
    o.x = parse_number(f[2], where, "x"), o.y = parse_number(f[3], where, "y");
    o.ground_z = parse_number(f[4], where, "ground_z"), o.height = parse_number(f[5], where, "height");
    o.across = parse_number(f[6], where, "across"), o.yaw = parse_number(f[7], where, "yaw");
    if (!(o.height > 0) || !(o.across > 0))
      throw Error(ErrorCode::invalid_argument, where + ": `height` and `across` must be positive");
    t.obstacles.push_back(o);
  }
  if (n == 0) throw Error(ErrorCode::invalid_argument, csv_path + ":1: empty (the header `" + std::string(kObstacleHeader) + "` is missing)");
  return t;
}

void write_lz_area_png(const std::string& path, const LzArea& area, double patch, int side) {
  const double pixel = area.size / side;
  cv::Mat img(side, side, CV_8UC3, cv::Scalar(0, 0, 0)), top(side, side, CV_32F, cv::Scalar(-1e30f));
  auto u_of = [&](double x) { return (x - area.x0) / pixel; };
  auto v_of = [&](double y) { return (area.y0 + area.size - y) / pixel; };  // north up
  for (const io::PointCloud& c : area.scans)
    for (std::size_t i = 0; i < c.size(); ++i) {
      const int u = int(u_of(c.x[i])), v = int(v_of(c.y[i]));
      if (u < 0 || v < 0 || u >= side || v >= side || c.z[i] <= top.at<float>(v, u)) continue;
      top.at<float>(v, u) = c.z[i];
      const auto& col = kLabelColours[c.label[i] < label_count ? c.label[i] : 0];
      img.at<cv::Vec3b>(v, u) = cv::Vec3b(col[0], col[1], col[2]);
    }
  const LzAreaTruth truth = area.truth(patch);
  const int n = truth.patches();
  for (int k = 0; k <= n; ++k) {
    const int a = int(std::lround(u_of(area.x0 + k * patch))), b = int(std::lround(v_of(area.y0 + k * patch)));
    cv::line(img, {a, 0}, {a, side - 1}, cv::Scalar(90, 90, 90), 1);
    cv::line(img, {0, b}, {side - 1, b}, cv::Scalar(90, 90, 90), 1);
  }
  // Unsafe patches framed red; each footprint circled white.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (!truth.patch_safe(i, j))
        cv::rectangle(img, cv::Point(int(std::lround(u_of(area.x0 + i * patch))) + 1, int(std::lround(v_of(area.y0 + (j + 1) * patch))) + 1),
                      cv::Point(int(std::lround(u_of(area.x0 + (i + 1) * patch))) - 1, int(std::lround(v_of(area.y0 + j * patch))) - 1),
                      cv::Scalar(0, 0, 230), 2);
  for (const LzAreaObstacle& o : area.obstacles)
    cv::circle(img, cv::Point(int(std::lround(u_of(o.x))), int(std::lround(v_of(o.y)))),
               std::max(2, int(std::lround(o.across / 2 / pixel))), cv::Scalar(255, 255, 255), 2);
  std::vector<std::uint8_t> bytes(img.data, img.data + img.total() * img.elemSize());
  write_png(path, bytes, side, side, 3);
}

}  // namespace umwelt::sim
