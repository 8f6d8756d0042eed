// How many onsets each file has by the rules that give a steady sound no
// beats (LearnedConfig::min_onsets, MultifeatureConfig::track.min_onsets,
// LearnedTrackerConfig's window), and the fewest of all the files: music
// must stay far above 4, a tone, a chord or a hum below it.
//   robodance_bench_onsets FILE...
// Columns: peaks of the offline network's beat activation reaching
// onset_activation; of the causal network's; the fewest the causal network
// has in any onset_window_s (after the first); peaks of multifeature's flux
// reaching silence_flux.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"

using namespace robodance;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: robodance_bench_onsets FILE...\n");
    return 2;
  }
  const auto offline = beat::BeatNetwork::load_default(), causal = beat::BeatNetwork::load_default_causal();
  const beat::LearnedConfig lcfg;
  const beat::LearnedTrackerConfig tcfg;
  const beat::MultifeatureConfig mcfg;
  int least[4] = {1 << 30, 1 << 30, 1 << 30, 1 << 30};
  std::printf("%-48s %8s %8s %10s %8s\n", "file", "offline", "causal", "causal/win", "flux");
  for (int i = 1; i < argc; ++i) {
    try {
      const auto x = audio::load_mono(argv[i], offline->features().sample_rate);
      const auto a = offline->run(beat::log_spectrogram(x, offline->features())).beat;
      const auto c = causal->run(beat::log_spectrogram(x, causal->features())).beat;
      beat::MultifeatureOnset onset(mcfg);
      onset.push_samples(x);
      const std::size_t win = std::size_t(tcfg.onset_window_s * causal->features().frame_rate_hz());
      int in_window = -1;
      for (std::size_t s = win; s + win <= c.size(); s += win / 20) {
        const int n = beat::activation_onsets(std::span<const float>(c).subspan(s, win), tcfg.onset_activation);
        in_window = in_window < 0 ? n : std::min(in_window, n);
      }
      const int n[4] = {beat::activation_onsets(a, lcfg.onset_activation),
                        beat::activation_onsets(c, tcfg.onset_activation), in_window,
                        beat::flux_onsets(onset.features(), mcfg.track.silence_flux)};
      for (int k = 0; k < 4; ++k)
        if (n[k] >= 0) least[k] = std::min(least[k], n[k]);
      std::string name = argv[i];
      if (name.size() > 48) name = "..." + name.substr(name.size() - 45);
      std::printf("%-48s %8d %8d %10d %8d\n", name.c_str(), n[0], n[1], n[2], n[3]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  std::printf("%-48s %8d %8d %10d %8d\n", "fewest", least[0], least[1], least[2] == 1 << 30 ? -1 : least[2], least[3]);
}
