// ROC/AUC of landing-zone scores and the score files (docs/LZ.md).
#include "umwelt/lz_baselines/evaluation.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"

namespace umwelt::lz_baselines {
namespace {

constexpr const char* kHeader = "index,label,score";
constexpr const char* kSuffix = ".scores.csv";

void check(const std::vector<float>& scores, const std::vector<float>& labels, std::size_t* pos, std::size_t* neg) {
  if (scores.size() != labels.size())
    throw Error(ErrorCode::invalid_argument, "roc: " + std::to_string(scores.size()) + " scores but " +
                                                 std::to_string(labels.size()) + " labels");
  *pos = *neg = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == 1.f) ++*pos;
    else if (labels[i] == 0.f) ++*neg;
    else throw Error(ErrorCode::invalid_argument, "roc: label " + std::to_string(i) + " is not 0 or 1");
    if (!std::isfinite(scores[i])) throw Error(ErrorCode::invalid_argument, "roc: score " + std::to_string(i) + " is not finite");
  }
  if (*pos == 0 || *neg == 0)
    throw Error(ErrorCode::invalid_argument, "roc: needs both safe (1) and unsafe (0) patches, got " +
                                                 std::to_string(*pos) + " safe and " + std::to_string(*neg) + " unsafe");
}

// Patch indices by descending score.
std::vector<std::size_t> by_score(const std::vector<float>& scores) {
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&scores](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  return order;
}

}  // namespace

std::vector<RocPoint> roc(const std::vector<float>& scores, const std::vector<float>& labels) {
  std::size_t pos = 0, neg = 0;
  check(scores, labels, &pos, &neg);
  const std::vector<std::size_t> order = by_score(scores);
  std::vector<RocPoint> curve{{0, 0}};
  std::size_t tp = 0, fp = 0;
  for (std::size_t i = 0; i < order.size();) {
    // A run of tied scores is one threshold: one (diagonal) step.
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) {
      if (labels[order[j]] == 1.f) ++tp;
      else ++fp;
      ++j;
    }
    curve.push_back({double(fp) / double(neg), double(tp) / double(pos)});
    i = j;
  }
  return curve;
}

double auc(const std::vector<float>& scores, const std::vector<float>& labels) {
  std::size_t pos = 0, neg = 0;
  check(scores, labels, &pos, &neg);
  // Mann-Whitney U from mid-ranks (ascending; ties share their mean rank).
  std::vector<std::size_t> order = by_score(scores);
  std::reverse(order.begin(), order.end());
  double rank_sum = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) ++j;
    const double mid_rank = double(i + 1 + j) / 2;  // ranks i+1 .. j
    for (std::size_t k = i; k < j; ++k)
      if (labels[order[k]] == 1.f) rank_sum += mid_rank;
    i = j;
  }
  const double u = rank_sum - double(pos) * double(pos + 1) / 2;
  return u / (double(pos) * double(neg));
}

void write_scores(const std::string& path, const Scores& s) {
  if (s.index.size() != s.labels.size() || s.scores.size() != s.labels.size())
    throw Error(ErrorCode::invalid_argument, path + ": index, label and score columns differ in length");
  std::string text = std::string(kHeader) + "\n";
  char line[96];
  for (std::size_t i = 0; i < s.labels.size(); ++i) {
    std::snprintf(line, sizeof line, "%lld,%d,%.9g\n", s.index[i], s.labels[i] == 1.f ? 1 : 0, double(s.scores[i]));
    text += line;
  }
  write_file(path, text);
}

