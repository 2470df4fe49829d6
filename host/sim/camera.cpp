// Pinhole camera rendering by ray casting (see camera.hpp).
#include "camera.hpp"

#include <algorithm>
#include <cmath>

namespace umwelt::sim {

double Camera::fx() const { return width / (2 * std::tan(hfov_deg * 3.14159265358979323846 / 360)); }

void render_camera(Scene& scene, const Camera& cam, const Appearance& look, PulseOptions po, Rng& rng,
            std::vector<std::uint8_t>& bgr, std::vector<std::uint8_t>& labels) {
  const double cy = std::cos(cam.yaw), sy = std::sin(cam.yaw), p = cam.pitch;
  // Camera axes (OpenCV: x right, y down, z forward) in a level frame heading along +x.
  const Vec3 right{0, -1, 0}, down{-std::sin(p), 0, -std::cos(p)}, fwd{std::cos(p), 0, -std::sin(p)};
  auto to_world = [&](Vec3 v) { return Vec3{cy * v.x - sy * v.y, sy * v.x + cy * v.y, v.z}; };
  const int w = cam.width, h = cam.height;
  const double fx = cam.fx(), cx = w / 2.0, cyy = h / 2.0;
  bgr.assign(std::size_t(w) * std::size_t(h) * 3, 0);
  labels.assign(std::size_t(w) * std::size_t(h), 255);
  po.max_returns = 1;
  po.terrain_step_per_metre = 0.5 / fx;  // half a pixel's footprint
  Return ret[2];
  const auto& skyc = look.albedo[look.sky_label];
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double xc = (u + 0.5 - cx) / fx, yc = (v + 0.5 - cyy) / fx;
      const Vec3 d = to_world(normalized(xc * right + yc * down + fwd));
      std::uint32_t label = look.sky_label;
      double shade = 1, haze = 1;
      if (scene.cast({cam.position, d}, look.max_range, rng, po, ret) > 0 && ret[0].label < look.albedo.size()) {
        label = ret[0].label;
        const Vec3 q = cam.position + ret[0].t * d;
        // Texture: value noise at two scales on the surface.
        shade = look.light * (0.7 + 0.3 * value_noise(look.texture_seed, q.x * 2.1, q.y * 2.1 + q.z) +
                              0.15 * value_noise(look.texture_seed + 1, q.x * 9, q.y * 9 + q.z * 3));
        haze = 1 - std::exp(-ret[0].t / look.haze_distance);
      } else {
        shade = 0.9 + 0.25 * std::clamp(1 - d.z * 3, 0.0, 1.0);  // brighter towards the horizon
      }
      const std::size_t k = std::size_t(v) * std::size_t(w) + std::size_t(u);
      labels[k] = std::uint8_t(label);
      const auto& a = look.albedo[label];
      for (std::size_t ch = 0; ch < 3; ++ch) {
        const double col = a[ch] * shade;
        bgr[3 * k + ch] =
            std::uint8_t(std::clamp(label == look.sky_label ? col : col * (1 - haze) + skyc[ch] * haze, 0.0, 255.0));
      }
    }
}

}  // namespace umwelt::sim
