#include "dance/plot_canvas.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <system_error>

#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance::plot {
namespace {

constexpr const char* kFontFace = "DejaVu Sans";  // Debian's fontconfig maps it to a real face even if renamed

// Ten equally spaced stops of matplotlib's viridis (its published 10-colour palette).
constexpr std::array<Rgb, 10> kViridis{{{0x44 / 255.0, 0x01 / 255.0, 0x54 / 255.0},
                                        {0x48 / 255.0, 0x28 / 255.0, 0x78 / 255.0},
                                        {0x3e / 255.0, 0x49 / 255.0, 0x89 / 255.0},
                                        {0x31 / 255.0, 0x68 / 255.0, 0x8e / 255.0},
                                        {0x26 / 255.0, 0x82 / 255.0, 0x8e / 255.0},
                                        {0x1f / 255.0, 0x9e / 255.0, 0x89 / 255.0},
                                        {0x35 / 255.0, 0xb7 / 255.0, 0x79 / 255.0},
                                        {0x6e / 255.0, 0xce / 255.0, 0x58 / 255.0},
                                        {0xb5 / 255.0, 0xde / 255.0, 0x2b / 255.0},
                                        {0xfd / 255.0, 0xe7 / 255.0, 0x25 / 255.0}}};

cairo_status_t write_to_file(void* closure, const unsigned char* data, unsigned int length) {
  return std::fwrite(data, 1, length, static_cast<std::FILE*>(closure)) == length ? CAIRO_STATUS_SUCCESS
                                                                                  : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace

Rgb viridis(double u) {
  if (!(u > 0.0)) return kViridis.front();  // also NaN
  if (u >= 1.0) return kViridis.back();
  const double x = u * double(kViridis.size() - 1);
  const std::size_t i = std::size_t(x);
  const double f = x - double(i);
  const Rgb a = kViridis[i], b = kViridis[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    t.values = {lo};
    return t;
  }
  const double raw = (hi - lo) / std::max(target, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / magnitude;
  t.step = (r < 1.5 ? 1.0 : r < 3.0 ? 2.0 : r < 7.0 ? 5.0 : 10.0) * magnitude;
  // Integer multiples of the step, so 0.1 + 0.2 never prints as 0.30000000000000004.
  const double eps = 1e-9;
  for (long k = long(std::ceil(lo / t.step - eps)); double(k) * t.step <= hi + eps * t.step; ++k)
    t.values.push_back(double(k) * t.step);
  return t;
}

std::string tick_label(double value, double step) {
  const int decimals = std::clamp(int(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  if (std::abs(value) < step * 1e-6) value = 0.0;  // never "-0"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

Canvas::Canvas(int width_px, int height_px, double ui) : width_(width_px), height_(height_px), ui_(ui) {
  surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_, height_);
  cr_ = cairo_create(surface_);
  if (cairo_status(cr_) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_status(cr_));
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
    throw Error("figure", "cannot create a " + std::to_string(width_) + "x" + std::to_string(height_) +
                              " image (" + why + ")");
  }
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
}

Canvas::~Canvas() {
  cairo_destroy(cr_);
  cairo_surface_destroy(surface_);
}

void Canvas::colour(Rgb c, double alpha) const { cairo_set_source_rgba(cr_, c.r, c.g, c.b, alpha); }

double Canvas::text_width(const std::string& s, double size_px, bool bold) const {
  cairo_select_font_face(cr_, kFontFace, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr_, size_px * ui_);
  cairo_text_extents_t e;
  cairo_text_extents(cr_, s.c_str(), &e);
  return e.x_advance;
}

void Canvas::text(const std::string& s, double x, double y, double size_px, Align h, Align v, Rgb c, bool bold,
                  double angle_rad) const {
  const double w = text_width(s, size_px, bold);  // also selects the font
  cairo_font_extents_t fe;
  cairo_font_extents(cr_, &fe);
  const double dx = h == Align::start ? 0.0 : h == Align::centre ? -0.5 * w : -w;
  // Digits and capitals fill about 0.72 of the em: centre on that, not on the ascent.
  const double cap = 0.72 * size_px * ui_;
  const double dy = v == Align::start ? cap : v == Align::centre ? 0.5 * cap : 0.0;
  cairo_save(cr_);
  cairo_translate(cr_, x, y);
  cairo_rotate(cr_, angle_rad);
  cairo_move_to(cr_, dx, dy);
  colour(c);
  cairo_show_text(cr_, s.c_str());
  cairo_restore(cr_);
}

void Canvas::grid(const Frame& f, const Axis& x, const Axis& y) const {
  cairo_save(cr_);
  cairo_rectangle(cr_, f.box.x, f.box.y, f.box.w, f.box.h);
  cairo_clip(cr_);
  cairo_set_line_width(cr_, 1.0);
  colour(kGrid);
  if (x.grid)
    for (double v : x.ticks.values) {
      const double px = std::round(f.px(v)) + 0.5;
      cairo_move_to(cr_, px, f.box.y);
      cairo_line_to(cr_, px, f.box.bottom());
    }
  if (y.grid)
    for (double v : y.ticks.values) {
      const double py = std::round(f.py(v)) + 0.5;
      cairo_move_to(cr_, f.box.x, py);
      cairo_line_to(cr_, f.box.right(), py);
    }
  cairo_stroke(cr_);
  cairo_restore(cr_);
}

void Canvas::axes(const Frame& f, const Axis& x, const Axis& y) const {
  const double tick = 5.0 * ui_, label_px = 13.0;
  colour(kInk);
  cairo_set_line_width(cr_, std::max(1.0, ui_));
  auto label = [](const Axis& a, std::size_t i) {
    return i < a.labels.size() ? a.labels[i] : tick_label(a.ticks.values[i], a.ticks.step);
  };
  for (std::size_t i = 0; i < x.ticks.values.size(); ++i) {
    const double px = std::round(f.px(x.ticks.values[i])) + 0.5;
    if (px < f.box.x - 0.5 || px > f.box.right() + 0.5) continue;
    cairo_move_to(cr_, px, f.box.bottom());
    cairo_line_to(cr_, px, f.box.bottom() + tick);
    if (x.numbers) text(label(x, i), px, f.box.bottom() + tick + 3 * ui_, label_px, Align::centre, Align::start, kInk);
  }
  for (std::size_t i = 0; i < y.ticks.values.size(); ++i) {
    const double py = std::round(f.py(y.ticks.values[i])) + 0.5;
    if (py < f.box.y - 0.5 || py > f.box.bottom() + 0.5) continue;
    cairo_move_to(cr_, f.box.x, py);
    cairo_line_to(cr_, f.box.x - tick, py);
    if (y.numbers) text(label(y, i), f.box.x - tick - 4 * ui_, py, label_px, Align::end, Align::centre, kInk);
  }
  colour(kInk);
  cairo_stroke(cr_);
  cairo_rectangle(cr_, std::round(f.box.x) + 0.5, std::round(f.box.y) + 0.5, std::round(f.box.w), std::round(f.box.h));
  cairo_stroke(cr_);

  if (!x.label.empty())
    text(x.label, f.box.x + 0.5 * f.box.w, f.box.bottom() + tick + 22 * ui_, 14, Align::centre, Align::start, kInk);
  if (!y.label.empty()) {
    double widest = 0.0;
    for (std::size_t i = 0; i < y.ticks.values.size(); ++i) widest = std::max(widest, text_width(label(y, i), label_px));
    text(y.label, f.box.x - tick - 12 * ui_ - widest, f.box.y + 0.5 * f.box.h, 14, Align::centre, Align::end, kInk,
         false, -std::numbers::pi / 2);
  }
}

void Canvas::panel_title(const Frame& f, const std::string& title) const {
  text(title, f.box.x, f.box.y - 7 * ui_, 15, Align::start, Align::end, kInk, true);
}

void Canvas::save_png(const std::string& path) const {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(path, "is a directory");
  const fs::path folder = fs::path(path).parent_path();
  if (!folder.empty() && !fs::is_directory(folder, ec)) throw Error(path, "folder " + folder.string() + " does not exist");
  util::AtomicFile out(path);  // a device or pipe is written in place, a regular file replaced whole
  std::FILE* file = std::fopen(out.temp_path().c_str(), "wb");
  if (!file) throw Error(path, std::string("cannot write (") + std::strerror(errno) + ")");
  cairo_surface_flush(surface_);
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface_, write_to_file, file);
  const bool closed = std::fclose(file) == 0;
  if (status != CAIRO_STATUS_SUCCESS || !closed)
    throw Error(path, std::string("cannot write the PNG (") +
                          (status != CAIRO_STATUS_SUCCESS ? cairo_status_to_string(status) : "close failed") + ")");
  out.commit();
}

void check_size(const std::string& path, int width_px, int height_px) {
  util::require(width_px >= 320 && width_px <= 8000, path, "width_px", "in 320..8000", width_px);
  util::require(height_px >= 240 && height_px <= 8000, path, "height_px", "in 240..8000", height_px);
}

}  // namespace robodance::dance::plot
