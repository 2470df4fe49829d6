// `umwelt lz baselines` (train and score the three baselines of thesis 4.4.2) and
// `umwelt lz evaluate` (ROC curves and AUCs of every method's scores), docs/LZ.md.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands/commands.hpp"
#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/lz_baselines/baselines.hpp"
#include "umwelt/lz_baselines/evaluation.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kBaselinesUsage =
    "usage: umwelt lz baselines --train DIR --validation DIR --out EVALDIR [--methods plane,forest,bow]\n"
    "                           [--model density]\n"
    "  trains each method on the --train dataset, scores the --validation one and writes\n"
    "  EVALDIR/<method>.scores.csv (docs/LZ.md); EVALDIR/forest.yml is the trained forest\n";
constexpr const char* kEvaluateUsage =
    "usage: umwelt lz evaluate EVALDIR\n"
    "  reads every EVALDIR/*.scores.csv, writes EVALDIR/roc.png and EVALDIR/auc.csv and prints\n"
    "  the AUCs beside Table 4.3 of the thesis\n";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

lz_baselines::DatasetParts merged(const lz_baselines::DatasetParts& a, const lz_baselines::DatasetParts& b) {
  return {a.input || b.input, a.points || b.points, a.model};
}

}  // namespace

int lz_baselines(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "--help") {
    std::fputs(kBaselinesUsage, stdout);
    return 0;
  }
  std::string train_dir, validation_dir, out, model = "density", methods_text = "plane,forest,bow";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "umwelt lz baselines: `%s` needs a value (or is unknown)\n%s", a.c_str(), kBaselinesUsage);
      return 2;
    }
    const std::string& v = args[++i];
    if (a == "--train") train_dir = v;
    else if (a == "--validation") validation_dir = v;
    else if (a == "--out") out = v;
    else if (a == "--methods") methods_text = v;
    else if (a == "--model") model = v;
    else {
      std::fprintf(stderr, "umwelt lz baselines: unknown option `%s`\n%s", a.c_str(), kBaselinesUsage);
      return 2;
    }
  }
  if (train_dir.empty() || validation_dir.empty() || out.empty()) {
    std::fprintf(stderr, "umwelt lz baselines: --train, --validation and --out are required\n%s", kBaselinesUsage);
    return 2;
  }
  std::vector<std::unique_ptr<lz_baselines::Baseline>> methods;
  for (const std::string& name : split_commas(methods_text)) methods.push_back(lz_baselines::make_baseline(name));
  if (methods.empty()) throw Error(ErrorCode::invalid_argument, "--methods `" + methods_text + "`: no method named");
  check_writable_folder(out);  // before the computation, not after it

  // Read each dataset once, with what any of the methods needs.
  lz_baselines::DatasetParts parts{false, false, model};
  for (const auto& m : methods) parts = merged(parts, m->parts(model));
  auto t0 = std::chrono::steady_clock::now();
  const lz_baselines::Dataset train = lz_baselines::read_dataset(train_dir, parts);
  const lz_baselines::Dataset validation = lz_baselines::read_dataset(validation_dir, parts);
  std::printf("datasets: %zu training, %zu validation patches (%s), read in %.2f s\n", train.patches,
              validation.patches, parts.input ? ("input_" + model + ".npy").c_str() : "points only",
              seconds_since(t0));
  std::printf("%-8s %10s %14s %8s  %s\n", "method", "train s", "ms per volume", "AUC", "scores");
  for (const auto& m : methods) {
    t0 = std::chrono::steady_clock::now();
    m->train(train);
    const double train_s = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const std::vector<float> s = m->score(validation);
    const double score_ms = 1e3 * seconds_since(t0) / double(std::max<std::size_t>(validation.patches, 1));
    lz_baselines::Scores file;
    file.method = m->name();
    for (std::size_t i = 0; i < validation.patches; ++i) file.index.push_back((long long)i);
    file.labels = validation.labels;
    file.scores = s;
    const std::string path = (std::filesystem::path(out) / (m->name() + ".scores.csv")).string();
    lz_baselines::write_scores(path, file);
    if (auto* forest = dynamic_cast<lz_baselines::VoxelForest*>(m.get()))
      forest->save((std::filesystem::path(out) / "forest.yml").string());
    std::printf("%-8s %10.2f %14.3f %8.3f  %s\n", m->name().c_str(), train_s, score_ms,
                lz_baselines::auc(s, validation.labels), path.c_str());
  }
  return 0;
}

int lz_evaluate(const std::vector<std::string>& args) {
  if (args.size() != 1 || args[0] == "--help") {
    std::fputs(kEvaluateUsage, args.size() == 1 ? stdout : stderr);
    return args.size() == 1 ? 0 : 2;
  }
  const std::string& dir = args[0];
  const std::vector<lz_baselines::MethodAuc> table = lz_baselines::evaluate_folder(dir);
  std::printf("%-10s %8s %8s %6s   %s\n", "method", "patches", "safe", "AUC", "thesis Table 4.3: synthetic, semi-synthetic");
  for (const auto& m : table) {
    const lz_baselines::ThesisAuc t = lz_baselines::thesis_auc(m.method);
    char thesis[64] = "-";
    if (t.synthetic >= 0) std::snprintf(thesis, sizeof thesis, "%.3f, %.3f", t.synthetic, t.semi_synthetic);
    std::printf("%-10s %8zu %8zu %6.3f   %s\n", m.method.c_str(), m.patches, m.safe, m.auc, thesis);
  }
  std::printf("roc: %s\nauc: %s\n", (std::filesystem::path(dir) / "roc.png").string().c_str(),
              (std::filesystem::path(dir) / "auc.csv").string().c_str());
  return 0;
}

}  // namespace umwelt::cli
