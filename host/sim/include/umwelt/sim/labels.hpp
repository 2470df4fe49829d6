#pragma once
// The semantic classes of the simulator: the nine of thesis Table 3.2, in that
// order (the label ids written into every point), with a picture colour and a
// lidar reflectance per material.
#include <array>
#include <cstdint>

namespace umwelt::sim {

enum Label : std::uint32_t {
  ground = 0, roof, wall, low_vegetation, canopy, obstacle, pole, wire, paved,
  label_count
};

inline constexpr std::array<const char*, label_count> kLabelNames = {
    "ground", "roof", "wall", "low_vegetation", "canopy", "obstacle", "pole", "wire", "paved"};

// BGR for OpenCV.
inline constexpr std::array<std::array<std::uint8_t, 3>, label_count> kLabelColours = {{
    {{60, 90, 140}},    // ground: brown
    {{40, 40, 220}},    // roof: red
    {{200, 200, 200}},  // wall: light grey
    {{80, 220, 150}},   // low vegetation: light green
    {{30, 120, 20}},    // canopy: dark green
    {{0, 200, 255}},    // obstacle: yellow
    {{255, 0, 255}},    // pole: magenta
    {{255, 255, 0}},    // wire: cyan
    {{110, 110, 110}},  // paved: dark grey
}};

// Mean reflectance (0-1) at the lidar's near-infrared wavelength, roughly: vegetation
// is bright in NIR, asphalt dark.
inline constexpr std::array<float, label_count> kReflectance = {
    0.30f, 0.20f, 0.45f, 0.55f, 0.50f, 0.35f, 0.25f, 0.15f, 0.12f};

}  // namespace umwelt::sim
