// robodance_bench_learned_levels: how the learned tracker's metrical level
// depends on the beat DBN's settings (tempo-head weight, observation lambda,
// beat region width, transition lambda).
// Runs the network (or ensemble: train/join_networks.py) once per file
// (--causal: once more per setting, through the live tracker), decodes its
// activations at every setting asked for, and prints per
// folder (a development set each), and for all of them together, and per
// setting the mean F-measure (mir_eval's: beats before 5 s dropped,
// +-70 ms), how many files came out at double, half or another level
// (median beat interval against the annotation's, 8 % tolerance), and the
// downbeats' mean F-measure over the files that have NAME.downbeats.
// It also prints how strongly the network marks the off-beats (the
// midpoints between annotated beats, where a pulse at twice the tempo puts
// its extra beats) against the beats: the mean over the files of the ratio of
// the beat activation's mean peak (+-1 frame) at each.
// --level-rules adds, per setting, a row where the multifeature method's
// metrical-level rules (src/beat/multifeature/level.cpp, tuned on the synth
// corpus) may halve or double the DBN's level: the DBN decodes again with its
// tempo range narrowed to +-30 % around the new level.
// --causal scores the live path instead (`--realtime`, `live`): the causal
// network (the default one, or --model FILE) through LearnedTracker, the DBN
// filtered forward, every beat as announced.
//
//   robodance_bench_learned_levels [--model FILE] [--causal] [--weights 0,0.05] [--lambdas 16,24]
//                                  [--regions 0,3] [--transitions 100,200] [--level-rules] DIR...
//
// DIR holds NAME.{wav,flac,ogg,mp3} with NAME.beats (the corpora of
// ../shared/corpus and train/render_midi.py's renders). The weights are
// chosen on development sets (held-out MIDI, synth), never on the
// recordings the README reports as validation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/error.hpp"
#include "detail.hpp"  // src/beat/multifeature: the level rules under test

namespace {
namespace fs = std::filesystem;
using namespace robodance;

std::vector<double> read_beats(const fs::path& p) {
  std::ifstream f(p);
  std::vector<double> out;
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    double t;
    if (s >> t) out.push_back(t);
  }
  return out;
}

double f_measure(std::vector<double> ref, std::vector<double> est) {
  auto trim = [](std::vector<double>& v) { v.erase(v.begin(), std::lower_bound(v.begin(), v.end(), 5.0)); };
  trim(ref), trim(est);
  if (ref.empty() || est.empty()) return 0.0;
  // Greedy one-to-one matching in time order equals mir_eval's maximum
  // matching when the window (70 ms) is under half the beat interval.
  std::size_t i = 0, j = 0, hits = 0;
  while (i < ref.size() && j < est.size()) {
    const double d = est[j] - ref[i];
    if (std::abs(d) <= 0.07) ++hits, ++i, ++j;
    else if (d < 0) ++j;
    else ++i;
  }
  const double p = double(hits) / double(est.size()), r = double(hits) / double(ref.size());
  return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
}

// Mean activation peak (+-1 frame) at the off-beats over that at the beats.
double offbeat_ratio(const beat::Activations& act, const std::vector<double>& ref) {
  auto peak = [&](double t) {
    const long k = std::lround((t - act.frame_offset_s) * act.frame_rate_hz);
    float m = 0.0f;
    for (long j = std::max(k - 1, 0L); j <= k + 1 && j < long(act.frames()); ++j) m = std::max(m, act.beat[std::size_t(j)]);
    return double(m);
  };
  double on = 0.0, off = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    on += peak(ref[i]);
    if (i + 1 < ref.size()) off += peak(0.5 * (ref[i] + ref[i + 1]));
  }
  return ref.size() < 2 || on <= 0.0 ? 0.0 : (off / double(ref.size() - 1)) / (on / double(ref.size()));
}

