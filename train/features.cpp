// robodance_features: the learned tracker's input features of audio files,
// for the training script (train/train_beat_model.py). Training reads exactly
// what the library computes, so the two can never disagree on a feature.
//
//   robodance_features OUTDIR a.wav b.flac ...   -> OUTDIR/a.feat, OUTDIR/b.feat
//
// .feat: int32 frames, int32 bands, then frames x bands float32 (row-major,
// little-endian), frame k's window centred at k / 100 + frame_offset_s.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/error.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: robodance_features OUTDIR AUDIO...\n";
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path out_dir = argv[1];
  int failed = 0;
  for (int i = 2; i < argc; ++i) {
    const std::string path = argv[i];
    try {
      robodance::beat::SpectrogramConfig cfg;
      robodance::audio::StreamConfig scfg;
      scfg.sample_rate = cfg.sample_rate;
      robodance::audio::MonoStream stream(path, scfg);
      robodance::beat::LogSpectrogram spec(cfg);
      robodance::beat::FeatureMatrix m;
      for (auto block = stream.next(); !block.empty(); block = stream.next()) spec.push_samples(block, m);
      const std::vector<float>& data = m.data;
      const std::int32_t bands = spec.bands(), frames = std::int32_t(data.size() / std::size_t(bands));
      const fs::path out = out_dir / (fs::path(path).stem().string() + ".feat");
      const fs::path tmp = out.string() + ".tmp";
      {
        std::ofstream f(tmp, std::ios::binary);
        f.write(reinterpret_cast<const char*>(&frames), 4);
        f.write(reinterpret_cast<const char*>(&bands), 4);
        f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * sizeof(float)));
        if (!f) throw robodance::Error(tmp.string(), "write failed");
      }
      fs::rename(tmp, out);
    } catch (const std::exception& e) {
      std::cerr << "robodance_features: " << e.what() << "\n";
      ++failed;
    }
  }
  return failed ? 1 : 0;
}
