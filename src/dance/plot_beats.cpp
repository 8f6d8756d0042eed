// The paper's Figure 2: waveform, STFT spectrum, onset function, beats.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "dance/plot_canvas.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/dance/plot.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {
namespace {
using namespace plot;

constexpr double kLogFloorHz = 40.0;  // bottom of a log-frequency axis: below the lowest bass note of most music

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

struct Span {
  Seconds t0, t1;
  double column(Seconds t, int columns) const { return (t - t0) / (t1 - t0) * columns; }
};

// ---- (a), (d): the waveform as a min/max envelope per pixel column
struct Envelope {
  std::vector<float> lo, hi;
};

Envelope envelope(std::span<const float> audio, int sample_rate, Span span, int columns) {
  Envelope e{std::vector<float>(std::size_t(columns), 0.0f), std::vector<float>(std::size_t(columns), 0.0f)};
  const auto n = static_cast<long>(audio.size());
  for (int c = 0; c < columns; ++c) {
    const double a = (span.t0 + (span.t1 - span.t0) * c / columns) * sample_rate;
    const double b = (span.t0 + (span.t1 - span.t0) * (c + 1) / columns) * sample_rate;
    // Both ends inclusive: neighbouring columns share a sample, so the outline is continuous.
    const long i0 = std::clamp(long(std::floor(a)), 0L, n), i1 = std::clamp(long(std::ceil(b)), 0L, n - 1);
    if (i0 >= n) break;
    float lo = audio[std::size_t(i0)], hi = lo;
    for (long i = i0 + 1; i <= i1; ++i) {
      lo = std::min(lo, audio[std::size_t(i)]);
      hi = std::max(hi, audio[std::size_t(i)]);
    }
    e.lo[std::size_t(c)] = lo;
    e.hi[std::size_t(c)] = hi;
  }
  return e;
}

void draw_envelope(const Canvas& cv, const Frame& f, const Envelope& e, Rgb c) {
  cairo_t* cr = cv.cr();
  const std::size_t n = e.hi.size();
  if (n == 0) return;
  cairo_save(cr);
  cairo_rectangle(cr, f.box.x, f.box.y, f.box.w, f.box.h);
  cairo_clip(cr);
  cairo_move_to(cr, f.box.x + 0.5, f.py(e.hi[0]));
  for (std::size_t i = 1; i < n; ++i) cairo_line_to(cr, f.box.x + double(i) + 0.5, f.py(e.hi[i]));
  for (std::size_t i = n; i-- > 0;) cairo_line_to(cr, f.box.x + double(i) + 0.5, f.py(e.lo[i]));
  cairo_close_path(cr);
  cv.colour(c);
  cairo_fill_preserve(cr);
  cairo_set_line_width(cr, 1.0);  // silence still shows as a hairline at zero
  cairo_stroke(cr);
  cairo_restore(cr);
}

// ---- (b), (c): the spectrogram image and, from the same frames, a spectral flux
struct Spectral {
  int columns = 0, rows = 0;
  std::vector<float> power;  // rows x columns, row 0 at the top; max over the frames of each column
  std::vector<double> flux_t, flux;  // one sample per frame, at the frame's centre
  beat::StftConfig stft;
};

beat::StftConfig figure_stft(int sample_rate) {
  // The paper's 1024/512 at 44.1 kHz, the same duration at other rates (a power of two for FFTW).
  int frame = 256;
  while (frame < 8192 && frame * 44100.0 < 1024.0 * sample_rate * 0.75) frame *= 2;
  return {.sample_rate = sample_rate, .frame = frame, .hop = frame / 2};
}

Spectral spectral(std::span<const float> audio, Span span, int columns, int rows, double max_hz, bool log_freq,
                  beat::StftConfig sc) {
  Spectral s;
  s.columns = columns;
  s.rows = rows;
  s.stft = sc;
  s.power.assign(std::size_t(rows) * std::size_t(columns), -1.0f);  // -1: no frame fell in this column yet
  const double bin_hz = double(sc.sample_rate) / sc.frame;
  std::vector<int> bin_lo(static_cast<std::size_t>(rows)), bin_hi(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const double u_top = double(rows - r) / rows, u_bottom = double(rows - r - 1) / rows;
    auto freq = [&](double u) { return log_freq ? kLogFloorHz * std::pow(max_hz / kLogFloorHz, u) : u * max_hz; };
    const int lo = std::clamp(int(std::lround(freq(u_bottom) / bin_hz)), 0, sc.bins() - 1);
    bin_lo[std::size_t(r)] = lo;
    bin_hi[std::size_t(r)] = std::clamp(int(std::lround(freq(u_top) / bin_hz)) - 1, lo, sc.bins() - 1);
  }

  beat::Stft stft(sc);
  std::vector<float> hop(std::size_t(sc.hop)), log_mag(std::size_t(sc.bins()), 0.0f);
  const long n = long(audio.size());
  const long first = std::max(0L, long(std::floor(span.t0 * sc.sample_rate)) - sc.frame);
  for (long end = first + sc.hop;; end += sc.hop) {  // `end`: one past the frame's last sample
    const double centre_s = double(end - sc.frame / 2) / sc.sample_rate;
    if (centre_s > span.t1 || end - sc.frame / 2 > n) break;
    for (int i = 0; i < sc.hop; ++i) {
      const long k = end - sc.hop + i;
      hop[std::size_t(i)] = k < n ? audio[std::size_t(k)] : 0.0f;
    }
    const auto spectrum = stft.push(hop);
    // Flux on log-compressed magnitudes: loudness-independent, as onset functions are.
    double flux = 0.0;
    for (int k = 0; k < sc.bins(); ++k) {
      const float m = std::log1p(100.0f * std::abs(spectrum[std::size_t(k)]));
      flux += std::max(0.0f, m - log_mag[std::size_t(k)]);
      log_mag[std::size_t(k)] = m;
    }
    if (end - first > sc.frame) {  // the first frames see the zeros before `first`
      s.flux_t.push_back(centre_s);
      s.flux.push_back(flux);
    }
    const int c = int(std::floor(span.column(centre_s, columns)));
    if (c < 0 || c >= columns) continue;
    for (int r = 0; r < rows; ++r) {
      float p = 0.0f;
      for (int k = bin_lo[std::size_t(r)]; k <= bin_hi[std::size_t(r)]; ++k)
        p = std::max(p, std::norm(spectrum[std::size_t(k)]));
      float& cell = s.power[std::size_t(r) * std::size_t(columns) + std::size_t(c)];
      cell = std::max(cell, p);
    }
  }
  // Zoomed in (fewer frames than columns): a column shows the frame before it.
  for (int c = 0; c < columns; ++c) {
    const int src = s.power[std::size_t(c)] >= 0.0f ? c : c > 0 ? c - 1 : -1;
    for (int r = 0; r < rows; ++r) {
      float& cell = s.power[std::size_t(r) * std::size_t(columns) + std::size_t(c)];
      if (cell < 0.0f) cell = src >= 0 ? s.power[std::size_t(r) * std::size_t(columns) + std::size_t(src)] : 0.0f;
    }
  }
  return s;
}

void draw_spectrogram(const Canvas& cv, const Frame& f, const Spectral& s, double range_db) {
  float top = 0.0f;
  for (float p : s.power) top = std::max(top, p);
  // The loudest cell is the top of the scale, but digital silence stays at the
  // bottom: 1e-10 is -100 dB below a full-scale sine's ~6.6e4 in a 1024 frame.
  const double ref_db = 10.0 * std::log10(std::max(top, 1e-10f));
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, s.columns, s.rows);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  if (data)
    for (int r = 0; r < s.rows; ++r) {
      auto* row = reinterpret_cast<std::uint32_t*>(data + std::ptrdiff_t(r) * stride);
      for (int c = 0; c < s.columns; ++c) {
        const float p = s.power[std::size_t(r) * std::size_t(s.columns) + std::size_t(c)];
        const double db = 10.0 * std::log10(std::max(p, 1e-30f));
        const Rgb col = viridis((db - (ref_db - range_db)) / range_db);
        row[c] = (std::uint32_t(col.r * 255.0 + 0.5) << 16) | (std::uint32_t(col.g * 255.0 + 0.5) << 8) |
                 std::uint32_t(col.b * 255.0 + 0.5);
      }
    }
  cairo_surface_mark_dirty(img);
  cairo_set_source_surface(cv.cr(), img, std::round(f.box.x), std::round(f.box.y));
  cairo_paint(cv.cr());
  cairo_surface_destroy(img);
}

