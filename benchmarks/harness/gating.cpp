#include "gating.hpp"

#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace bearnav::bench {
namespace {

// Two rules choose a threshold on a tuning set. "keep right": the largest that keeps this share
// of the right estimates. "error below": the smallest candidate under which the estimates kept
// are at most this often wrong; a vote left inconclusive costs a step steered by the profile,
// whose error grows with the odometry's, while a wrong one steers the robot on noise.
constexpr double kRightKept = 0.95;
constexpr double kMaxKeptError = 0.01;

struct Measure {
  const char* name;
  const char* rule;  // how the vote is gated on it
  double (*of)(const PairResult&);
  std::vector<double> candidates;
};

// Both as "higher is more distinct", so that one AUC and one threshold rule serve both.
const std::vector<Measure>& measures() {
  static const std::vector<Measure> all = {
      {"support_fraction", "min_fraction",
       [](const PairResult& r) { return r.considered ? double(r.support) / r.considered : 0.0; },
       {0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3}},
      {"runner_up_margin", "max_runner_up_ratio = 1 - t",
       [](const PairResult& r) { return r.support ? 1.0 - double(r.runner_up) / r.support : 0.0; },
       {0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9}}};
  return all;
}

struct Scored {
  double value;
  bool right;
};

// Conclusive estimates (by the plain vote) of the pipelines `p` selects on dataset d.
template <typename Selects>
std::vector<Scored> scored(const std::vector<Dataset>& datasets,
                           const std::vector<PairResult>& results, int d, const Measure& m,
                           Selects p) {
  std::vector<Scored> out;
  for (const PairResult& r : results)
    if (r.dataset == d && r.condition == 0 && p(r.pipeline) && r.conclusive)
      out.push_back({m.of(r), std::abs(r.error_px) <= datasets[d].tolerance_px});
  return out;
}

// Probability that a right estimate scores above a wrong one, ties counting half.
double auc(const std::vector<Scored>& s) {
  double wins = 0, right = 0, wrong = 0;
  for (const Scored& a : s) (a.right ? right : wrong) += 1;
  for (const Scored& a : s)
    if (a.right)
      for (const Scored& b : s)
        if (!b.right) wins += a.value > b.value ? 1.0 : a.value == b.value ? 0.5 : 0.0;
  return right && wrong ? wins / (right * wrong) : NAN;
}

struct Kept {
  double kept = 0, right_kept = 0, error_rate = 0;  // fractions; error rate among those kept
};

Kept keep(const std::vector<Scored>& s, double threshold) {
  double kept = 0, right = 0, right_kept = 0;
  for (const Scored& a : s) {
    right += a.right;
    if (a.value < threshold) continue;
    ++kept;
    right_kept += a.right;
  }
  return {s.empty() ? NAN : kept / s.size(), right ? right_kept / right : NAN,
          kept ? 1.0 - right_kept / kept : NAN};
}

// The largest threshold that keeps kRightKept of the right estimates.
double keeping_right(const std::vector<Scored>& s, const Measure&) {
  std::vector<double> right;
  for (const Scored& a : s)
    if (a.right) right.push_back(a.value);
  if (right.empty()) return NAN;
  std::sort(right.begin(), right.end());
  return right[static_cast<size_t>(std::floor((1.0 - kRightKept) * right.size()))];
}

// The smallest candidate whose kept estimates are wrong at most kMaxKeptError of the time.
double error_below(const std::vector<Scored>& s, const Measure& m) {
  for (double t : m.candidates)
    if (keep(s, t).error_rate <= kMaxKeptError) return t;
  return NAN;
}

struct Rule {
  std::string name;
  double (*threshold)(const std::vector<Scored>&, const Measure&);
};

}  // namespace

