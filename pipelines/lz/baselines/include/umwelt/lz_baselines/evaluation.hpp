#pragma once
// ROC curves and AUCs of landing-zone scores, the score files every method writes
// (docs/LZ.md, "Scores and evaluation") and `umwelt lz evaluate`'s outputs.
#include <cstddef>
#include <string>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::lz_baselines {

struct RocPoint {
  double fpr = 0, tpr = 0;
};

// Labels 1 = safe (the positives), 0 = unsafe; a higher score = safer. Both classes
// must be present and the sizes agree, else umwelt::Error. Tied scores move the curve
// diagonally (they count half), so its area equals auc().
UMWELT_API std::vector<RocPoint> roc(const std::vector<float>& scores, const std::vector<float>& labels);
// The Mann-Whitney statistic: P(score of a safe patch > score of an unsafe one), ties 1/2.
UMWELT_API double auc(const std::vector<float>& scores, const std::vector<float>& labels);

struct Scores {
  std::string method;  // the file name before .scores.csv
  std::vector<long long> index;
  std::vector<float> labels, scores;
};

// `index,label,score` with that header line; written all or nothing.
UMWELT_API void write_scores(const std::string& path, const Scores& s);
// Throws umwelt::Error naming the file, the line and what is wrong.
UMWELT_API Scores read_scores(const std::string& path);

struct MethodAuc {
  std::string method;
  double auc = 0;
  std::size_t patches = 0, safe = 0;
};

// Reads every DIR/*.scores.csv, writes DIR/roc.png (the curves) and DIR/auc.csv
// (`method,auc,patches,safe`), returns the AUCs in the order drawn.
UMWELT_API std::vector<MethodAuc> evaluate_folder(const std::string& dir);
// The ROC picture of the given methods (with their AUCs in the legend).
UMWELT_API void draw_roc_png(const std::string& path, const std::vector<Scores>& methods);

// Table 4.3 of the thesis for a method (synthetic, semi-synthetic); negative if it
// has no entry.
struct ThesisAuc {
  double synthetic = -1, semi_synthetic = -1;
};
UMWELT_API ThesisAuc thesis_auc(const std::string& method);

}  // namespace umwelt::lz_baselines