void draw_colour_bar(const Canvas& cv, const Frame& f, double range_db) {
  cairo_t* cr = cv.cr();
  const double ui = cv.ui();
  const Rect bar{f.box.right() + 14 * ui, f.box.y, 14 * ui, f.box.h};
  cairo_pattern_t* g = cairo_pattern_create_linear(0, bar.bottom(), 0, bar.y);
  for (int i = 0; i <= 20; ++i) {
    const Rgb c = viridis(i / 20.0);
    cairo_pattern_add_color_stop_rgb(g, i / 20.0, c.r, c.g, c.b);
  }
  cairo_rectangle(cr, bar.x, bar.y, bar.w, bar.h);
  cairo_set_source(cr, g);
  cairo_fill(cr);
  cairo_pattern_destroy(g);
  const Frame scale{bar, 0, 1, -range_db, 0};
  const Ticks t = nice_ticks(-range_db, 0, 4);
  cv.colour(kInk);
  cairo_set_line_width(cr, std::max(1.0, ui));
  for (double v : t.values) {
    const double y = std::round(scale.py(v)) + 0.5;
    cairo_move_to(cr, bar.right(), y);
    cairo_line_to(cr, bar.right() + 4 * ui, y);
    cv.text(tick_label(v, t.step), bar.right() + 7 * ui, y, 12, Align::start, Align::centre);
  }
  cairo_stroke(cr);
  cv.text("dB", bar.x + 0.5 * bar.w, bar.y - 6 * ui, 12, Align::centre, Align::end);
}

