#include "support/test_support.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "robodance/error.hpp"

namespace robodance::test {
namespace fs = std::filesystem;

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "robodance-test-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot make a temp dir");
  path_ = tmpl;
}
TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::optional<fs::path> shared_dir() {
  if (const char* env = std::getenv("ROBODANCE_SHARED_DIR"); env && *env) {
    if (fs::is_directory(env)) return fs::path(env);
    return std::nullopt;
  }
  fs::path p = ROBODANCE_SHARED_DIR;
  if (fs::is_directory(p)) return fs::canonical(p);
  return std::nullopt;
}

std::vector<double> beat_grid(double bpm, double duration_s, double first_beat_s) {
  std::vector<double> t;
  for (double b = first_beat_s; b < duration_s; b += 60.0 / bpm) t.push_back(b);
  return t;
}

namespace {
void add_burst(std::vector<float>& x, int sr, double at_s, double freq, double amp, double decay_s, double len_s,
               std::mt19937* noise = nullptr, double noise_amp = 0.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  const long start = std::lround(at_s * sr);
  const long len = std::lround(len_s * sr);
  for (long i = 0; i < len && start + i < long(x.size()); ++i) {
    if (start + i < 0) continue;
    const double t = double(i) / sr;
    double v = amp * std::exp(-t / decay_s) * std::sin(2.0 * std::numbers::pi * freq * t);
    if (noise) v += noise_amp * std::exp(-t / decay_s) * n(*noise);
    x[start + i] += float(v);
  }
}
}  // namespace

std::vector<float> click_track(double bpm, double duration_s, int sample_rate, double first_beat_s,
                               int accent_every) {
  std::vector<float> x(std::size_t(duration_s * sample_rate), 0.0f);
  int k = 0;
  for (double b : beat_grid(bpm, duration_s, first_beat_s)) {
    const double amp = (accent_every > 0 && k % accent_every == 0) ? 0.8 : 0.4;
    add_burst(x, sample_rate, b, 1500.0, amp, 0.004, 0.010);
    ++k;
  }
  return x;
}

std::vector<float> drum_pattern(double bpm, double duration_s, int sample_rate, double first_beat_s,
                                int beats_per_bar, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<float> x(std::size_t(duration_s * sample_rate), 0.0f);
  const double period = 60.0 / bpm;
  int k = 0;
  for (double b : beat_grid(bpm, duration_s, first_beat_s)) {
    const int in_bar = k % beats_per_bar;
    if (beats_per_bar == 3) {
      if (in_bar == 0) add_burst(x, sample_rate, b, 60.0, 0.7, 0.08, 0.25);
      else add_burst(x, sample_rate, b, 200.0, 0.25, 0.05, 0.15, &rng, 0.3);
    } else if (in_bar % 2 == 0) {
      add_burst(x, sample_rate, b, 60.0, 0.7, 0.08, 0.25);  // kick
    } else {
      add_burst(x, sample_rate, b, 200.0, 0.3, 0.05, 0.15, &rng, 0.4);  // snare
    }
    add_burst(x, sample_rate, b, 8000.0, 0.0, 0.01, 0.03, &rng, 0.08);            // hat on the beat
    add_burst(x, sample_rate, b + period / 2, 8000.0, 0.0, 0.01, 0.03, &rng, 0.06);  // hat on the off-beat
    ++k;
  }
  std::normal_distribution<double> n(0.0, 0.002);
  for (auto& v : x) v += float(n(rng));
  return x;
}

double beat_f_measure(const std::vector<double>& reference, const std::vector<double>& estimate, double tol_s) {
  if (reference.empty() && estimate.empty()) return 1.0;
  if (reference.empty() || estimate.empty()) return 0.0;
  std::vector<bool> used(estimate.size(), false);
  std::size_t hits = 0;
  for (double r : reference) {
    for (std::size_t j = 0; j < estimate.size(); ++j) {
      if (!used[j] && std::abs(estimate[j] - r) <= tol_s) {
        used[j] = true;
        ++hits;
        break;
      }
    }
  }
  const double p = double(hits) / estimate.size(), rcl = double(hits) / reference.size();
  return (p + rcl) > 0 ? 2 * p * rcl / (p + rcl) : 0.0;
}

std::size_t count_near(const std::vector<double>& points, const std::vector<double>& targets, double tol_s) {
  return std::size_t(std::count_if(points.begin(), points.end(), [&](double p) {
    return std::any_of(targets.begin(), targets.end(), [&](double t) { return std::abs(t - p) <= tol_s; });
  }));
}

CommandResult run_command(const std::string& cmd) {
  TempDir dir;
  const std::string out = dir.file("out"), err = dir.file("err");
  const std::string full = cmd + " >" + out + " 2>" + err + " </dev/null";
  CommandResult r;
  const int raw = std::system(full.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + (WIFSIGNALED(raw) ? WTERMSIG(raw) : 0);
  auto slurp = [](const std::string& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace robodance::test
