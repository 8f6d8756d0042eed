// Tests for dance/plot_*.cpp: the figures are PNGs of the asked size, drawn
// (not blank), showing the data they were given, and written atomically.
#include "robodance/dance/plot.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "robodance/audio/synth.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

// The dance layer links cairo, so the PNGs can be decoded and their pixels
// checked; without the header only the PNG header is checked.
#if __has_include(<cairo/cairo.h>)
#include <cairo/cairo.h>
#define ROBODANCE_TEST_PIXELS 1
#endif

// fontconfig, under cairo's toy text API, keeps process-lifetime caches whose
// pointers LeakSanitizer cannot trace; they are not leaks of the figures. (The
// hook is only read by sanitizer builds.)
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\n"; }

namespace robodance::dance {
namespace {

namespace fs = std::filesystem;

struct PngSize {
  int width = 0, height = 0;
};

// The PNG signature, then the IHDR chunk: length, "IHDR", width, height (big-endian).
PngSize png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[24] = {};
  in.read(reinterpret_cast<char*>(h), sizeof h);
  EXPECT_EQ(in.gcount(), 24) << path;
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_TRUE(std::equal(signature, signature + 8, h)) << path << " is not a PNG";
  EXPECT_EQ(std::string(reinterpret_cast<char*>(h + 12), 4), "IHDR");
  auto be32 = [&](int at) { return int(h[at]) << 24 | int(h[at + 1]) << 16 | int(h[at + 2]) << 8 | int(h[at + 3]); };
  return {be32(16), be32(20)};
}

std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

using test::error_of;

#ifdef ROBODANCE_TEST_PIXELS
struct Rgb8 {
  int r, g, b;
};

class Image {
 public:
  explicit Image(const std::string& path) : s_(cairo_image_surface_create_from_png(path.c_str())) {
    EXPECT_EQ(cairo_surface_status(s_), CAIRO_STATUS_SUCCESS) << path;
  }
  ~Image() { cairo_surface_destroy(s_); }
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;
  int width() const { return cairo_image_surface_get_width(s_); }
  int height() const { return cairo_image_surface_get_height(s_); }
  Rgb8 at(int x, int y) const {
    const unsigned char* row = cairo_image_surface_get_data(s_) + std::ptrdiff_t(y) * cairo_image_surface_get_stride(s_);
    const std::uint32_t p = reinterpret_cast<const std::uint32_t*>(row)[x];
    return {int(p >> 16 & 0xff), int(p >> 8 & 0xff), int(p & 0xff)};
  }
  double luminance_variance() const {
    double sum = 0.0, sum2 = 0.0;
    const double n = double(width()) * height();
    for (int y = 0; y < height(); ++y)
      for (int x = 0; x < width(); ++x) {
        const Rgb8 c = at(x, y);
        const double l = 0.299 * c.r + 0.587 * c.g + 0.114 * c.b;
        sum += l;
        sum2 += l * l;
      }
    return sum2 / n - (sum / n) * (sum / n);
  }

 private:
  cairo_surface_t* s_;
};

bool is_beat_red(Rgb8 c) { return c.r > 150 && c.g < 90 && c.b < 90; }
bool is_average_orange(Rgb8 c) { return c.r > 200 && c.g > 80 && c.g < 150 && c.b < 60; }

// The beat lines of panel (d): runs of red columns in the band of rows just
// above the lowest red pixel (the panel's bottom edge; the legend is at its top).
int count_beat_lines(const Image& img) {
  int lowest = -1;
  for (int y = img.height() - 1; y >= 0 && lowest < 0; --y)
    for (int x = 0; x < img.width(); ++x)
      if (is_beat_red(img.at(x, y))) {
        lowest = y;
        break;
      }
  if (lowest < 0) return 0;
  int lines = 0;
  bool in_line = false;
  for (int x = 0; x < img.width(); ++x) {
    bool red = false;
    for (int y = std::max(0, lowest - 12); y <= lowest; ++y) red = red || is_beat_red(img.at(x, y));
    lines += red && !in_line;
    in_line = red;
  }
  return lines;
}
#endif

BeatsFigureConfig sized(int width_px, int height_px) {
  BeatsFigureConfig c;
  c.width_px = width_px;
  c.height_px = height_px;
  return c;
}

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    audio::SynthConfig c;
    c.bpm = 140;
    c.duration_s = 8;
    track_ = audio::synth_track(c);
    beats_.times_s = track_.beats_s;  // 0.5 + k * 60/140 < 8: 18 beats
    beats_.bpm = 140;
    beats_.duration_s = 8;
  }
  test::TempDir dir_;
  audio::SynthTrack track_;
  beat::Beats beats_;
};

