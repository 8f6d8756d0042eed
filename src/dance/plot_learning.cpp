// The learning curve: reward per move and its moving average.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "dance/plot_canvas.hpp"
#include "robodance/dance/plot.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {
namespace {
using namespace plot;

// Trailing mean of the last `window` values (fewer at the start), in O(n).
std::vector<double> moving_average(std::span<const double> v, int window) {
  std::vector<double> out(v.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= std::size_t(window)) sum -= v[i - std::size_t(window)];
    out[i] = sum / double(std::min(i + 1, std::size_t(window)));
  }
  return out;
}

// The legend goes in the corner of the plot that covers the fewest points.
Rect emptiest_corner(const Frame& f, std::span<const double> dots, const std::vector<double>& line, double w,
                     double h, double margin) {
  const Rect corners[4] = {{f.box.x + margin, f.box.y + margin, w, h},
                           {f.box.right() - margin - w, f.box.y + margin, w, h},
                           {f.box.x + margin, f.box.bottom() - margin - h, w, h},
                           {f.box.right() - margin - w, f.box.bottom() - margin - h, w, h}};
  std::size_t best = 0, best_count = ~std::size_t(0);
  for (std::size_t c = 0; c < 4; ++c) {
    const Rect& r = corners[c];
    auto inside = [&](double x, double y) { return x >= r.x && x <= r.right() && y >= r.y && y <= r.bottom(); };
    std::size_t count = 0;
    for (std::size_t i = 0; i < dots.size(); ++i) {
      const double x = f.px(double(i + 1));
      count += inside(x, f.py(dots[i])) + 4 * inside(x, f.py(line[i]));  // hiding the average is worse
    }
    if (count < best_count) {
      best = c;
      best_count = count;
    }
  }
  return corners[best];
}

// Move numbers are integers: never a tick at 2.5 moves.
Ticks integer_ticks(double lo, double hi, int target) {
  Ticks t = nice_ticks(lo, hi, target);
  if (t.step >= 1.0) return t;
  Ticks whole;
  whole.step = 1.0;
  for (double v : t.values)
    if (std::abs(v - std::round(v)) < 1e-9) whole.values.push_back(std::round(v));
  return whole;
}

}  // namespace