// ---- (c): a curve, reduced to one maximum per pixel column when denser than the pixels
void draw_curve(const Canvas& cv, const Frame& f, const std::vector<double>& t, const std::vector<double>& v,
                Span span) {
  std::vector<std::pair<double, double>> pts;  // (x px, value)
  const int columns = int(f.box.w);
  std::size_t inside = 0;
  for (double ti : t) inside += ti >= span.t0 && ti <= span.t1;
  if (inside > 2 * std::size_t(columns)) {
    std::vector<double> col(std::size_t(columns), -1e300);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const int c = int(std::floor(span.column(t[i], columns)));
      if (c >= 0 && c < columns) col[std::size_t(c)] = std::max(col[std::size_t(c)], v[i]);
    }
    for (int c = 0; c < columns; ++c)
      if (col[std::size_t(c)] > -1e300) pts.emplace_back(f.box.x + c + 0.5, col[std::size_t(c)]);
  } else {
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= span.t0 - 1.0 && t[i] <= span.t1 + 1.0) pts.emplace_back(f.px(t[i]), v[i]);
  }
  if (pts.empty()) return;
  cairo_t* cr = cv.cr();
  cairo_save(cr);
  cairo_rectangle(cr, f.box.x, f.box.y, f.box.w, f.box.h);
  cairo_clip(cr);
  const double base = f.py(std::max(f.y_lo, 0.0));
  cairo_move_to(cr, pts.front().first, base);
  for (const auto& [x, y] : pts) cairo_line_to(cr, x, f.py(y));
  cairo_line_to(cr, pts.back().first, base);
  cairo_close_path(cr);
  cv.colour(kLightBlue, 0.55);
  cairo_fill(cr);
  cairo_move_to(cr, pts.front().first, f.py(pts.front().second));
  for (const auto& [x, y] : pts) cairo_line_to(cr, x, f.py(y));
  cv.colour(kBlue);
  cairo_set_line_width(cr, 1.2 * cv.ui());
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_stroke(cr);
  cairo_restore(cr);
}