TEST_F(PlotTest, BeatsFigureHasTheDefaultSizeAndIsDrawn) {
  const std::string png = dir_.file("fig2.png");
  BeatsFigureConfig cfg;
  cfg.source_name = "synth.wav";
  plot_beats_figure(png, track_.samples, track_.sample_rate, beats_, cfg);
  const PngSize size = png_size(png);
  EXPECT_EQ(size.width, 1600);
  EXPECT_EQ(size.height, 1000);
  EXPECT_EQ(files_in(dir_.path()), std::vector<std::string>{"fig2.png"});  // no temp file left
#ifdef ROBODANCE_TEST_PIXELS
  const Image img(png);
  EXPECT_GT(img.luminance_variance(), 500.0);
  ASSERT_EQ(track_.beats_s.size(), 18u);
  EXPECT_EQ(count_beat_lines(img), 18);
#endif
}

TEST_F(PlotTest, BeatLinesAreTheBeatsGiven) {
  beat::Beats some = beats_;
  some.times_s = {1.0, 2.0, 3.5, 6.0, 7.9};
  const std::string png = dir_.file("five.png");
  plot_beats_figure(png, track_.samples, track_.sample_rate, some);
#ifdef ROBODANCE_TEST_PIXELS
  EXPECT_EQ(count_beat_lines(Image(png)), 5);
#endif
  // A zoomed span shows only the beats inside it.
  BeatsFigureConfig zoom;
  zoom.start_s = 1.5;
  zoom.end_s = 6.5;
  plot_beats_figure(png, track_.samples, track_.sample_rate, some, zoom);
#ifdef ROBODANCE_TEST_PIXELS
  EXPECT_EQ(count_beat_lines(Image(png)), 3);
#endif
}

TEST_F(PlotTest, GivenOnsetFunctionIsDrawnInsteadOfTheFlux) {
  std::vector<float> odf(std::size_t(8.0 * 44100.0 / 512.0));
  for (std::size_t i = 0; i < odf.size(); ++i) odf[i] = float(i % 43 == 0);  // a pulse every 0.5 s
  const std::string computed = dir_.file("flux.png"), given = dir_.file("odf.png");
  plot_beats_figure(computed, track_.samples, track_.sample_rate, beats_);
  BeatsFigureConfig cfg = sized(900, 560);
  cfg.log_frequency = true;
  plot_beats_figure(given, track_.samples, track_.sample_rate, beats_, odf, 44100.0 / 512.0, cfg);
  const PngSize size = png_size(given);
  EXPECT_EQ(size.width, 900);
  EXPECT_EQ(size.height, 560);
  EXPECT_NE(fs::file_size(computed), fs::file_size(given));
}

TEST_F(PlotTest, ReplacesAnExistingFigure) {
  const std::string png = dir_.file("again.png");
  plot_beats_figure(png, track_.samples, track_.sample_rate, beats_, sized(800, 500));
  plot_beats_figure(png, track_.samples, track_.sample_rate, beats_, sized(640, 480));
  EXPECT_EQ(png_size(png).width, 640);
  EXPECT_EQ(files_in(dir_.path()), std::vector<std::string>{"again.png"});
}

TEST_F(PlotTest, SilenceStillMakesAFigure) {
  const std::vector<float> silence(44100 * 2, 0.0f);
  beat::Beats none;
  none.silent = true;
  const std::string png = dir_.file("silent.png");
  plot_beats_figure(png, silence, 44100, none, sized(800, 500));
  EXPECT_EQ(png_size(png).height, 500);
}

