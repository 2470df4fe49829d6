#pragma once
// Sub-commands of the `umwelt` command line. Each returns the process exit code.
#include <string>
#include <vector>

namespace umwelt::cli {
int info(const std::vector<std::string>& args);
int devices(const std::vector<std::string>& args);
int demo(const std::vector<std::string>& args);
int infer(const std::vector<std::string>& args);
int segment(const std::vector<std::string>& args);
int bench(const std::vector<std::string>& args);
int simulate(const std::vector<std::string>& args);
int map(const std::vector<std::string>& args);
int lz(const std::vector<std::string>& args);
int map_lz(const std::vector<std::string>& args);  // `umwelt map lz ...`
int map_trail(const std::vector<std::string>& args);  // `umwelt map trail ...`
int drive(const std::vector<std::string>& args);      // `umwelt drive trail ...`
int lz_baselines(const std::vector<std::string>& args);  // `umwelt lz baselines`
int lz_evaluate(const std::vector<std::string>& args);   // `umwelt lz evaluate`
}  // namespace umwelt::cli