// ---- (d): beats over the waveform
void draw_beats(const Canvas& cv, const Frame& f, const beat::Beats& beats, const std::vector<Seconds>& reference,
                Span span) {
  cairo_t* cr = cv.cr();
  const double ui = cv.ui();
  cairo_save(cr);
  cairo_rectangle(cr, f.box.x, f.box.y, f.box.w, f.box.h);
  cairo_clip(cr);
  auto vline = [&](Seconds t) {
    const double x = std::round(f.px(t)) + 0.5;
    cairo_move_to(cr, x, f.box.y);
    cairo_line_to(cr, x, f.box.bottom());
  };
  const double dots[] = {2.5 * ui, 2.5 * ui};
  cairo_set_dash(cr, dots, 2, 0);
  cairo_set_line_width(cr, 1.6 * ui);
  for (Seconds t : beats.times_s)
    if (t >= span.t0 && t <= span.t1) vline(t);
  cv.colour(kRed);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_line_width(cr, 2.0 * ui);
  for (Seconds t : beats.downbeats_s)
    if (t >= span.t0 && t <= span.t1) vline(t);
  cv.colour(kRed, 0.8);
  cairo_stroke(cr);
  const double tri = 6.0 * ui;
  for (Seconds t : reference) {
    if (t < span.t0 || t > span.t1) continue;
    const double x = f.px(t);
    cairo_move_to(cr, x, f.box.bottom() - 1.6 * tri);
    cairo_line_to(cr, x - 0.7 * tri, f.box.bottom() - 1);
    cairo_line_to(cr, x + 0.7 * tri, f.box.bottom() - 1);
    cairo_close_path(cr);
  }
  cv.colour(kGreen);
  cairo_fill(cr);
  cairo_restore(cr);
}

// A legend box in a frame's top-right corner: one row per entry, drawn by `swatch`.
struct LegendRow {
  std::string text;
  int kind;  // 0 dotted red line, 1 solid red line, 2 green triangle
};

void draw_legend(const Canvas& cv, const Frame& f, const std::vector<LegendRow>& rows) {
  if (rows.empty()) return;
  cairo_t* cr = cv.cr();
  const double ui = cv.ui(), line_h = 19 * ui, sw = 26 * ui, pad = 8 * ui;
  double w = 0.0;
  for (const auto& r : rows) w = std::max(w, cv.text_width(r.text, 13));
  const Rect box{f.box.right() - (w + sw + 3 * pad) - 6 * ui, f.box.y + 6 * ui, w + sw + 3 * pad,
                 line_h * double(rows.size()) + pad};
  cairo_rectangle(cr, box.x, box.y, box.w, box.h);
  cv.colour({1, 1, 1}, 0.88);
  cairo_fill_preserve(cr);
  cv.colour(kGrey);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double y = box.y + pad / 2 + line_h * (double(i) + 0.5), x = box.x + pad;
    if (rows[i].kind == 2) {
      const double tri = 6.0 * ui;
      cairo_move_to(cr, x + sw / 2, y - 0.8 * tri);
      cairo_line_to(cr, x + sw / 2 - 0.7 * tri, y + 0.8 * tri);
      cairo_line_to(cr, x + sw / 2 + 0.7 * tri, y + 0.8 * tri);
      cairo_close_path(cr);
      cv.colour(kGreen);
      cairo_fill(cr);
    } else {
      const double dots[] = {2.5 * ui, 2.5 * ui};
      cairo_set_dash(cr, dots, rows[i].kind == 0 ? 2 : 0, 0);
      cairo_set_line_width(cr, (rows[i].kind == 0 ? 1.6 : 2.0) * ui);
      cairo_move_to(cr, x, y);
      cairo_line_to(cr, x + sw, y);
      cv.colour(kRed);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    cv.text(rows[i].text, x + sw + pad, y, 13, Align::start, Align::centre);
  }
}

}  // namespace

void plot_beats_figure(const std::string& png_path, std::span<const float> audio, int sample_rate,
                       const beat::Beats& beats, const BeatsFigureConfig& cfg) {
  plot_beats_figure(png_path, audio, sample_rate, beats, {}, 0.0, cfg);
}

