#pragma once
// Scenario configs from JSON: one flat object of the scenario's keys, each
// optional (defaults in aerial.hpp / lz.hpp). An unknown key, a value that is not
// a finite number, or one out of its range is an Error(invalid_argument) that
// names the file, the key and the cause.
#include <string>

#include "umwelt/export.hpp"
#include "umwelt/sim/aerial.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/scout.hpp"
#include "umwelt/sim/trail.hpp"

namespace umwelt::sim {

// `what` names the source in errors (a path).
UMWELT_API AerialConfig parse_aerial_config(const std::string& json_text, const std::string& what);
UMWELT_API LzConfig parse_lz_config(const std::string& json_text, const std::string& what);
// The landing area (`simulate lz --area`): its own keys and the patches' ground,
// noise and pulse keys (ground_amplitude, range_noise_sigma, walk_sigma, ...).
UMWELT_API LzAreaConfig parse_lz_area_config(const std::string& json_text, const std::string& what);
UMWELT_API TrailConfig parse_trail_config(const std::string& json_text, const std::string& what);
UMWELT_API ScoutConfig parse_scout_config(const std::string& json_text, const std::string& what);
// Reads the file; an empty path gives the defaults.
UMWELT_API AerialConfig load_aerial_config(const std::string& path);
UMWELT_API LzConfig load_lz_config(const std::string& path);
UMWELT_API LzAreaConfig load_lz_area_config(const std::string& path);
UMWELT_API TrailConfig load_trail_config(const std::string& path);
UMWELT_API ScoutConfig load_scout_config(const std::string& path);

}  // namespace umwelt::sim
