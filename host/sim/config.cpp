// JSON scenario configs (nlohmann-json, Debian's nlohmann-json3-dev).
#include "umwelt/sim/config.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "umwelt/error.hpp"

namespace umwelt::sim {

namespace {
struct Key {
  const char* name;
  double* value;
  double lo, hi;
  int* integer = nullptr;  // for integer keys (value unused)
};

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

[[noreturn]] void fail(const std::string& what, const std::string& cause) {
  throw Error(ErrorCode::invalid_argument, what + ": " + cause);
}

void apply(const std::string& text, const std::string& what, const std::vector<Key>& keys) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(what, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail(what, "the config must be a JSON object of settings");
  for (const auto& [name, v] : j.items()) {
    const Key* k = nullptr;
    for (const Key& c : keys)
      if (name == c.name) k = &c;
    if (!k) {
      std::string known;
      for (const Key& c : keys) known += std::string(known.empty() ? "" : ", ") + c.name;
      fail(what, "unknown key `" + name + "` (known: " + known + ")");
    }
    if (!v.is_number()) fail(what, "`" + name + "` must be a number, not " + v.dump());
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < k->lo || x > k->hi)
      fail(what, "`" + name + "` = " + v.dump() + " is outside [" + number(k->lo) + ", " + number(k->hi) + "]");
    if (k->integer) {
      if (x != std::floor(x)) fail(what, "`" + name + "` must be an integer, not " + v.dump());
      *k->integer = int(x);
    } else {
      *k->value = x;
    }
  }
}

std::string read_text(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(ErrorCode::io, path + ": cannot open the config: " +
                                   (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::io, path + ": cannot open the config");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

AerialConfig parse_aerial_config(const std::string& text, const std::string& what) {
  AerialConfig c;
  const std::vector<Key> keys = {
      {"width", &c.width, 40, 2000},
      {"slope", &c.slope, -0.5, 0.5},
      {"hills", &c.hills, 0, 50},
      {"roughness", &c.roughness, 0, 5},
      {"trees_per_hectare", &c.trees_per_hectare, 0, 1000},
      {"house_probability", &c.house_probability, 0, 1},
      {"pitched_fraction", &c.pitched_fraction, 0, 1},
      {"meadow_fraction", &c.meadow_fraction, 0, 1},
      {"shrubs_per_hectare", &c.shrubs_per_hectare, 0, 5000},
      {"cars_per_tile", &c.cars_per_tile, 0, 50},
      {"people_per_tile", &c.people_per_tile, 0, 50},
      {"pole_spacing", &c.pole_spacing, 10, 200},
      {"altitude", &c.altitude, 20, 90},
      {"speed", &c.speed, 0, 60},
      {"scan_seconds", &c.scan_seconds, 0.01, 60},
      {"pulse_rate", &c.pulse_rate, 100, 2e6},
      {"lines_per_second", &c.lines_per_second, 1, 1000},
      {"fov_deg", &c.fov_deg, 1, 120},
      {"nod_min_deg", &c.nod_min_deg, 0, 60},
      {"nod_max_deg", &c.nod_max_deg, 0, 60},
      {"nod_period", &c.nod_period, 0.01, 100},
      {"range_min", &c.range_min, 0, 1000},
      {"range_max", &c.range_max, 1, 2000},
      {"range_noise", &c.range_noise, 0, 1},
      {"max_returns", nullptr, 1, 8, &c.pulse.max_returns},
      {"min_return_separation", &c.pulse.min_separation, 0, 10},
      {"grass_cover", &c.pulse.grass_cover, 0, 1},
      {"grass_height", &c.pulse.grass_height, 0, 2},
  };
  apply(text, what, keys);
  if (c.nod_min_deg > c.nod_max_deg) fail(what, "`nod_min_deg` is above `nod_max_deg`");
  if (c.range_min >= c.range_max) fail(what, "`range_min` is not below `range_max`");
  if (c.pulse_rate / c.lines_per_second < 1) fail(what, "fewer than one pulse per line (pulse_rate / lines_per_second)");
  return c;
}

LzConfig parse_lz_config(const std::string& text, const std::string& what) {
  LzConfig c;
  const std::vector<Key> keys = {
      {"patch_size", &c.patch_size, 0.5, 10},
      {"target_density", &c.target_density, 10, 20000},
      {"ground_amplitude", &c.ground_amplitude, 0, 0.5},
      {"range_noise_sigma", &c.range_noise_sigma, 0, 0.5},
      {"walk_sigma", &c.walk_sigma, 0, 1},
      {"pulse_rate", &c.pulse_rate, 1000, 2e6},
      {"height_spread", &c.height_spread, 0, 1},
      {"inclination_sigma_deg", &c.inclination_sigma_deg, 0, 60},
      {"box_size", &c.box_size, 0.05, 1},
      {"rock_min", &c.rock_min, 0.05, 1},
      {"rock_max", &c.rock_max, 0.05, 1},
      {"obstacle_reach", &c.obstacle_reach, 0, 10},
  };
  apply(text, what, keys);
  if (c.rock_min > c.rock_max) fail(what, "`rock_min` is above `rock_max`");
  return c;
}

LzAreaConfig parse_lz_area_config(const std::string& text, const std::string& what) {
  LzAreaConfig c;
  const std::vector<Key> keys = {
      {"size", &c.size, 2, 100},
      {"scans", nullptr, 1, 100000, &c.scans},
      {"obstacles", nullptr, 0, 100, &c.obstacles},
      {"points_per_scan", &c.points_per_scan, 10, 1e6},
      {"blades_per_m2", &c.blades_per_m2, 0, 5000},
      {"resolution_deg", &c.resolution_deg, 0.01, 2},
      {"blade_width", &c.blade_width, 0.001, 0.05},
      {"blade_height", &c.blade_height, 0.02, 1},
      {"start_distance", &c.start_distance, 1, 500},
      {"start_altitude", &c.start_altitude, 2, 200},
      {"end_distance", &c.end_distance, 1, 500},
      {"end_altitude", &c.end_altitude, 2, 200},
      {"scan_period", &c.scan_period, 0.01, 60},
      {"ground_amplitude", &c.patch.ground_amplitude, 0, 0.5},
      {"range_noise_sigma", &c.patch.range_noise_sigma, 0, 0.5},
      {"walk_sigma", &c.patch.walk_sigma, 0, 1},
      {"pulse_rate", &c.patch.pulse_rate, 1000, 2e6},
      {"height_spread", &c.patch.height_spread, 0, 1},
      {"inclination_sigma_deg", &c.patch.inclination_sigma_deg, 0, 60},
  };
  apply(text, what, keys);
  const double off = c.size / 2 + 0.5;  // the helicopter stays off the area
  if (c.start_distance <= off) fail(what, "`start_distance` must be above size / 2 + 0.5 = " + number(off));
  if (c.end_distance <= off) fail(what, "`end_distance` must be above size / 2 + 0.5 = " + number(off));
  return c;
}

TrailConfig parse_trail_config(const std::string& text, const std::string& what) {
  TrailConfig c;
  const std::vector<Key> keys = {
      {"speed", &c.speed, 0, 30},
      {"frame_seconds", &c.frame_seconds, 0.01, 10},
      {"trail_half_width", &c.trail_half_width, 0.5, 10},
      {"rough_fraction", &c.rough_fraction, 0, 1},
      {"puddles_per_100m", &c.puddles_per_100m, 0, 100},
      {"trees_per_hectare", &c.trees_per_hectare, 0, 2000},
      {"shrubs_per_hectare", &c.shrubs_per_hectare, 0, 5000},
      {"obstacles_per_100m", &c.obstacles_per_100m, 0, 200},
      {"beams", nullptr, 1, 256, &c.beams},
      {"elevation_min_deg", &c.elevation_min_deg, -90, 90},
      {"elevation_max_deg", &c.elevation_max_deg, -90, 90},
      {"azimuth_steps", nullptr, 16, 8192, &c.azimuth_steps},
      {"lidar_height", &c.lidar_height, 0.2, 10},
      {"lidar_range_max", &c.lidar_range_max, 5, 500},
      {"lidar_range_noise", &c.lidar_range_noise, 0, 1},
      {"image_width", nullptr, 16, 8192, &c.image_width},
      {"image_height", nullptr, 16, 8192, &c.image_height},
      {"camera_hfov_deg", &c.camera_hfov_deg, 10, 150},
      {"camera_pitch_deg", &c.camera_pitch_deg, -45, 45},
      {"camera_height", &c.camera_height, 0.2, 10},
      {"light_min", &c.light_min, 0, 3},
      {"light_max", &c.light_max, 0, 3},
  };
  apply(text, what, keys);
  if (c.elevation_min_deg > c.elevation_max_deg) fail(what, "`elevation_min_deg` is above `elevation_max_deg`");
  if (c.light_min > c.light_max) fail(what, "`light_min` is above `light_max`");
  return c;
}

ScoutConfig parse_scout_config(const std::string& text, const std::string& what) {
  ScoutConfig c;
  const std::vector<Key> keys = {
      {"size", &c.size, 100, 4000},
      {"dem_resolution", &c.dem_resolution, 0.25, 30},
      {"hills", &c.hills, 0, 200},
      {"road_spacing", &c.road_spacing, 20, 2000},
      {"cars_per_100m_road", &c.cars_per_100m_road, 0, 50},
      {"building_probability", &c.building_probability, 0, 1},
      {"trees_per_hectare", &c.trees_per_hectare, 0, 1000},
      {"altitude", &c.altitude, 10, 40},
      {"speed", &c.speed, 0, 40},
      {"frame_seconds", &c.frame_seconds, 0.01, 60},
      {"camera_hfov_deg", &c.camera_hfov_deg, 10, 150},
      {"camera_tilt_deg", &c.camera_tilt_deg, 0, 90},
      {"image_width", nullptr, 16, 8192, &c.image_width},
      {"image_height", nullptr, 16, 8192, &c.image_height},
      {"gps_sigma", &c.gps_sigma, 0, 100},
      {"gps_bias_sigma", &c.gps_bias_sigma, 0, 100},
      {"yaw_sigma_deg", &c.yaw_sigma_deg, 0, 30},
      {"dem_error_sigma", &c.dem_error_sigma, 0, 100},
  };
  apply(text, what, keys);
  return c;
}

AerialConfig load_aerial_config(const std::string& path) {
  return path.empty() ? AerialConfig{} : parse_aerial_config(read_text(path), path);
}
LzConfig load_lz_config(const std::string& path) {
  return path.empty() ? LzConfig{} : parse_lz_config(read_text(path), path);
}
LzAreaConfig load_lz_area_config(const std::string& path) {
  return path.empty() ? LzAreaConfig{} : parse_lz_area_config(read_text(path), path);
}

}  // namespace umwelt::sim

namespace umwelt::sim {
TrailConfig load_trail_config(const std::string& path) {
  return path.empty() ? TrailConfig{} : parse_trail_config(read_text(path), path);
}
ScoutConfig load_scout_config(const std::string& path) {
  return path.empty() ? ScoutConfig{} : parse_scout_config(read_text(path), path);
}
}  // namespace umwelt::sim