Scores read_scores(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::io, path + ": cannot read (missing or unreadable)");
  Scores s;
  const std::string name = std::filesystem::path(path).filename().string();
  s.method = name.size() > std::string(kSuffix).size() && name.ends_with(kSuffix)
                 ? name.substr(0, name.size() - std::string(kSuffix).size())
                 : std::filesystem::path(path).stem().string();
  std::string line;
  std::size_t number = 0;
  auto bad = [&](const std::string& why) {
    throw Error(ErrorCode::invalid_argument, path + ": line " + std::to_string(number) + ": " + why + " (got `" +
                                                 line.substr(0, 80) + "`; expected `index,label,score`, docs/LZ.md)");
  };
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1) {
      if (line != kHeader) bad("the header is not `index,label,score`");
      continue;
    }
    if (line.empty()) continue;
    const std::size_t c1 = line.find(','), c2 = c1 == std::string::npos ? c1 : line.find(',', c1 + 1);
    if (c2 == std::string::npos || line.find(',', c2 + 1) != std::string::npos) bad("not three comma-separated fields");
    const std::string a = line.substr(0, c1), b = line.substr(c1 + 1, c2 - c1 - 1), c = line.substr(c2 + 1);
    char* end = nullptr;
    errno = 0;
    const long long idx = std::strtoll(a.c_str(), &end, 10);
    if (a.empty() || *end != '\0' || errno != 0 || idx < 0) bad("the index is not a count");
    if (b != "0" && b != "1" && b != "0.0" && b != "1.0") bad("the label is not 0 or 1");
    errno = 0;
    const double v = std::strtod(c.c_str(), &end);
    if (c.empty() || *end != '\0' || errno != 0 || !std::isfinite(v)) bad("the score is not a finite number");
    s.index.push_back(idx);
    s.labels.push_back(b[0] == '1' ? 1.f : 0.f);
    s.scores.push_back(float(v));
  }
  if (number == 0) throw Error(ErrorCode::invalid_argument, path + ": empty (expected the header `index,label,score`)");
  if (s.labels.empty()) throw Error(ErrorCode::invalid_argument, path + ": no scores after the header");
  return s;
}

ThesisAuc thesis_auc(const std::string& method) {
  // Table 4.3: synthetic grass and obstacles; semi-synthetic.
  if (method == "plane") return {0.51, 0.50};
  if (method == "forest") return {0.80, 0.73};
  if (method == "bow") return {0.931, 0.66};
  if (method == "lz1") return {0.97, 0.93};
  if (method == "lz2") return {0.97, 0.95};
  return {};
}

std::vector<MethodAuc> evaluate_folder(const std::string& dir) {
  if (!std::filesystem::is_directory(dir)) throw Error(ErrorCode::io, dir + ": not a folder");
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.ends_with(kSuffix) && name.size() > std::string(kSuffix).size()) files.push_back(e.path().string());
  }
  if (files.empty()) throw Error(ErrorCode::invalid_argument, dir + ": holds no *.scores.csv");
  std::vector<Scores> methods;
  for (const std::string& f : files) methods.push_back(read_scores(f));
  // The thesis's order first (baselines, then the networks), others by name.
  const std::vector<std::string> known{"plane", "forest", "bow", "voxnet", "lz1", "lz2"};
  auto rank = [&known](const std::string& m) {
    return std::size_t(std::find(known.begin(), known.end(), m) - known.begin());
  };
  std::sort(methods.begin(), methods.end(), [&rank](const Scores& a, const Scores& b) {
    return rank(a.method) != rank(b.method) ? rank(a.method) < rank(b.method) : a.method < b.method;
  });
  std::vector<MethodAuc> table;
  std::string csv = "method,auc,patches,safe\n";
  for (const Scores& s : methods) {
    MethodAuc m;
    m.method = s.method;
    try {
      m.auc = auc(s.scores, s.labels);
    } catch (const Error& e) {
      throw Error(e.code(), dir + "/" + s.method + kSuffix + ": " + e.what());
    }
    m.patches = s.labels.size();
    m.safe = std::size_t(std::count(s.labels.begin(), s.labels.end(), 1.f));
    char line[256];
    std::snprintf(line, sizeof line, "%s,%.6f,%zu,%zu\n", m.method.c_str(), m.auc, m.patches, m.safe);
    csv += line;
    table.push_back(m);
  }
  draw_roc_png((std::filesystem::path(dir) / "roc.png").string(), methods);
  write_file((std::filesystem::path(dir) / "auc.csv").string(), csv);
  return table;
}

}  // namespace umwelt::lz_baselines
