// robodance example: the bundled example music, synthesised by the project
// at an exact tempo (its beat times are known, so the output can be checked).

#include <limits>

#include "common.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::cli {

void register_example_command(CLI::App& app) {
  static audio::SynthConfig cfg;
  static std::string out, beats_out;
  static double bpm_end = 0.0;
  auto* e = app.add_subcommand("example", "Write the bundled example track: a drum-and-bass loop at a known tempo");
  e->add_option("-o,--output", out, "WAV file to write")->required();
  e->add_option("--bpm", cfg.bpm, "Tempo [BPM]")->check(real_range(30.0, 300.0))->capture_default_str();
  e->add_option("--bpm-end", bpm_end, "Tempo at the end, for a linear tempo change [BPM]")->check(real_range(30.0, 300.0));
  e->add_option("--duration", cfg.duration_s, "Length [s]")->check(real_range(1.0, 3600.0))->capture_default_str();
  e->add_option("--meter", cfg.beats_per_bar, "Beats per bar (3 or 4)")->check(CLI::IsMember({3, 4}))->capture_default_str();
  e->add_option("--seed", cfg.seed, "Random seed of the arrangement")
      ->transform(seed_range(std::numeric_limits<unsigned>::max()))
      ->capture_default_str();
  e->add_option("--beats", beats_out, "Also write the true beat times here, one a line");
  e->callback([] {
    check_outputs({}, {out, beats_out});
    audio::SynthConfig c = cfg;
    if (bpm_end > 0) c.bpm_end = bpm_end;
    const audio::SynthTrack track = audio::synth_track(c);
    audio::write_wav(out, track.samples, c.sample_rate, 1);
    if (!beats_out.empty()) {
      std::string s;
      for (double t : track.beats_s) s += util::fixed(t) + "\n";
      util::write_text_atomic(beats_out, s);
    }
  });
}

}  // namespace robodance::cli
