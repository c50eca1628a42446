#include "bearnav/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "bearnav/error.hpp"

namespace bearnav::plot {
namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kHighlight(40, 40, 220);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTextScale = 0.45;
constexpr double kTitleScale = 0.6;

// Tableau-like palette in BGR: distinguishable on screen and in print.
cv::Scalar palette(size_t index) {
  static const cv::Scalar colors[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},
                                      {40, 39, 214},  {189, 103, 148}, {75, 86, 140},
                                      {194, 119, 227}, {127, 127, 127}, {34, 189, 188},
                                      {207, 190, 23}};
  return colors[index % (sizeof(colors) / sizeof(colors[0]))];
}

// The plot area leaves room for the title, the tick labels and the axis labels.
struct Frame {
  cv::Rect area;
  double x0, x1, y0, y1;  // data range, in log10 units on a log axis
  bool log_x;

  int px(double x) const {
    double v = log_x ? std::log10(x) : x;
    return area.x + static_cast<int>(std::lround((v - x0) / (x1 - x0) * area.width));
  }
  int py(double y) const {
    return area.y + area.height -
           static_cast<int>(std::lround((y - y0) / (y1 - y0) * area.height));
  }
  cv::Point at(double x, double y) const { return {px(x), py(y)}; }
};

int legend_width(const std::vector<std::string>& labels) {
  if (labels.size() < 2) return 0;
  int width = 0, baseline = 0;
  for (const auto& label : labels)
    width = std::max(width, cv::getTextSize(label, kFont, kTextScale, 1, &baseline).width);
  return width + 34;
}

// The legend sits right of the plot area, where it can never hide data.
Frame make_frame(cv::Size size, bool log_x, const std::vector<std::string>& legend_labels) {
  const int legend = legend_width(legend_labels);
  const int right = legend ? legend + 20 : 24;
  if (size.width < 200 + right || size.height < 150)
    throw Error("plot: chart size " + std::to_string(size.width) + "x" +
                std::to_string(size.height) + " is too small; expected at least " +
                std::to_string(200 + right) + "x150 with this legend");
  return Frame{cv::Rect(72, 44, size.width - 72 - right, size.height - 44 - 58), 0, 1, 0, 1, log_x};
}