GatingReport gating_report(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                           const std::vector<PairResult>& results) {
  GatingReport report;
  const int pipelines = static_cast<int>(bench.pipelines.size());
  const int sets = static_cast<int>(datasets.size());
  // One row per pipeline, and one for all of them pooled: a default serves every frontend.
  std::vector<std::pair<std::string, int>> rows;
  for (int p = 0; p < pipelines; ++p) rows.emplace_back(bench.pipelines[p].label, p);
  if (pipelines > 1) rows.emplace_back("all pipelines", -1);
  auto selects = [](int row) { return [row](int p) { return row < 0 || p == row; }; };

  std::ostringstream csv;
  csv << "pipeline,dataset,measure,auc,threshold,kept_percent,right_kept_percent,"
         "error_rate_among_kept_percent\n";
  for (const auto& [label, row] : rows)
    for (int d = 0; d < sets; ++d)
      for (const Measure& m : measures()) {
        const std::vector<Scored> s = scored(datasets, results, d, m, selects(row));
        const std::string key = "\"" + label + "\"," + datasets[d].name + "," + m.name + "," +
                                fixed(auc(s), 3) + ",";
        const Kept all = keep(s, -INFINITY);
        csv << key << "none," << fixed(100 * all.kept, 1) << ',' << fixed(100 * all.right_kept, 1)
            << ',' << fixed(100 * all.error_rate, 2) << '\n';
        for (double t : m.candidates) {
          const Kept k = keep(s, t);
          csv << key << t << ',' << fixed(100 * k.kept, 1) << ',' << fixed(100 * k.right_kept, 1)
              << ',' << fixed(100 * k.error_rate, 2) << '\n';
        }
      }
  report.csv = csv.str();
  if (sets < 2) return report;

  const std::vector<Rule> rules = {
      {"keep " + fixed(100 * kRightKept, 0) + "% right", &keeping_right},
      {"error <= " + fixed(100 * kMaxKeptError, 0) + "%", &error_below}};
  std::ostringstream md;
  md << "## Vote gating: threshold chosen on one set, reported on another\n\n"
     << "Among the estimates the plain vote calls conclusive. Rules, on the tuning set: \"keep "
     << fixed(100 * kRightKept, 0) << "% right\" is the largest threshold that keeps that share "
        "of the right estimates; \"error <= " << fixed(100 * kMaxKeptError, 0) << "%\" the "
        "smallest candidate threshold under which at most that share of the kept estimates is "
        "wrong. AUC, kept and error rates are those of the test set.\n\n"
     << "| pipeline | measure | rule | tuned on | threshold | tested on | AUC | kept | right kept "
        "| error among kept: plain -> gated |\n|---|---|---|---|---:|---|---:|---:|---:|---:|\n";
  for (const auto& [label, row] : rows)
    for (const Measure& m : measures())
      for (const Rule& rule : rules)
        for (int tune = 0; tune < sets; ++tune)
          for (int test = 0; test < sets; ++test) {
            if (test == tune) continue;
            const double t = rule.threshold(scored(datasets, results, tune, m, selects(row)), m);
            md << "| " << label << " | " << m.name << " | " << rule.name << " | "
               << datasets[tune].name << " | ";
            if (std::isnan(t)) {
              md << "none meets it | | | | | |\n";
              continue;
            }
            const std::vector<Scored> s = scored(datasets, results, test, m, selects(row));
            const Kept plain = keep(s, -INFINITY), gated = keep(s, t);
            md << fixed(t, 3) << " | " << datasets[test].name << " | " << fixed(auc(s), 3)
               << " | " << fixed(100 * gated.kept, 1) << "% | " << fixed(100 * gated.right_kept, 1)
               << "% | " << fixed(100 * plain.error_rate, 1) << "% -> "
               << fixed(100 * gated.error_rate, 1) << "% |\n";
          }
  md << "\nGating: " << measures()[0].name << " >= t is the histogram's " << measures()[0].rule
     << "; " << measures()[1].name << " >= t is " << measures()[1].rule
     << ". Every candidate threshold is in gating.csv.\n";
  report.markdown = md.str();
  return report;
}

}  // namespace bearnav::bench