double median_interval(const std::vector<double>& b) {
  std::vector<double> d;
  for (std::size_t k = 1; k < b.size(); ++k) d.push_back(b[k] - b[k - 1]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// The DBN's beats moved by the multifeature level rules (halve or double; the
// rules' 3/2 answer is left alone), or `b` itself when they keep the level.
beat::Beats with_level_rules(const beat::Beats& b, const beat::Activations& act, double dur, beat::LearnedConfig cfg,
                             const beat::OnsetFeatures& f, std::span<const float> odf,
                             const beat::MultifeatureConfig& mc) {
  std::vector<double> frames;  // the multifeature frames of the beats
  for (double t : b.times_s) frames.push_back((t + mc.latency_s) * f.frame_rate_hz);
  const double factor = beat::detail::level_change(beat::detail::level_stats(f, odf, frames, mc), b.bpm, mc.level);
  if (factor != 0.5 && factor != 2.0) return b;
  constexpr double range = 1.3;  // the new level +-30 %: room for the file's tempo changes
  cfg.dbn.min_bpm = b.bpm * factor / range;
  cfg.dbn.max_bpm = b.bpm * factor * range;
  return beat::beats_from_activations(act, dur, cfg);
}

}  // namespace

int main(int argc, char** argv) {
  std::string model;
  std::vector<double> weights, lambdas, regions, transitions;  // empty: the decoder's own default
  std::vector<fs::path> dirs;
  bool level_rules = false, causal = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto list = [&](std::vector<double>& v) {
      v.clear();
      std::stringstream s(argv[++i]);
      for (std::string w; std::getline(s, w, ',');) v.push_back(std::stod(w));
    };
    if (a == "--model" && i + 1 < argc) {
      model = argv[++i];
    } else if (a == "--weights" && i + 1 < argc) {
      list(weights);
    } else if (a == "--lambdas" && i + 1 < argc) {
      list(lambdas);
    } else if (a == "--regions" && i + 1 < argc) {
      list(regions);
    } else if (a == "--transitions" && i + 1 < argc) {
      list(transitions);
    } else if (a == "--causal") {
      causal = true;
    } else if (a == "--level-rules") {
      level_rules = true;
    } else {
      dirs.push_back(a);
    }
  }
  if (dirs.empty() || (causal && level_rules)) {
    std::cerr << "usage: robodance_bench_learned_levels [--model FILE] [--causal] [--weights W,W,...] "
                 "[--lambdas L,L,...] [--regions R,R,...] [--transitions T,T,...] [--level-rules (not with --causal)] DIR...\n";
    return 2;
  }
  // The offline decoder's defaults, or the live tracker's (its filter's beat region differs).
  const beat::BeatDbnConfig base = causal ? beat::LearnedTrackerConfig{}.dbn : beat::LearnedConfig{}.dbn;
  // The live filter reads no tempo head: one weight, not the offline sweep's
  // five identical (and each a whole causal run) decodes.
  if (weights.empty()) weights = causal ? std::vector<double>{0.0} : std::vector<double>{0.0, 0.02, 0.05, 0.1, 0.2};
  if (lambdas.empty()) lambdas = {double(base.observation_lambda)};
  if (regions.empty()) regions = {double(base.beat_region_frames)};
  if (transitions.empty()) transitions = {base.transition_lambda};
  try {
    const auto net = !model.empty() ? beat::BeatNetwork::load(model)
                     : causal       ? beat::BeatNetwork::load_default_causal()
                                    : beat::BeatNetwork::load_default();
    if (!net->has_tempo_head()) std::cerr << "note: this network has no tempo head; every weight decodes alike\n";
    struct Setting {
      double weight, lambda, region, transition;
      bool rules;
    };
    std::vector<Setting> settings;
    for (double t : transitions)
      for (double r : regions)
        for (double l : lambdas)
          for (double w : weights) {
            settings.push_back({w, l, r, t, false});
            if (level_rules) settings.push_back({w, l, r, t, true});
          }
    const beat::MultifeatureConfig mc;
    struct Row {
      double f = 0, down_f = 0;
      int files = 0, dbl = 0, half = 0, other = 0, down_files = 0;
    };
    // Per folder (a development set each), then all of them together.
    std::vector<std::vector<Row>> rows(dirs.size() + 1, std::vector<Row>(settings.size()));
    std::vector<double> offbeat(dirs.size() + 1, 0.0);  // sums of offbeat_ratio()
    for (std::size_t d = 0; d < dirs.size(); ++d) {
      const fs::path& dir = dirs[d];
      std::vector<fs::path> audio;
      for (const auto& e : fs::directory_iterator(dir)) {
        const auto ext = e.path().extension().string();
        if ((ext == ".wav" || ext == ".flac" || ext == ".ogg" || ext == ".mp3") &&
            fs::exists(fs::path(e.path()).replace_extension(".beats")))
          audio.push_back(e.path());
      }
      std::sort(audio.begin(), audio.end());
      for (const auto& path : audio) {
        const auto ref = read_beats(fs::path(path).replace_extension(".beats"));
        const auto down_path = fs::path(path).replace_extension(".downbeats");
        const auto ref_down = fs::exists(down_path) ? read_beats(down_path) : std::vector<double>{};
        const auto samples = audio::load_mono(path.string(), net->features().sample_rate);
        // A causal network run over the whole file gives the activations the
        // live tracker sees, frame by frame: the ratio below holds for both.
        const beat::Activations act = net->run(beat::log_spectrogram(samples, net->features()));
        const double dur = double(samples.size()) / net->features().sample_rate, ref_iv = median_interval(ref);
        beat::OnsetFeatures onset;
        std::vector<float> odf;
        if (level_rules) {
          beat::MultifeatureOnset o(mc);
          o.push_samples(mc.sample_rate == net->features().sample_rate
                             ? samples
                             : audio::load_mono(path.string(), mc.sample_rate));
          onset = o.features();
          odf = beat::onset_function(onset, mc);
        }
        std::printf("%-40s", path.filename().string().c_str());
        const double r = offbeat_ratio(act, ref);
        offbeat[d] += r, offbeat[dirs.size()] += r;
        std::printf(" off/beat %.2f", r);
        auto score = [&](std::size_t setting, const beat::Beats& b) {
          const double f = f_measure(ref, b.times_s), ratio = median_interval(b.times_s) / ref_iv;
          const bool down = !causal && !ref_down.empty();
          const double down_f = down ? f_measure(ref_down, b.downbeats_s) : 0.0;
          const char* level = "";
          int Row::*count = nullptr;
          if (std::abs(ratio - 0.5) < 0.04) count = &Row::dbl, level = "x2";
          else if (std::abs(ratio - 2.0) < 0.16) count = &Row::half, level = "/2";
          else if (std::abs(ratio - 1.0) > 0.08) count = &Row::other, level = "?";
          for (Row* row : {&rows[d][setting], &rows[dirs.size()][setting]}) {
            row->f += f, ++row->files;
            if (down) row->down_f += down_f, ++row->down_files;
            if (count) ++(row->*count);
          }
          std::printf(" %5.3f%-2s", f, level);
        };
        // A --level-rules row follows its plain row and starts from the same decode.
        for (std::size_t w = 0; w < settings.size(); w += level_rules ? 2 : 1) {
          beat::LearnedConfig cfg;
          cfg.dbn = base;
          cfg.dbn.tempo_head_weight = settings[w].weight;
          cfg.dbn.observation_lambda = int(settings[w].lambda);
          cfg.dbn.beat_region_frames = int(settings[w].region);
          cfg.dbn.transition_lambda = settings[w].transition;
          beat::LearnedTrackerConfig live;
          live.dbn = cfg.dbn;
          const beat::Beats b = causal ? beat::track_learned_causal(samples, net, live)
                                       : beat::beats_from_activations(act, dur, cfg);
          score(w, b);
          if (level_rules) score(w + 1, with_level_rules(b, act, dur, cfg, onset, odf, mc));
        }
        std::printf("\n");
        std::fflush(stdout);
      }
    }
    std::printf("\n| set | decoding | networks | observation_lambda | beat_region_frames | transition_lambda | "
                "tempo_head_weight | level rules | files | mean F | double | half | other level | downbeat F (files) | "
                "off-beat / beat activation |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (std::size_t d = 0; d < rows.size(); ++d) {
      if (d == dirs.size() && dirs.size() == 1) break;  // "all" would repeat the one folder
      fs::path dir = d < dirs.size() ? dirs[d] : fs::path("all");
      if (dir.filename().empty()) dir = dir.parent_path();  // "valid/"
      const std::string set = dir.filename().string();
      for (std::size_t w = 0; w < settings.size(); ++w) {
        const Row& r = rows[d][w];
        char ratio[16] = "";
        if (r.files) std::snprintf(ratio, sizeof ratio, "%.3f", offbeat[d] / r.files);
        std::printf("| %s | %s | %zu | %g | %g | %g | %g | %s | %d | %.3f | %d | %d | %d | %.3f (%d) | %s |\n", set.c_str(),
                    causal ? "causal" : "offline", net->members(), settings[w].lambda, settings[w].region,
                    settings[w].transition, settings[w].weight, settings[w].rules ? "yes" : "no", r.files,
                    r.files ? r.f / r.files : 0.0, r.dbl, r.half, r.other,
                    r.down_files ? r.down_f / r.down_files : 0.0, r.down_files, ratio);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "robodance_bench_learned_levels: " << e.what() << "\n";
    return 1;
  }
}
