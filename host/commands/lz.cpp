// `umwelt lz dataset|baselines|evaluate`: the landing-zone detection tools of
// thesis 4.4 (docs/LZ.md). `dataset` simulates patches of the Table 4.1 sweep
// and writes them as network inputs made by the maps' own kernels.
#include <cstdio>
#include <string>
#include <vector>

#include "commands/commands.hpp"
#include "commands/options.hpp"
#include "umwelt/error.hpp"
#include "umwelt/lz/dataset.hpp"

namespace umwelt::cli {
namespace {

constexpr const char* kLzUsage =
    "usage: umwelt lz dataset --out DIR [--patches N] [--seed S] [--split all|train|validation]\n"
    "                         [--models density,logodds,hit] [--backend B]\n"
    "  simulates N landing-zone patches (default 200) and writes their 32^3 network inputs, labels,\n"
    "  points and a manifest into DIR (docs/LZ.md)\n"
    "       umwelt lz baselines --train DIR --validation DIR --out EVALDIR [--methods plane,forest,bow]\n"
    "       umwelt lz evaluate EVALDIR   (ROC curves and AUCs of EVALDIR/*.scores.csv)\n";

[[noreturn]] void bad(const std::string& why) { throw Error(ErrorCode::invalid_argument, why + "\n" + kLzUsage); }

std::vector<ops::OccupancyModel> parse_models(const std::string& text) {
  std::vector<ops::OccupancyModel> out;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const ops::OccupancyModel m = lz::parse_model(text.substr(at, comma - at));
    for (ops::OccupancyModel seen : out)
      if (seen == m) bad("--models names `" + lz::model_name(m) + "` twice");
    out.push_back(m);
    at = comma + 1;
  }
  return out;
}

int dataset(const std::vector<std::string>& args) {
  lz::DatasetOptions o;
  std::string backend;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) bad(a + " needs a value");
      return args[++i];
    };
    if (a == "--out") o.out = value();
    else if (a == "--patches") o.patches = parse_count(a, value(), 1, 1000000);
    else if (a == "--seed") o.seed = parse_count(a, value(), 0, UINT64_MAX);
    else if (a == "--split") o.split = value();
    else if (a == "--models") o.models = parse_models(value());
    else if (a == "--backend") backend = value();
    else if (a == "--help") { std::fputs(kLzUsage, stdout); return 0; }
    else bad("unknown argument `" + a + "`");
  }
  if (o.out.empty()) bad("--out DIR is required");
  ContextOptions copt;
  copt.backend = backend;
  Context ctx(copt);
  const std::size_t step = std::max<std::size_t>(1, o.patches / 10);
  o.progress = [&](std::size_t done) {
    if (done % step == 0 || done == o.patches) std::fprintf(stderr, "lz dataset: %zu / %zu patches\n", done, o.patches);
  };
  const lz::DatasetSummary s = lz::write_dataset(ctx, o);
  std::printf("lz dataset: %zu patches (%zu safe, %zu unsafe), %zu points in the windows, %s backend, %.1f s -> %s\n",
              s.patches, s.safe, s.patches - s.safe, s.points, std::string(to_string(ctx.backend())).c_str(),
              s.seconds, o.out.c_str());
  return 0;
}

}  // namespace

int lz(const std::vector<std::string>& args) {
  if (args.empty()) bad("which tool?");
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "dataset") return dataset(rest);
#if UMWELT_HAVE_LZ_BASELINES
  if (args[0] == "baselines") return lz_baselines(rest);
  if (args[0] == "evaluate") return lz_evaluate(rest);
#endif
  if (args[0] == "--help") { std::fputs(kLzUsage, stdout); return 0; }
  bad("unknown tool `" + args[0] + "`");
}

}  // namespace umwelt::cli
