#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "bearnav/error.hpp"
#include "bearnav/image_io.hpp"
#include "bearnav/plot.hpp"
#include "gating.hpp"

namespace fs = std::filesystem;

namespace bearnav::bench {
namespace {

struct Tally {
  int pairs = 0, errors = 0, inconclusive = 0;
  double rate() const { return pairs ? 100.0 * errors / pairs : 0.0; }
};

// One pipeline on one dataset under one condition.
struct Summary {
  int pipeline = 0, dataset = 0, condition = 0;
  Tally total;
  std::vector<double> abs_errors;  // conclusive pairs only, sorted
  double features = 0, extract_ms = 0, match_ms = 0, vote_ms = 0;  // sums, per image or pair
  std::map<std::string, Tally> by_place, by_session_pair;

  double median() const { return percentile(0.5); }
  double percentile(double q) const {
    if (abs_errors.empty()) return NAN;
    const size_t rank = static_cast<size_t>(std::ceil(q * abs_errors.size()));
    return abs_errors[std::max<size_t>(rank, 1) - 1];
  }
  double per_image(double sum) const { return total.pairs ? sum / (2.0 * total.pairs) : 0.0; }
  double per_pair(double sum) const { return total.pairs ? sum / total.pairs : 0.0; }
};

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string file_token(const std::string& text) {
  std::string token;
  for (char c : text)
    token += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return token;
}

void write_png(const fs::path& file, const cv::Mat& image) { write_image_atomically(file, image); }

std::vector<Summary> summarise(const std::vector<Dataset>& datasets,
                               const std::vector<PairResult>& results) {
  std::map<std::tuple<int, int, int>, Summary> by_key;
  for (const PairResult& r : results) {
    Summary& s = by_key[{r.pipeline, r.dataset, r.condition}];
    s.pipeline = r.pipeline, s.dataset = r.dataset, s.condition = r.condition;
    const Dataset& dataset = datasets[r.dataset];
    const ImagePair& pair = dataset.pairs[r.pair];
    const bool wrong = !r.conclusive || std::abs(r.error_px) > dataset.tolerance_px;
    for (Tally* t : {&s.total, &s.by_place[pair.place],
                     &s.by_session_pair[pair.map_session + " -> " + pair.view_session]}) {
      ++t->pairs;
      t->errors += wrong;
      t->inconclusive += !r.conclusive;
    }
    if (r.conclusive) s.abs_errors.push_back(std::abs(r.error_px));
    s.features += r.map_features + r.view_features;
    s.extract_ms += r.detect_ms + r.describe_ms;
    s.match_ms += r.match_ms;
    s.vote_ms += r.vote_ms;
  }
  std::vector<Summary> summaries;
  for (auto& [key, s] : by_key) {
    std::sort(s.abs_errors.begin(), s.abs_errors.end());
    summaries.push_back(std::move(s));
  }
  return summaries;
}

std::string pairs_csv(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                      const std::vector<PairResult>& results) {
  std::ostringstream out;
  out << "pipeline,dataset,condition,map,view,place,map_session,view_session,shift_px,"
         "estimated_shift_px,error_px,conclusive,support,matches,map_features,view_features,"
         "considered,runner_up,detect_ms,describe_ms,match_ms,vote_ms\n";
  for (const PairResult& r : results) {
    const Dataset& d = datasets[r.dataset];
    const ImagePair& pair = d.pairs[r.pair];
    out << csv_field(bench.pipelines[r.pipeline].label) << ',' << csv_field(d.name) << ','
        << csv_field(bench.conditions[r.condition].label) << ','
        << csv_field(d.image_paths[pair.map_image]) << ','
        << csv_field(d.image_paths[pair.view_image]) << ',' << csv_field(pair.place) << ','
        << csv_field(pair.map_session) << ',' << csv_field(pair.view_session) << ','
        << pair.shift_px << ',' << (r.conclusive ? fixed(r.shift_px, 2) : "") << ','
        << (r.conclusive ? fixed(r.error_px, 2) : "") << ',' << (r.conclusive ? 1 : 0) << ','
        << r.support << ',' << r.matches << ',' << r.map_features << ',' << r.view_features << ','
        << r.considered << ',' << r.runner_up << ',' << fixed(r.detect_ms, 3) << ',' << fixed(r.describe_ms, 3) << ',' << fixed(r.match_ms, 3)
        << ',' << fixed(r.vote_ms, 3) << '\n';
  }
  return out.str();
}

// The pipeline,dataset,condition columns that start every summary and breakdown row.
std::string key_fields(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                       const Summary& s) {
  return csv_field(bench.pipelines[s.pipeline].label) + ',' + csv_field(datasets[s.dataset].name) +
         ',' + csv_field(bench.conditions[s.condition].label);
}

// The summary's columns, shared by the CSV and the Markdown table.
const std::vector<std::string> kSummaryColumns = {
    "pipeline", "dataset", "condition", "tolerance_px", "pairs", "errors", "error_rate_percent",
    "inconclusive", "inconclusive_rate_percent", "median_abs_error_px", "p95_abs_error_px",
    "features_per_image", "extract_ms_per_image", "match_ms_per_pair", "vote_ms_per_pair"};

std::vector<std::string> summary_cells(const BenchConfig& bench,
                                       const std::vector<Dataset>& datasets, const Summary& s) {
  return {bench.pipelines[s.pipeline].label, datasets[s.dataset].name,
          bench.conditions[s.condition].label, fixed(datasets[s.dataset].tolerance_px, 0),
          std::to_string(s.total.pairs), std::to_string(s.total.errors), fixed(s.total.rate(), 2),
          std::to_string(s.total.inconclusive),
          fixed(100.0 * s.total.inconclusive / s.total.pairs, 2), fixed(s.median(), 2),
          fixed(s.percentile(0.95), 2), fixed(s.per_image(s.features), 1),
          fixed(s.per_image(s.extract_ms), 3), fixed(s.per_pair(s.match_ms), 3),
          fixed(s.per_pair(s.vote_ms), 3)};
}

std::string summary_csv(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                        const std::vector<Summary>& summaries) {
  std::ostringstream out;
  for (size_t i = 0; i < kSummaryColumns.size(); ++i) out << (i ? "," : "") << kSummaryColumns[i];
  out << '\n';
  for (const Summary& s : summaries) {
    const std::vector<std::string> cells = summary_cells(bench, datasets, s);
    for (size_t i = 0; i < cells.size(); ++i) out << (i ? "," : "") << csv_field(cells[i]);
    out << '\n';
  }
  return out.str();
}

std::string breakdown_csv(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                          const std::vector<Summary>& summaries) {
  std::ostringstream out;
  out << "pipeline,dataset,condition,grouping,group,pairs,errors,error_rate_percent,inconclusive\n";
  for (const Summary& s : summaries)
    for (const auto& [grouping, groups] :
         {std::make_pair("place", &s.by_place), std::make_pair("session_pair", &s.by_session_pair)})
      for (const auto& [group, t] : *groups)
        out << key_fields(bench, datasets, s) << ',' << grouping << ',' << csv_field(group) << ',' << t.pairs << ',' << t.errors << ',' << fixed(t.rate(), 2)
            << ',' << t.inconclusive << '\n';
  return out.str();
}

std::string summary_markdown(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                             const std::vector<Summary>& summaries) {
  std::ostringstream out;
  out << '|';
  for (const auto& column : kSummaryColumns) out << ' ' << column << " |";
  out << "\n|---|---|---|";
  for (size_t i = 3; i < kSummaryColumns.size(); ++i) out << "---:|";
  out << '\n';
  for (const Summary& s : summaries) {
    out << '|';
    for (const auto& cell : summary_cells(bench, datasets, s)) out << ' ' << cell << " |";
    out << '\n';
  }
  out << "\nError: |estimate - shift_px| > tolerance_px, or no conclusive estimate. Median and p95 "
         "are over conclusive pairs. Conditions named \"synthetic ...\" are recorded views under a "
         "synthetic photometric transform, not real night images.\n";
  return out.str();
}

std::string place_markdown(const BenchConfig& bench, const std::vector<Dataset>& datasets,
                           const std::vector<Summary>& summaries) {
  std::ostringstream out;
  for (size_t d = 0; d < datasets.size(); ++d) {
    std::vector<std::string> places;
    for (const ImagePair& pair : datasets[d].pairs)
      if (std::find(places.begin(), places.end(), pair.place) == places.end())
        places.push_back(pair.place);
    std::sort(places.begin(), places.end());
    out << "\n### Error rate by place: " << datasets[d].name << "\n\n| pipeline | condition |";
    for (const auto& place : places) out << ' ' << place << " |";
    out << "\n|---|---|";
    for (size_t i = 0; i < places.size(); ++i) out << "---:|";
    out << "\n";
    for (const Summary& s : summaries) {
      if (s.dataset != static_cast<int>(d)) continue;
      out << "| " << bench.pipelines[s.pipeline].label << " | "
          << bench.conditions[s.condition].label << " |";
      for (const auto& place : places) out << ' ' << fixed(s.by_place.at(place).rate(), 1) << "% |";
      out << "\n";
    }
  }
  return out.str();
}

// One pipeline per config entry: the entry itself, or the last point of its sweep.
std::vector<int> representatives(const BenchConfig& bench) {
  std::vector<int> chosen;
  for (int p = 0; p < static_cast<int>(bench.pipelines.size()); ++p) {
    const bool last_of_family = p + 1 == static_cast<int>(bench.pipelines.size()) ||
                                bench.pipelines[p + 1].family != bench.pipelines[p].family;
    if (last_of_family) chosen.push_back(p);
  }
  return chosen;
}

const Summary& find(const std::vector<Summary>& summaries, int p, int d, int c) {
  for (const Summary& s : summaries)
    if (s.pipeline == p && s.dataset == d && s.condition == c) return s;
  throw Error("internal: no results for a pipeline, dataset and condition");
}

void write_figures(const fs::path& out, const BenchConfig& bench,
                   const std::vector<Dataset>& datasets, const std::vector<Summary>& summaries) {
  const std::vector<int> shown = representatives(bench);
  const int conditions = static_cast<int>(bench.conditions.size());

  std::vector<std::string> groups, series_labels;
  std::vector<std::vector<double>> rates(shown.size());
  for (int d = 0; d < static_cast<int>(datasets.size()); ++d)
    for (int c = 0; c < conditions; ++c) {
      groups.push_back(datasets[d].name + (conditions > 1 ? ", " + bench.conditions[c].label : ""));
      for (size_t i = 0; i < shown.size(); ++i)
        rates[i].push_back(find(summaries, shown[i], d, c).total.rate());
    }
  for (int p : shown) series_labels.push_back(bench.pipelines[p].label);
  plot::Axes bars;
  bars.title = "Heading error rate per pipeline and dataset (error: |error| > tolerance or "
               "inconclusive)";
  bars.x_label = "dataset, condition";
  bars.y_label = "error rate [% of pairs]";
  const int bar_width = std::max(900, 160 + static_cast<int>(groups.size() * shown.size()) * 46);
  write_png(out / "error_rate_per_pipeline_and_dataset.png",
            plot::bar_chart(bars, groups, series_labels, rates, {bar_width, 560}));

  for (int d = 0; d < static_cast<int>(datasets.size()); ++d)
    for (int c = 0; c < conditions; ++c) {
      const std::string where = datasets[d].name + " (" + bench.conditions[c].label + ")";
      const std::string suffix =
          file_token(datasets[d].name) +
          (bench.conditions[c].synthetic() ? "_" + file_token(bench.conditions[c].label) : "");

      // One figure per swept parameter; feature counts go on the x axis as measured, since a
      // detector may return fewer than it was asked for.
      std::map<std::string, std::vector<plot::Series>> sweeps;
      for (int p = 0; p < static_cast<int>(bench.pipelines.size()); ++p) {
        const PipelineRun& run = bench.pipelines[p];
        if (run.sweep_parameter.empty()) continue;
        std::vector<plot::Series>& figure = sweeps[run.sweep_parameter];
        if (figure.empty() || figure.back().label != run.family) {
          figure.emplace_back();
          figure.back().label = run.family;
          figure.back().style = plot::Style::LinePoints;
        }
        const Summary& s = find(summaries, p, d, c);
        const bool features = run.sweep_parameter == "max_features";
        figure.back().x.push_back(features ? std::max(1.0, s.per_image(s.features))
                                           : run.sweep_value);
        figure.back().y.push_back(s.total.rate());
      }
      for (const auto& [parameter, series] : sweeps) {
        const bool features = parameter == "max_features";
        plot::Axes axes;
        axes.title = "Error rate vs " + std::string(features ? "features per image" : parameter) +
                     " (sweep), " + where;
        axes.x_label = features ? "features detected per image (mean, log scale)" : parameter;
        axes.y_label = "error rate [% of pairs]";
        axes.log_x = features;
        axes.y_min = 0.0;
        const std::string name = features ? "features" : file_token(parameter);
        write_png(out / ("error_rate_vs_" + name + "_" + suffix + ".png"),
                  plot::xy_chart(axes, series));
      }

      std::vector<plot::Series> cdfs;
      const double tolerance = datasets[d].tolerance_px;
      for (int p : shown) {
        const Summary& s = find(summaries, p, d, c);
        plot::Series cdf;
        cdf.label = bench.pipelines[p].label;
        cdf.style = plot::Style::Step;
        cdf.x.push_back(0.0);
        cdf.y.push_back(0.0);
        for (size_t i = 0; i < s.abs_errors.size(); ++i) {
          cdf.x.push_back(s.abs_errors[i]);
          cdf.y.push_back(static_cast<double>(i + 1) / s.total.pairs);
        }
        cdf.x.push_back(1e9);  // carries the last level to the right edge
        cdf.y.push_back(cdf.y.back());
        cdfs.push_back(std::move(cdf));
      }
      plot::Series limit;
      limit.label = "tolerance " + fixed(tolerance, 0) + " px";
      limit.x = {tolerance, tolerance};
      limit.y = {0.0, 1.0};
      limit.color = cv::Scalar(128, 128, 128);
      cdfs.push_back(limit);
      plot::Axes axes;
      axes.title = "Cumulative distribution of absolute heading error, " + where;
      axes.x_label = "absolute error [px] (inconclusive pairs never reached)";
      axes.y_label = "fraction of pairs";
      axes.x_min = 0.0;
      axes.x_max = 5 * tolerance;
      axes.y_min = 0.0;
      axes.y_max = 1.0;
      write_png(out / ("abs_error_cdf_" + suffix + ".png"), plot::xy_chart(axes, cdfs));
    }
}

}  // namespace

std::string fixed(double value, int decimals) {
  if (std::isnan(value)) return "";
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw Error(file.string() + ": cannot write the file");
}

std::string write_report(const fs::path& out, const BenchConfig& bench,
                         const std::vector<Dataset>& datasets,
                         const std::vector<PairResult>& results) {
  const std::vector<Summary> summaries = summarise(datasets, results);
  write_text(out / "pairs.csv", pairs_csv(bench, datasets, results));
  write_text(out / "summary.csv", summary_csv(bench, datasets, summaries));
  write_text(out / "breakdown.csv", breakdown_csv(bench, datasets, summaries));
  const GatingReport gating = gating_report(bench, datasets, results);
  write_text(out / "gating.csv", gating.csv);
  const std::string markdown = summary_markdown(bench, datasets, summaries) +
                               (gating.markdown.empty() ? "" : "\n" + gating.markdown);
  write_text(out / "summary.md", "# Benchmark summary\n\n" + markdown +
                                     place_markdown(bench, datasets, summaries));
  write_figures(out, bench, datasets, summaries);
  return markdown;
}

}  // namespace bearnav::bench