std::string format_number(double value, double step) {
  char text[32];
  int decimals = step >= 1 ? 0 : std::min(6, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  std::string s = text;
  return s == "-0" ? "0" : s;
}

// The step of 1, 2 or 5 times a power of ten nearest (in ratio) to giving `target` ticks.
double nice_step(double span, int target) {
  double raw = span / std::max(1, target);
  double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double best = magnitude;
  for (double m : {2.0, 5.0, 10.0})
    if (std::abs(std::log(m * magnitude / raw)) < std::abs(std::log(best / raw)))
      best = m * magnitude;
  return best;
}

struct Tick {
  double position;  // in the frame's axis units (log10 on a log axis)
  std::string label;
};

std::vector<Tick> linear_ticks(double lo, double hi, int target) {
  double step = nice_step(hi - lo, target);
  std::vector<Tick> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back({v, format_number(std::abs(v) < step * 1e-9 ? 0.0 : v, step)});
  return ticks;
}

// Decades, with 2 and 5 in between when the axis spans few decades.
std::vector<Tick> log_ticks(double lo, double hi) {
  std::vector<double> mantissas = hi - lo <= 2.5 ? std::vector<double>{1, 2, 5}
                                                 : std::vector<double>{1};
  std::vector<Tick> ticks;
  for (int e = static_cast<int>(std::floor(lo)); e <= static_cast<int>(std::ceil(hi)); ++e)
    for (double m : mantissas) {
      double v = m * std::pow(10.0, e);
      double position = std::log10(v);
      if (position < lo - 1e-9 || position > hi + 1e-9) continue;
      char text[32];
      std::snprintf(text, sizeof(text), "%g", v);
      ticks.push_back({position, text});
    }
  return ticks;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point anchor, double scale,
              double align_x, double align_y, int thickness = 1) {
  int baseline = 0;
  cv::Size extent = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  cv::Point origin(anchor.x - static_cast<int>(align_x * extent.width),
                   anchor.y + static_cast<int>((1.0 - align_y) * extent.height));
  cv::putText(image, text, origin, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

// Title, axis labels (the y label rotated), frame box.
void draw_decorations(cv::Mat& image, const Frame& frame, const Axes& axes) {
  put_text(image, axes.title, {image.cols / 2, 14}, kTitleScale, 0.5, 0.0, 1);
  put_text(image, axes.x_label, {frame.area.x + frame.area.width / 2, image.rows - 22}, kTextScale,
           0.5, 0.0);
  if (!axes.y_label.empty()) {
    int baseline = 0;
    cv::Size extent = cv::getTextSize(axes.y_label, kFont, kTextScale, 1, &baseline);
    cv::Mat label(extent.height + baseline + 4, extent.width + 4, CV_8UC3, kWhite);
    cv::putText(label, axes.y_label, {2, extent.height + 2}, kFont, kTextScale, kBlack, 1,
                cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    int top = std::max(0, frame.area.y + frame.area.height / 2 - rotated.rows / 2);
    cv::Rect target(4, top, rotated.cols, std::min(rotated.rows, image.rows - top));
    rotated(cv::Rect(0, 0, target.width, target.height)).copyTo(image(target));
  }
  cv::rectangle(image, frame.area, kBlack, 1);
}

void draw_y_ticks(cv::Mat& image, const Frame& frame) {
  for (const Tick& tick : linear_ticks(frame.y0, frame.y1, 6)) {
    int y = frame.py(tick.position);
    cv::line(image, {frame.area.x + 1, y}, {frame.area.br().x - 1, y}, kGrid, 1);
    cv::line(image, {frame.area.x - 4, y}, {frame.area.x, y}, kBlack, 1);
    put_text(image, tick.label, {frame.area.x - 7, y}, kTextScale, 1.0, 0.5);
  }
}

void draw_x_ticks(cv::Mat& image, const Frame& frame) {
  std::vector<Tick> ticks =
      frame.log_x ? log_ticks(frame.x0, frame.x1) : linear_ticks(frame.x0, frame.x1, 8);
  for (const Tick& tick : ticks) {
    int x = frame.area.x + static_cast<int>(std::lround((tick.position - frame.x0) /
                                                        (frame.x1 - frame.x0) * frame.area.width));
    cv::line(image, {x, frame.area.y + 1}, {x, frame.area.br().y - 1}, kGrid, 1);
    cv::line(image, {x, frame.area.br().y}, {x, frame.area.br().y + 4}, kBlack, 1);
    put_text(image, tick.label, {x, frame.area.br().y + 8}, kTextScale, 0.5, 0.0);
  }
}

void draw_legend(cv::Mat& image, const Frame& frame, const std::vector<std::string>& labels,
                 const std::vector<cv::Scalar>& colors) {
  if (labels.size() < 2) return;
  constexpr int kRow = 18;
  cv::Rect box(frame.area.br().x + 10, frame.area.y, legend_width(labels),
               static_cast<int>(labels.size()) * kRow + 6);
  cv::rectangle(image, box, kBlack, 1);
  for (size_t i = 0; i < labels.size(); ++i) {
    int y = box.y + 3 + static_cast<int>(i) * kRow + kRow / 2;
    cv::rectangle(image, cv::Rect(box.x + 6, y - 5, 16, 10), colors[i], cv::FILLED);
    put_text(image, labels[i], {box.x + 28, y}, kTextScale, 0.0, 0.5);
  }
}

// Widens a degenerate range and adds a margin so data do not sit on the frame.
std::pair<double, double> padded(double lo, double hi, bool pad) {
  if (!(lo < hi)) {
    double half = std::max(std::abs(lo) * 0.1, 0.5);
    return {lo - half, hi + half};
  }
  double margin = pad ? (hi - lo) * 0.05 : 0.0;
  return {lo - margin, hi + margin};
}

// Makes one data unit the same number of pixels on both axes by widening the tighter range.
void equalise_aspect(Frame& frame) {
  double x_scale = (frame.x1 - frame.x0) / frame.area.width;
  double y_scale = (frame.y1 - frame.y0) / frame.area.height;
  double scale = std::max(x_scale, y_scale);
  double xc = (frame.x0 + frame.x1) / 2, yc = (frame.y0 + frame.y1) / 2;
  frame.x0 = xc - scale * frame.area.width / 2;
  frame.x1 = xc + scale * frame.area.width / 2;
  frame.y0 = yc - scale * frame.area.height / 2;
  frame.y1 = yc + scale * frame.area.height / 2;
}

void draw_series(cv::Mat& image, const Frame& frame, const Series& series, cv::Scalar color) {
  std::vector<cv::Point> points;
  for (size_t i = 0; i < series.x.size(); ++i)
    if (std::isfinite(series.x[i]) && std::isfinite(series.y[i]))
      points.push_back(frame.at(series.x[i], series.y[i]));
  if (series.style == Style::Step) {
    for (size_t i = 1; i < points.size(); ++i) {
      cv::Point corner(points[i].x, points[i - 1].y);
      cv::line(image, points[i - 1], corner, color, 2, cv::LINE_AA);
      cv::line(image, corner, points[i], color, 2, cv::LINE_AA);
    }
    return;
  }
  if (series.style == Style::Line || series.style == Style::LinePoints)
    cv::polylines(image, points, false, color, 2, cv::LINE_AA);
  if (series.style == Style::Points || series.style == Style::LinePoints)
    for (const auto& p : points) cv::circle(image, p, 4, color, cv::FILLED, cv::LINE_AA);
}

cv::Mat blank(cv::Size size) { return cv::Mat(size, CV_8UC3, kWhite); }

}  // namespace

cv::Mat xy_chart(const Axes& axes, const std::vector<Series>& series, cv::Size size) {
  std::vector<std::string> labels;
  for (const Series& s : series) labels.push_back(s.label);
  Frame frame = make_frame(size, axes.log_x, labels);
  double inf = std::numeric_limits<double>::infinity();
  double x_lo = inf, x_hi = -inf, y_lo = inf, y_hi = -inf;
  for (const Series& s : series) {
    if (s.x.size() != s.y.size())
      throw Error("plot: series '" + s.label + "' has " + std::to_string(s.x.size()) +
                  " x values but " + std::to_string(s.y.size()) + " y values; expected equal");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if (axes.log_x && s.x[i] <= 0)
        throw Error("plot: series '" + s.label + "' has x = " + std::to_string(s.x[i]) +
                    " on a logarithmic x axis; expected x > 0");
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  }
  if (x_lo > x_hi) x_lo = x_hi = axes.log_x ? 1.0 : 0.0;
  if (y_lo > y_hi) y_lo = y_hi = 0.0;
  if (axes.log_x && axes.x_min && *axes.x_min <= 0)
    throw Error("plot: x_min = " + std::to_string(*axes.x_min) +
                " on a logarithmic x axis; expected x_min > 0");
  x_lo = axes.x_min.value_or(x_lo);
  x_hi = axes.x_max.value_or(x_hi);
  if (axes.log_x) x_lo = std::log10(x_lo), x_hi = std::log10(x_hi);
  std::tie(frame.x0, frame.x1) = padded(x_lo, x_hi, !axes.x_min && !axes.x_max);
  std::tie(frame.y0, frame.y1) = padded(axes.y_min.value_or(y_lo), axes.y_max.value_or(y_hi),
                                        !axes.y_min && !axes.y_max);
  if (axes.equal_aspect) equalise_aspect(frame);

  cv::Mat image = blank(size);
  draw_y_ticks(image, frame);
  draw_x_ticks(image, frame);
  std::vector<cv::Scalar> colors;
  cv::Mat clipped = image.clone();
  for (size_t i = 0; i < series.size(); ++i) {
    colors.push_back(series[i].color.value_or(palette(i)));
    draw_series(clipped, frame, series[i], colors.back());
  }
  // Data outside a fixed range are cut at the frame instead of spilling over the labels.
  clipped(frame.area).copyTo(image(frame.area));
  draw_decorations(image, frame, axes);
  draw_legend(image, frame, labels, colors);
  return image;
}

cv::Mat bar_chart(const Axes& axes, const std::vector<std::string>& groups,
                  const std::vector<std::string>& series_labels,
                  const std::vector<std::vector<double>>& values, cv::Size size) {
  if (values.size() != series_labels.size())
    throw Error("plot: bar chart has " + std::to_string(values.size()) + " value rows but " +
                std::to_string(series_labels.size()) + " series labels; expected equal");
  double y_hi = 0.0;
  for (size_t s = 0; s < values.size(); ++s) {
    if (values[s].size() != groups.size())
      throw Error("plot: bar series '" + series_labels[s] + "' has " +
                  std::to_string(values[s].size()) + " values for " +
                  std::to_string(groups.size()) + " groups; expected one per group");
    for (double v : values[s])
      if (std::isfinite(v)) y_hi = std::max(y_hi, v);
  }
  Frame frame = make_frame(size, false, series_labels);
  frame.x0 = 0;
  frame.x1 = std::max<size_t>(1, groups.size());
  frame.y0 = axes.y_min.value_or(0.0);
  frame.y1 = axes.y_max.value_or(y_hi > frame.y0 ? y_hi * 1.15 : frame.y0 + 1.0);

  cv::Mat image = blank(size);
  draw_y_ticks(image, frame);
  std::vector<cv::Scalar> colors;
  for (size_t s = 0; s < series_labels.size(); ++s) colors.push_back(palette(s));
  const double group_fill = 0.8;
  double bar_width = group_fill / std::max<size_t>(1, series_labels.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    for (size_t s = 0; s < values.size(); ++s) {
      double v = values[s][g];
      if (!std::isfinite(v)) continue;
      double left = g + (1 - group_fill) / 2 + s * bar_width;
      cv::Point top_left(frame.px(left), frame.py(std::min(v, frame.y1)));
      cv::Point bottom_right(frame.px(left + bar_width) - 1, frame.py(frame.y0));
      cv::rectangle(image, cv::Rect(top_left, bottom_right), colors[s], cv::FILLED);
      // The value above each bar saves the reader from estimating it against the grid.
      put_text(image, format_number(v, std::abs(v) >= 100 ? 1 : 0.1),
               {(top_left.x + bottom_right.x) / 2, top_left.y - 4}, 0.35, 0.5, 1.0);
    }
    put_text(image, groups[g], {frame.px(g + 0.5), frame.area.br().y + 8}, kTextScale, 0.5, 0.0);
  }
  draw_decorations(image, frame, axes);
  draw_legend(image, frame, series_labels, colors);
  return image;
}

cv::Mat histogram_chart(const Axes& axes, const std::vector<double>& counts, double origin,
                        double step, const std::vector<int>& highlight, cv::Size size) {
  if (!(step > 0)) throw Error("plot: histogram bin step " + std::to_string(step) +
                               "; expected a positive step");
  Frame frame = make_frame(size, false, {});
  frame.x0 = axes.x_min.value_or(origin);
  frame.x1 = axes.x_max.value_or(origin + step * std::max<size_t>(1, counts.size()));
  double y_hi = 0.0;
  for (double c : counts)
    if (std::isfinite(c)) y_hi = std::max(y_hi, c);
  frame.y0 = axes.y_min.value_or(0.0);
  frame.y1 = axes.y_max.value_or(y_hi > frame.y0 ? y_hi * 1.1 : frame.y0 + 1.0);

  cv::Mat image = blank(size);
  draw_y_ticks(image, frame);
  draw_x_ticks(image, frame);
  cv::Mat clipped = image.clone();
  for (size_t i = 0; i < counts.size(); ++i) {
    if (!std::isfinite(counts[i]) || counts[i] <= frame.y0) continue;
    bool marked = std::find(highlight.begin(), highlight.end(), static_cast<int>(i)) !=
                  highlight.end();
    double left = origin + step * i;
    cv::Point top_left(frame.px(left), frame.py(std::min(counts[i], frame.y1)));
    cv::Point bottom_right(std::max(frame.px(left + step) - 1, top_left.x), frame.py(frame.y0));
    cv::rectangle(clipped, cv::Rect(top_left, bottom_right + cv::Point(1, 1)),
                  marked ? kHighlight : palette(0), cv::FILLED);
  }
  clipped(frame.area).copyTo(image(frame.area));
  draw_decorations(image, frame, axes);
  return image;
}

cv::Mat stack_vertically(const std::vector<cv::Mat>& images) {
  int width = 0;
  for (const cv::Mat& image : images) width = std::max(width, image.cols);
  std::vector<cv::Mat> rows;
  for (const cv::Mat& image : images) {
    if (image.empty()) continue;
    cv::Mat colour;
    if (image.channels() == 1) cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
    else if (image.channels() == 4) cv::cvtColor(image, colour, cv::COLOR_BGRA2BGR);
    else colour = image;
    if (colour.depth() != CV_8U)
      throw Error("plot: stack_vertically takes 8-bit images; expected CV_8U");
    cv::copyMakeBorder(colour, colour, 0, 0, 0, width - colour.cols, cv::BORDER_CONSTANT, kWhite);
    rows.push_back(colour);
  }
  if (rows.empty()) return {};
  cv::Mat stacked;
  cv::vconcat(rows, stacked);
  return stacked;
}

}  // namespace bearnav::plot