TEST_F(PlotTest, UnwritablePathThrowsNamingIt) {
  const std::string missing = dir_.file("no-such-folder/fig.png");
  EXPECT_EQ(error_of([&] { plot_beats_figure(missing, track_.samples, track_.sample_rate, beats_); }),
            missing + ": folder " + dir_.file("no-such-folder") + " does not exist");
  const std::string under_file = dir_.file("plain.txt");
  std::ofstream(under_file) << "x";
  const std::string bad = under_file + "/fig.png";
  EXPECT_NE(error_of([&] { plot_learning_curve(bad, std::vector<double>{1.0}, 1, "t"); }).find(bad + ": "),
            std::string::npos);
  EXPECT_EQ(error_of([&] { plot_learning_curve(dir_.path().string(), std::vector<double>{1.0}, 1, "t"); }),
            dir_.path().string() + ": is a directory");
  EXPECT_EQ(files_in(dir_.path()), std::vector<std::string>{"plain.txt"});
}

TEST_F(PlotTest, RejectsBadArguments) {
  const std::string png = dir_.file("bad.png");
  EXPECT_EQ(error_of([&] { plot_beats_figure(png, track_.samples, track_.sample_rate, beats_, sized(10, 500)); }),
            png + ": width_px must be in 320..8000, got 10");
  EXPECT_EQ(error_of([&] { plot_beats_figure(png, {}, 44100, beats_); }), png + ": no audio samples to plot");
  EXPECT_EQ(error_of([&] {
              plot_beats_figure(png, track_.samples, track_.sample_rate, beats_, std::vector<float>{1.0f}, 0.0);
            }),
            png + ": the onset function's rate must be > 0 Hz, got 0");
  EXPECT_EQ(error_of([&] { plot_learning_curve(png, std::vector<double>{1.0, 2.0}, 0, "t"); }),
            png + ": the moving-average window must be >= 1 move, got 0");
  EXPECT_EQ(error_of([&] { plot_learning_curve(png, std::vector<double>{1.0, std::nan("")}, 5, "t"); }),
            png + ": reward of move 2 is not finite");
  EXPECT_FALSE(fs::exists(png));
}

TEST_F(PlotTest, LearningCurveShowsTheMovingAverage) {
  // Penalties first, rewards later: the average line climbs from -1 to +2.
  std::vector<double> reward(300);
  for (std::size_t i = 0; i < reward.size(); ++i) reward[i] = i < 150 ? -1.0 : 2.0;
  const std::string png = dir_.file("curve.png");
  plot_learning_curve(png, reward, 20, "Q-learning on 100 BPM");
  const PngSize size = png_size(png);
  EXPECT_EQ(size.width, 1200);
  EXPECT_EQ(size.height, 700);
#ifdef ROBODANCE_TEST_PIXELS
  const Image img(png);
  EXPECT_GT(img.luminance_variance(), 300.0);
  // Mean height of the orange line in the left and right quarters of the image.
  double left_y = 0, right_y = 0;
  int left_n = 0, right_n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      if (!is_average_orange(img.at(x, y))) continue;
      if (x < img.width() / 4) left_y += y, ++left_n;
      if (x > 3 * img.width() / 4) right_y += y, ++right_n;
    }
  ASSERT_GT(left_n, 50);
  ASSERT_GT(right_n, 50);
  EXPECT_GT(left_y / left_n, right_y / right_n + 200.0);  // image y grows downwards: right is higher
#endif
}

TEST_F(PlotTest, EmptyLearningCurveStillDrawsTheAxes) {
  const std::string png = dir_.file("empty.png");
  CurveFigureConfig cfg;
  cfg.width_px = 640;
  cfg.height_px = 400;
  plot_learning_curve(png, {}, 10, "nothing yet", cfg);
  const PngSize size = png_size(png);
  EXPECT_EQ(size.width, 640);
  EXPECT_EQ(size.height, 400);
}

}  // namespace
}  // namespace robodance::dance
