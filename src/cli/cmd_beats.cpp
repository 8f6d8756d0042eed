// robodance beats | tempo | plot: the paper's first system on the command line.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/beats.hpp"
#include "robodance/beat/onset.hpp"
#include "robodance/beat/stft.hpp"
#include "robodance/dance/plot.hpp"
#include "robodance/error.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::cli {
namespace {

struct BeatOptions {
  std::vector<std::string> files;
  std::string format = "txt";
  std::string method = "default";
  bool realtime = false;
  int jobs = 1;
  std::string output;
};

void add_analysis_options(CLI::App* cmd, BeatOptions& o) {
  cmd->add_option("FILE", o.files, "Audio files (WAV, FLAC, Ogg Vorbis, Opus, MP3, M4A/AAC, WebM, WMA, a video's audio); - for standard input")->required();
  cmd->add_option("--method", o.method,
                  "paper: the paper's Davies two-state tracker; multifeature: multi-band onsets and joint "
                  "tempo/phase decoding over the whole file; learned: a trained beat network and a tempo-phase DBN; "
                  "committee: learned, its causal tracker and multifeature, keeping the beats the others agree with most; "
                  "default: " + std::string(beat::to_string(beat::default_method)))
      ->check(CLI::IsMember(beat::method_names()))
      ->capture_default_str();
  cmd->add_flag("--realtime", o.realtime,
                "The causal streaming tracker's beats, as live predicts them: the causal beat network filtered "
                "forward by the DBN, or with --method paper the paper's two-state model (each beat predicted "
                "from the past 6 s)");
  cmd->add_option("-j,--jobs", o.jobs, "Files analysed in parallel")->transform(int_range(1, 64))->capture_default_str();
}

beat::AnalyseConfig analyse_config(const BeatOptions& o) {
  beat::AnalyseConfig cfg;
  cfg.method = beat::parse_method(o.method);
  cfg.realtime = o.realtime;
  cfg.parallel = cores_to_spare(std::min(o.jobs, int(o.files.size())));
  return cfg;
}

nlohmann::json to_json(const std::string& file, const beat::Beats& b, const beat::AnalyseConfig& cfg) {
  nlohmann::json j;
  j["file"] = file;
  j["method"] = cfg.realtime ? "realtime" : beat::to_string(cfg.method);
  if (cfg.realtime) j["causal_tracker"] = beat::causal_is_learned(cfg.method) ? "learned" : "paper";
  j["bpm"] = std::round(b.bpm * 100.0) / 100.0;
  j["meter"] = b.meter;
  j["duration"] = b.duration_s;
  auto round_ms = [](double t) { return std::round(t * 1000.0) / 1000.0; };
  j["beats"] = nlohmann::json::array();
  for (double t : b.times_s) j["beats"].push_back(round_ms(t));
  j["downbeats"] = nlohmann::json::array();
  for (double t : b.downbeats_s) j["downbeats"].push_back(round_ms(t));
  j["tempo_curve"] = nlohmann::json::array();
  for (const auto& p : b.tempo_curve) j["tempo_curve"].push_back({round_ms(p.time_s), std::round(p.bpm * 100.0) / 100.0});
  j["silent"] = b.silent;
  if (!b.kept_tracker.empty()) j["kept_tracker"] = b.kept_tracker;
  return j;
}

// A tempo to print: the paper's tracker on a clip shorter than its first
// analysis has onsets (not silent) but no beat, and a bpm of 0.
bool has_tempo(const beat::Beats& b) { return !b.silent && b.bpm > 0.0; }

// Two names of one pipe ("-" and /dev/stdin, a FIFO given twice) would each
// get a part of what comes through it.
void check_pipes_read_once(const std::vector<std::string>& files) {
  std::vector<std::pair<std::pair<dev_t, ino_t>, std::string>> seen;
  for (const std::string& f : files) {
    struct stat st {};
    if (::stat(audio::input_file(f).c_str(), &st) != 0) continue;
    if (S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) continue;  // a file can be read twice
    const std::string name = audio::input_name(f);
    for (const auto& [id, other] : seen)
      if (id == std::pair(st.st_dev, st.st_ino))
        throw Error(name, (other == name ? "given more than once" : "the same pipe as " + other) +
                              ": a pipe can be read once");
    seen.push_back({{st.st_dev, st.st_ino}, name});
  }
}

// Analyses every file (in parallel), reports the bad ones, keeps the good.
std::vector<std::optional<beat::Beats>> analyse_all(const BeatOptions& o, int& failed) {
  check_outputs(o.files, {o.output});
  check_pipes_read_once(o.files);
  beat::AnalyseConfig cfg = analyse_config(o);
  std::vector<std::optional<beat::Beats>> results(o.files.size());
  Progress progress("analysing", int(o.files.size()));
  // One long file: progress through the file, in percent (several: per file).
  Progress within("analysing " + (o.files.empty() ? std::string() : audio::input_name(o.files[0])), 100);
  int last_percent = -1;
  if (o.files.size() == 1)
    cfg.on_progress = [&](double read_s, double duration_s) {
      const int percent = duration_s > 0 ? std::min(100, int(100.0 * read_s / duration_s)) : 0;
      if (percent != last_percent && duration_s > 60.0) within.update(percent, "%");
      last_percent = percent;
    };
  failed = run_parallel(
      int(o.files.size()), o.jobs, [&](int i) { results[i] = beat::analyse_file(o.files[i], cfg); },
      o.files.size() > 1 ? &progress : nullptr, &o.files);
  within.finish();
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (!results[i]) continue;
    const std::string name = audio::input_name(o.files[i]);
    if (results[i]->silent)
      std::cerr << "robodance: " << name << ": silence or a steady sound (no onsets to follow): no beats\n";
    else if (!has_tempo(*results[i]))
      std::cerr << "robodance: " << name << ": no beat found in its " << util::fixed(results[i]->duration_s, 1)
                << " s (too short to follow a beat?)\n";
  }
  return results;
}

