#pragma once
// A pinhole camera rendered by casting one ray per pixel into a Scene: the colour
// is the hit class's albedo with value-noise texture, a light level and distance
// haze; the label image holds the class id of every pixel (the sky included).
#include <array>
#include <cstdint>
#include <vector>

#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

struct Camera {
  int width = 640, height = 480;
  double hfov_deg = 60;
  Vec3 position;
  double yaw = 0;    // heading about z (0: looking along +x)
  double pitch = 0;  // down, radians
  double fx() const;
};

struct Appearance {
  std::vector<std::array<double, 3>> albedo;  // BGR per label id
  std::uint32_t sky_label = 0;
  double light = 1;           // overall light level
  double haze_distance = 150;  // m: haze is 1 - exp(-range / haze_distance)
  double max_range = 200;
  std::uint64_t texture_seed = 0;
};

// Fills bgr (height x width x 3) and labels (height x width). `pulse` sets the
// grass handling of the scene; its max_returns and terrain step are set here.
void render_camera(Scene& scene, const Camera& camera, const Appearance& look, PulseOptions pulse, Rng& rng,
            std::vector<std::uint8_t>& bgr, std::vector<std::uint8_t>& labels);

}  // namespace umwelt::sim