void plot_beats_figure(const std::string& png_path, std::span<const float> audio, int sample_rate,
                       const beat::Beats& beats, std::span<const float> odf, double odf_rate_hz,
                       const BeatsFigureConfig& cfg) {
  check_size(png_path, cfg.width_px, cfg.height_px);
  const util::Checks require{png_path};
  require(sample_rate >= 1000 && sample_rate <= 384000, "sample rate", "in 1000..384000 Hz", sample_rate);
  if (audio.empty()) throw Error(png_path, "no audio samples to plot");
  if (!odf.empty())
    require(odf_rate_hz > 0.0 && std::isfinite(odf_rate_hz), "the onset function's rate", "> 0 Hz", odf_rate_hz);
  require(cfg.dynamic_range_db > 0.0, "dynamic_range_db", "> 0", cfg.dynamic_range_db);
  const Seconds audio_s = double(audio.size()) / sample_rate;
  Span span{std::clamp(cfg.start_s, 0.0, audio_s), cfg.end_s > cfg.start_s ? std::min(cfg.end_s, audio_s) : audio_s};
  if (!(span.t1 > span.t0)) throw Error(png_path, "the time span to plot is empty (start_s is past the end)");
  const double max_hz = std::clamp(cfg.max_frequency_hz, 2.0 * kLogFloorHz, 0.5 * sample_rate);

  // Text below ~10 px is unreadable: small figures shrink the layout less than their size.
  const double ui = std::max(0.7, std::min(cfg.width_px / 1600.0, cfg.height_px / 1000.0));
  const Canvas cv(cfg.width_px, cfg.height_px, ui);

  // Layout: four panels stacked on one time axis, heights weighted for what they show.
  const double left = 96 * ui, right = 112 * ui, top = 78 * ui, bottom = 50 * ui;
  const double title_h = 26 * ui, ticks_h = 22 * ui;
  const double weights[4] = {1.0, 1.55, 0.9, 1.0}, weight_sum = 4.45;
  const double plot_h = std::max(40.0, cfg.height_px - top - bottom - 4 * title_h - 3 * ticks_h);
  Rect boxes[4];
  double y = top;
  for (int p = 0; p < 4; ++p) {
    y += title_h;
    boxes[p] = {std::round(left), std::round(y), std::round(cfg.width_px - left - right),
                std::round(plot_h * weights[p] / weight_sum)};
    y += boxes[p].h + ticks_h;
  }
  const int columns = int(boxes[0].w);
  const Ticks time_ticks = nice_ticks(span.t0, span.t1, std::max(4, int(boxes[0].w / (85 * ui))));

  // Title: the file and its tempo first, what the figure shows second.
  const std::string name = cfg.source_name.empty() ? "audio" : cfg.source_name;
  const std::string tempo = beats.silent ? "silent: no beats"
                            : beats.bpm > 0 ? format("%.1f BPM", beats.bpm)
                                            : "tempo unknown";
  cv.text(name + "  \u2014  " + tempo, left, 14 * ui, 22, Align::start, Align::start, kInk, true);
  const beat::StftConfig sc = figure_stft(sample_rate);
  std::string sub = "Beat tracking steps (the paper's Fig. 2):  " + std::to_string(beats.times_s.size()) + " beats";
  if (!beats.downbeats_s.empty()) sub += ", " + std::to_string(beats.downbeats_s.size()) + " bars";
  sub += "  \u00b7  " + format("%.1f s", audio_s) + " at " + format("%.1f kHz", sample_rate / 1000.0) +
         "  \u00b7  STFT Hann " + std::to_string(sc.frame) + " / hop " + std::to_string(sc.hop);
  cv.text(sub, left, 46 * ui, 14, Align::start, Align::start, kGrey);

  // (a) the waveform
  float peak = 0.0f;
  for (float x : audio) peak = std::max(peak, std::abs(x));
  const double amp = peak > 0.0f ? peak * 1.08 : 1.0;
  const Ticks amp_ticks = nice_ticks(-amp, amp, 4);
  const Envelope env = envelope(audio, sample_rate, span, columns);
  const Frame fa{boxes[0], span.t0, span.t1, -amp, amp};
  const Canvas::Axis time_axis{time_ticks, {}, "", true, true}, amp_axis{amp_ticks, {}, "amplitude", true, true};
  cv.panel_title(fa, "(a) Input musical audio signal");
  cv.grid(fa, time_axis, amp_axis);
  draw_envelope(cv, fa, env, kBlue);
  cv.axes(fa, time_axis, amp_axis);

  // (b) the spectrogram
  const Spectral spec = spectral(audio, span, columns, int(boxes[1].h), max_hz, cfg.log_frequency, sc);
  Frame fb{boxes[1], span.t0, span.t1, 0.0, max_hz / 1000.0};
  cv.panel_title(fb, std::string("(b) Amplitude spectrum of the STFT") +
                         (cfg.log_frequency ? " (log frequency)" : ""));
  draw_spectrogram(cv, fb, spec, cfg.dynamic_range_db);
  Canvas::Axis freq_axis{nice_ticks(0.0, max_hz / 1000.0, 5), {}, "frequency [kHz]", true, false};
  if (cfg.log_frequency) {
    fb.y_lo = std::log10(kLogFloorHz);
    fb.y_hi = std::log10(max_hz);
    freq_axis.ticks = {};
    for (double hz : {50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0, 20000.0, 50000.0})
      if (hz >= kLogFloorHz && hz <= max_hz) {
        freq_axis.ticks.values.push_back(std::log10(hz));
        freq_axis.labels.push_back(format("%g", hz / 1000.0));
      }
  }
  cv.axes(fb, time_axis, freq_axis);
  draw_colour_bar(cv, fb, cfg.dynamic_range_db);

  // (c) the onset detection function, normalised to its largest value in the span
  std::vector<double> odf_t, odf_v;
  std::string odf_title;
  if (!odf.empty()) {
    for (std::size_t i = 0; i < odf.size(); ++i) {
      odf_t.push_back(cfg.odf_start_s + double(i) / odf_rate_hz);
      odf_v.push_back(std::isfinite(odf[i]) ? odf[i] : 0.0);
    }
    odf_title = "(c) " + cfg.odf_name;
  } else {
    odf_t = spec.flux_t;
    odf_v = spec.flux;
    odf_title = "(c) Onset detection function: spectral flux of the log-magnitude spectrum";
  }
  double odf_max = 0.0, odf_min = 0.0;
  for (std::size_t i = 0; i < odf_t.size(); ++i)
    if (odf_t[i] >= span.t0 && odf_t[i] <= span.t1) {
      odf_max = std::max(odf_max, odf_v[i]);
      odf_min = std::min(odf_min, odf_v[i]);
    }
  const double odf_scale = std::max(odf_max, -odf_min) > 0.0 ? 1.0 / std::max(odf_max, -odf_min) : 1.0;
  for (double& v : odf_v) v *= odf_scale;
  const double odf_lo = odf_min < 0.0 ? -1.05 : 0.0;
  const Frame fc{boxes[2], span.t0, span.t1, odf_lo, 1.08};
  const Canvas::Axis odf_axis{nice_ticks(odf_lo, 1.0, 2), {}, "normalised", true, true};
  cv.panel_title(fc, odf_title);
  cv.grid(fc, time_axis, odf_axis);
  draw_curve(cv, fc, odf_t, odf_v, span);
  cv.axes(fc, time_axis, odf_axis);

  // (d) the beats over the waveform
  const Frame fd{boxes[3], span.t0, span.t1, -amp, amp};
  cv.panel_title(fd, "(d) Beat tracking: beats as dotted vertical lines");
  Canvas::Axis time_label_axis = time_axis;
  time_label_axis.label = "time [s]";
  time_label_axis.grid = false;  // the beat lines are the grid here
  cv.grid(fd, time_label_axis, amp_axis);
  draw_envelope(cv, fd, env, {0.72, 0.76, 0.82});
  draw_beats(cv, fd, beats, cfg.reference_beats_s, span);
  cv.axes(fd, time_label_axis, amp_axis);
  std::vector<LegendRow> legend{{"beat (" + std::to_string(beats.times_s.size()) + ")", 0}};
  if (!beats.downbeats_s.empty()) legend.push_back({"bar start", 1});
  if (!cfg.reference_beats_s.empty()) legend.push_back({"reference beat", 2});
  draw_legend(cv, fd, legend);

  cv.save_png(png_path);
}

}  // namespace robodance::dance