void plot_learning_curve(const std::string& png_path, std::span<const double> reward_per_move, int window,
                         const std::string& title, const CurveFigureConfig& cfg) {
  check_size(png_path, cfg.width_px, cfg.height_px);
  util::require(window >= 1, png_path, "the moving-average window", ">= 1 move", window);
  for (std::size_t i = 0; i < reward_per_move.size(); ++i)
    if (!std::isfinite(reward_per_move[i]))
      throw Error(png_path, "reward of move " + std::to_string(i + 1) + " is not finite");

  const double ui = std::max(0.75, std::min(cfg.width_px / 1200.0, cfg.height_px / 700.0));  // readable text
  const Canvas cv(cfg.width_px, cfg.height_px, ui);
  cairo_t* cr = cv.cr();
  const Rect box{std::round(92 * ui), std::round(64 * ui), std::max(40.0, std::round(cfg.width_px - 126 * ui)),
                 std::max(40.0, std::round(cfg.height_px - 126 * ui))};
  cv.text(title, box.x, 18 * ui, 20, Align::start, Align::start, kInk, true);

  const std::size_t n = reward_per_move.size();
  const std::vector<double> average = moving_average(reward_per_move, window);
  double lo = 0.0, hi = 0.0;
  if (n > 0) {
    lo = *std::min_element(reward_per_move.begin(), reward_per_move.end());
    hi = *std::max_element(reward_per_move.begin(), reward_per_move.end());
  }
  if (hi - lo < 1e-12) {  // a flat series (or none) still gets a readable range
    lo -= 1.0;
    hi += 1.0;
  }
  const double pad = 0.08 * (hi - lo);
  const Frame f{box, 0.5, std::max<double>(double(n), 1.0) + 0.5, lo - pad, hi + pad};
  const Ticks x_ticks = integer_ticks(1.0, std::max<double>(double(n), 1.0), std::max(4, int(box.w / (110 * ui))));
  const Ticks y_ticks = nice_ticks(f.y_lo, f.y_hi, 6);
  const Canvas::Axis x_axis{x_ticks, {}, cfg.x_label, true, true}, y_axis{y_ticks, {}, cfg.y_label, true, true};
  cv.grid(f, x_axis, y_axis);

  cairo_save(cr);
  cairo_rectangle(cr, box.x, box.y, box.w, box.h);
  cairo_clip(cr);
  if (f.y_lo < 0.0 && f.y_hi > 0.0) {  // the line between reward and penalty
    cairo_move_to(cr, box.x, std::round(f.py(0.0)) + 0.5);
    cairo_line_to(cr, box.right(), std::round(f.py(0.0)) + 0.5);
    cv.colour(kGrey);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
  }
  // Dots: one per move, but at most one per pixel (a long run of +2s is a
  // line of dots, not ten thousand circles on top of each other).
  const int w = int(box.w) + 1, h = int(box.h) + 1;
  std::vector<bool> drawn(std::size_t(w) * std::size_t(h), false);
  const double radius = std::clamp(3.2 * ui * std::sqrt(600.0 / std::max<double>(double(n), 600.0)), 1.2 * ui, 3.2 * ui);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = f.px(double(i + 1)), y = f.py(reward_per_move[i]);
    const int cx = std::clamp(int(x - box.x), 0, w - 1), cy = std::clamp(int(y - box.y), 0, h - 1);
    if (drawn[std::size_t(cy) * std::size_t(w) + std::size_t(cx)]) continue;
    drawn[std::size_t(cy) * std::size_t(w) + std::size_t(cx)] = true;
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, radius, 0, 2 * std::numbers::pi);
  }
  cv.colour(kBlue, 0.45);
  cairo_fill(cr);
  if (n > 0) {
    cairo_move_to(cr, f.px(1.0), f.py(average[0]));
    for (std::size_t i = 1; i < n; ++i) cairo_line_to(cr, f.px(double(i + 1)), f.py(average[i]));
    cv.colour(kOrange);
    cairo_set_line_width(cr, 2.6 * ui);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  cv.axes(f, x_axis, y_axis);

  if (n == 0) {
    cv.text("no moves yet", box.x + box.w / 2, box.y + box.h / 2, 18, Align::centre, Align::centre, kGrey);
  } else {
    const std::string dots = "reward per move (" + std::to_string(n) + " moves)";
    const std::string line = "moving average over " + std::to_string(window) + (window == 1 ? " move" : " moves");
    const double lw = std::max(cv.text_width(dots, 13), cv.text_width(line, 13)) + 60 * ui, lh = 50 * ui;
    const Rect lb = emptiest_corner(f, reward_per_move, average, lw, lh, 10 * ui);
    cairo_rectangle(cr, lb.x, lb.y, lb.w, lb.h);
    cv.colour({1, 1, 1}, 0.9);
    cairo_fill_preserve(cr);
    cv.colour(kGrey);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    cairo_arc(cr, lb.x + 22 * ui, lb.y + 15 * ui, 3.2 * ui, 0, 2 * std::numbers::pi);
    cv.colour(kBlue, 0.6);
    cairo_fill(cr);
    cairo_move_to(cr, lb.x + 10 * ui, lb.y + 35 * ui);
    cairo_line_to(cr, lb.x + 34 * ui, lb.y + 35 * ui);
    cv.colour(kOrange);
    cairo_set_line_width(cr, 2.6 * ui);
    cairo_stroke(cr);
    cv.text(dots, lb.x + 44 * ui, lb.y + 15 * ui, 13, Align::start, Align::centre);
    cv.text(line, lb.x + 44 * ui, lb.y + 35 * ui, 13, Align::start, Align::centre);
  }
  cv.save_png(png_path);
}

}  // namespace robodance::dance