void run_beats(const BeatOptions& o) {
  int failed = 0;
  const auto results = analyse_all(o, failed);
  const beat::AnalyseConfig cfg = analyse_config(o);
  const bool many = o.files.size() > 1;
  std::ostringstream out;
  if (o.format == "json") {
    nlohmann::json all = nlohmann::json::array();
    for (std::size_t i = 0; i < results.size(); ++i)
      if (results[i]) all.push_back(to_json(o.files[i], *results[i], cfg));
    out << (many ? all.dump(2) : (all.empty() ? std::string("null") : all[0].dump(2))) << "\n";
  } else if (o.format == "csv") {
    out << (many ? "file,beat,time_s\n" : "beat,time_s\n");
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (!results[i]) continue;
      int k = 0;
      // A name may hold a comma, a quote or a line break: quoted, it stays one field.
      const std::string file = many ? csv_field(o.files[i]) + "," : std::string();
      for (double t : results[i]->times_s) out << file << ++k << "," << util::fixed(t) << "\n";
    }
  } else {
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (!results[i]) continue;
      for (double t : results[i]->times_s) out << (many ? o.files[i] + "\t" : "") << util::fixed(t) << "\n";
    }
  }
  emit(o.output, out.str());
  if (failed) throw ExitStatus{1};
}

void run_tempo(const BeatOptions& o) {
  int failed = 0;
  const auto results = analyse_all(o, failed);
  std::ostringstream out;
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (!results[i]) continue;
    const std::string bpm = has_tempo(*results[i]) ? util::fixed(results[i]->bpm, 1) : std::string("nan");
    out << (o.files.size() > 1 ? o.files[i] + "\t" : "") << bpm << "\n";
  }
  emit(o.output, out.str());
  if (failed) throw ExitStatus{1};
}

}  // namespace

void register_beat_commands(CLI::App& app) {
  static BeatOptions beats, tempo;
  auto* b = app.add_subcommand("beats", "Print the beat times of music files, one time in seconds a line");
  add_analysis_options(b, beats);
  b->add_option("--format", beats.format, "txt: one time a line; csv; json: bpm, beats, tempo_curve, meter")
      ->check(CLI::IsMember({"txt", "csv", "json"}))
      ->capture_default_str();
  b->add_option("-o,--output", beats.output, "Write to this file instead of standard output");
  b->callback([] { run_beats(beats); });

  auto* t = app.add_subcommand("tempo", "Print the tempo (BPM) of music files: 'BPM', or 'FILE<TAB>BPM' for several");
  add_analysis_options(t, tempo);
  t->add_option("-o,--output", tempo.output, "Write to this file instead of standard output");
  t->callback([] { run_tempo(tempo); });

  static std::string plot_file, plot_out, plot_method = "default";
  auto* p = app.add_subcommand("plot", "Draw the paper's Figure 2 for a file: waveform, STFT, onset function, beats");
  p->add_option("FILE", plot_file, "Audio file (- for standard input redirected from a file)")->required();
  p->add_option("-o,--output", plot_out, "PNG to write")->required();
  p->add_option("--method", plot_method, "Beat method")->check(CLI::IsMember(beat::method_names()));
  p->callback([] {
    check_outputs({plot_file}, {plot_out});
    check_read_twice(plot_file, "plot reads the music twice (its beats, then its waveform)");
    beat::AnalyseConfig cfg;
    cfg.method = beat::parse_method(plot_method);
    cfg.parallel = cores_to_spare(1);
    const beat::Beats found = beat::analyse_file(plot_file, cfg);
    const std::vector<float> audio = audio::load_mono(plot_file, cfg.sample_rate);
    // Panel (c) is the paper's complex-domain onset function, as in its Figure 2.
    beat::Stft stft;
    beat::ComplexDomainOnset onset({.bins = stft.config().bins()});
    const std::size_t hop = std::size_t(stft.config().hop);
    std::vector<float> odf;
    for (std::size_t i = 0; i + hop <= audio.size(); i += hop)
      odf.push_back(onset.push(stft.push(std::span<const float>(audio).subspan(i, hop))));
    dance::BeatsFigureConfig fig;
    fig.source_name = std::filesystem::path(plot_file).filename().string();
    const double odf_rate_hz = double(stft.config().sample_rate) / stft.config().hop;
    dance::plot_beats_figure(plot_out, audio, cfg.sample_rate, found, odf, odf_rate_hz, fig);
  });
}

}  // namespace robodance::cli
