// Tests for the beat network's file loader and inference
// (src/beat/learned/network_file.cpp, network.cpp, spectrogram.cpp): files
// written here by the documented format, a plain-loop reference forward pass,
// corrupt files that must fail with a clear message, streaming == offline.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <array>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "robodance/beat/learned.hpp"
#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::beat {
namespace {

// A network of the documented architecture with random weights, kept as
// plain arrays so the test can run its own forward pass.
struct TinyNet {
  int bands = 0, channels = 3, kernel = 3, input_kernel = 3;
  bool causal = false;
  std::vector<int> dilations = {1, 2, 4};
  std::vector<std::pair<std::string, std::vector<int>>> shapes;
  std::vector<std::vector<float>> tensors;  // in file order

  // The optional tempo head (0: none).
  int tempo_hidden = 0, tempo_lo = 28, tempo_hi = 40, tempo_window = 150;

  TinyNet(bool is_causal, unsigned seed, int with_tempo_hidden = 0) : causal(is_causal), tempo_hidden(with_tempo_hidden) {
    bands = LogSpectrogram().bands();
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0f, 0.4f);
    auto add = [&](const std::string& name, std::vector<int> shape, bool positive = false) {
      std::size_t count = 1;
      for (int s : shape) count *= std::size_t(s);
      std::vector<float> v(count);
      for (float& x : v) x = positive ? 0.5f + std::abs(n(rng)) : n(rng);
      shapes.push_back({name, shape});
      tensors.push_back(v);
    };
    add("input_mean", {bands});
    add("input_std", {bands}, true);
    add("conv0.weight", {channels, bands, input_kernel});
    add("conv0.bias", {channels});
    for (std::size_t l = 0; l < dilations.size(); ++l) {
      const std::string p = "blocks." + std::to_string(l) + ".";
      add(p + "dil.weight", {channels, channels, kernel});
      add(p + "dil.bias", {channels});
      add(p + "mix.weight", {channels, channels, 1});
      add(p + "mix.bias", {channels});
    }
    add("head.weight", {2, channels, 1});
    add("head.bias", {2});
    if (tempo_hidden) {
      const int classes = tempo_hi - tempo_lo + 1;
      add("tempo.conv.weight", {tempo_hidden, channels, 1});
      add("tempo.conv.bias", {tempo_hidden});
      add("tempo.out.weight", {classes, tempo_hidden});
      add("tempo.out.bias", {classes});
    }
  }

  std::string header(const std::string& arch = "tcn") const {
    std::ostringstream h;
    h << R"({"arch":")" << arch << R"(","causal":)" << (causal ? "true" : "false") << R"(,"bands":)" << bands
      << R"(,"channels":)" << channels << R"(,"kernel":)" << kernel << R"(,"input_kernel":)" << input_kernel
      << R"(,"dilations":[)";
    for (std::size_t i = 0; i < dilations.size(); ++i) h << (i ? "," : "") << dilations[i];
    if (tempo_hidden)
      h << R"(],"outputs":["beat","downbeat","tempo"],"tempo_hidden":)" << tempo_hidden << R"(,"tempo_intervals":[)"
        << tempo_lo << "," << tempo_hi << R"(],"tempo_window":)" << tempo_window << R"(,"features":)";
    else
      h << R"(],"outputs":["beat","downbeat"],"features":)";
    h << R"({"sample_rate":44100,"frame":2048,"hop":441,)"
      << R"("min_freq_hz":30.0,"max_freq_hz":17000.0,"bands_per_octave":12,"log_gain":1000.0},"tensors":[)";
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      h << (i ? "," : "") << "[\"" << shapes[i].first << "\",[";
      for (std::size_t k = 0; k < shapes[i].second.size(); ++k) h << (k ? "," : "") << shapes[i].second[k];
      h << "]]";
    }
    h << R"(],"description":"test network"})";
    return h.str();
  }

  static std::uint64_t fnv(const std::string& s) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    return h;
  }

  std::string bytes(const std::string& hdr, std::uint32_t version = 1) const {
    std::string b = "RDBEATNN";
    auto put32 = [&](std::uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
    put32(version);
    put32(std::uint32_t(hdr.size()));
    b += hdr;
    for (const auto& t : tensors) b.append(reinterpret_cast<const char*>(t.data()), t.size() * 4);
    const std::uint64_t h = fnv(b);
    b.append(reinterpret_cast<const char*>(&h), 8);
    return b;
  }
  std::string bytes() const { return bytes(header()); }

  // The forward pass written out as plain loops, in double; with a tempo
  // head, `tempo` gets its log probabilities per row of 100 frames.
  std::vector<std::array<double, 2>> reference(const FeatureMatrix& f,
                                               std::vector<std::vector<double>>* tempo = nullptr) const {
    const int T = int(f.frames()), C = channels;
    std::size_t ti = 0;
    const auto& mean = tensors[ti++];
    const auto& sd = tensors[ti++];
    auto at = [&](const std::vector<std::vector<double>>& x, int c, int t) {
      return t < 0 || t >= T ? 0.0 : x[std::size_t(c)][std::size_t(t)];
    };
    auto offset = [&](int k, int taps, int d) { return (causal ? k - (taps - 1) : k - (taps - 1) / 2) * d; };
    auto elu = [](double v) { return v > 0 ? v : std::exp(v) - 1.0; };
    using Mat = std::vector<std::vector<double>>;
    auto make = [](int rows, int cols) { return Mat(std::size_t(rows), std::vector<double>(std::size_t(cols))); };
    Mat x = make(bands, T);
    for (int t = 0; t < T; ++t)
      for (int b = 0; b < bands; ++b)
        x[std::size_t(b)][std::size_t(t)] = (f.frame(std::size_t(t))[std::size_t(b)] - mean[std::size_t(b)]) / sd[std::size_t(b)];
    auto convolve = [&](const std::vector<std::vector<double>>& in, int in_ch, const std::vector<float>& w,
                        const std::vector<float>& bias, int taps, int d) {
      Mat out = make(C, T);
      for (int o = 0; o < C; ++o)
        for (int t = 0; t < T; ++t) {
          double s = bias[std::size_t(o)];
          for (int i = 0; i < in_ch; ++i)
            for (int k = 0; k < taps; ++k)
              s += w[std::size_t((o * in_ch + i) * taps + k)] * at(in, i, t + offset(k, taps, d));
          out[std::size_t(o)][std::size_t(t)] = s;
        }
      return out;
    };
    const auto& w0 = tensors[ti++];
    const auto& b0 = tensors[ti++];
    auto h = convolve(x, bands, w0, b0, input_kernel, 1);
    for (auto& row : h)
      for (double& v : row) v = elu(v);
    for (int d : dilations) {
      const auto& dw = tensors[ti++];
      const auto& db = tensors[ti++];
      const auto& mw = tensors[ti++];
      const auto& mb = tensors[ti++];
      auto y = convolve(h, C, dw, db, kernel, d);
      for (auto& row : y)
        for (double& v : row) v = elu(v);
      const auto z = convolve(y, C, mw, mb, 1, 1);
      for (int c = 0; c < C; ++c)
        for (int t = 0; t < T; ++t) h[std::size_t(c)][std::size_t(t)] += z[std::size_t(c)][std::size_t(t)];
    }
    const auto& hw = tensors[ti++];
    const auto& hb = tensors[ti++];
    const auto logits = [&] {
      Mat out = make(2, T);
      for (int o = 0; o < 2; ++o)
        for (int t = 0; t < T; ++t) {
          double s = hb[std::size_t(o)];
          for (int c = 0; c < C; ++c) s += hw[std::size_t(o * C + c)] * h[std::size_t(c)][std::size_t(t)];
          out[std::size_t(o)][std::size_t(t)] = s;
        }
      return out;
    }();
    if (tempo_hidden && tempo) {
      const auto& cw = tensors[ti++];
      const auto& cb = tensors[ti++];
      const auto& ow = tensors[ti++];
      const auto& ob = tensors[ti++];
      Mat u = make(tempo_hidden, T);
      for (int j = 0; j < tempo_hidden; ++j)
        for (int t = 0; t < T; ++t) {
          double s = cb[std::size_t(j)];
          for (int c = 0; c < C; ++c) s += cw[std::size_t(j * C + c)] * h[std::size_t(c)][std::size_t(t)];
          u[std::size_t(j)][std::size_t(t)] = elu(s);
        }
      const int classes = tempo_hi - tempo_lo + 1;
      for (int t = 0; t < T; t += 100) {
        const int lo = causal ? std::max(0, t + 1 - tempo_window) : std::max(0, t - tempo_window / 2);
        const int hi = causal ? t + 1 : std::min(T, t + tempo_window - tempo_window / 2);
        std::vector<double> logit(static_cast<std::size_t>(classes));
        for (int k = 0; k < classes; ++k) {
          double s = ob[std::size_t(k)];
          for (int j = 0; j < tempo_hidden; ++j) {
            double avg = 0.0;
            for (int v = lo; v < hi; ++v) avg += u[std::size_t(j)][std::size_t(v)];
            s += ow[std::size_t(k * tempo_hidden + j)] * avg / (hi - lo);
          }
          logit[std::size_t(k)] = s;
        }
        double z = 0.0;
        for (double v : logit) z += std::exp(v);
        for (double& v : logit) v -= std::log(z);
        tempo->push_back(logit);
      }
    }
    std::vector<std::array<double, 2>> out(static_cast<std::size_t>(T));
    for (int t = 0; t < T; ++t)
      for (int o = 0; o < 2; ++o) out[std::size_t(t)][std::size_t(o)] = 1.0 / (1.0 + std::exp(-logits[std::size_t(o)][std::size_t(t)]));
    return out;
  }
};

// Version-1 files joined into the documented ensemble container (version 2).
std::string ensemble_bytes(const std::vector<std::string>& members, std::uint32_t count = 0) {
  std::string b = "RDBEATNN";
  auto put32 = [&](std::uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
  put32(2);
  put32(count ? count : std::uint32_t(members.size()));
  for (const auto& m : members) {
    const std::uint64_t n = m.size();
    b.append(reinterpret_cast<const char*>(&n), 8);
  }
  for (const auto& m : members) b += m;
  const std::uint64_t h = TinyNet::fnv(b);
  b.append(reinterpret_cast<const char*>(&h), 8);
  return b;
}

void write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string load_error(const std::string& path) {
  try {
    BeatNetwork::load(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Pushing the features frame by frame gives the offline activations.
void expect_streaming_equals_offline(std::shared_ptr<const BeatNetwork> net, const FeatureMatrix& f,
                                     const Activations& offline) {
  BeatNetworkStream s(std::move(net));
  for (std::size_t t = 0; t < f.frames(); ++t) {
    const auto o = s.push(f.frame(t));
    ASSERT_NEAR(o.beat, offline.beat[t], 1e-5) << t;
    ASSERT_NEAR(o.downbeat, offline.downbeat[t], 1e-5) << t;
  }
}

// A corrupt file and the words its one-line error must contain.
struct CorruptCase {
  std::string name, bytes, expect;
};
void expect_one_line_errors(const std::vector<CorruptCase>& cases, const test::TempDir& dir) {
  for (const CorruptCase& c : cases) {
    const std::string path = dir.file(c.name + ".rdnn");
    write(path, c.bytes);
    const std::string e = load_error(path);
    EXPECT_NE(e.find(path + ": "), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << c.name;
  }
}

TEST(LogSpectrogram, ASineLightsItsOwnBandAndFramesAreCentredAtTheDocumentedTime) {
  const SpectrogramConfig cfg;
  std::vector<float> x(44100);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(0.5 * std::sin(2.0 * std::numbers::pi * 1000.0 * double(i) / 44100.0));
  const FeatureMatrix m = log_spectrogram(x, cfg);
  ASSERT_EQ(m.frames(), 100u);
  const auto f = m.frame(50);
  const std::size_t peak = std::size_t(std::max_element(f.begin(), f.end()) - f.begin());
  // 1 kHz is log2(1000/30) * 12 = 60.7 semitones above 30 Hz; bands below
  // ~200 Hz merge (one per bin), so the peak band is below 60 but well above the merged ones.
  EXPECT_GT(f[peak], 5.0f);
  EXPECT_LT(f[0], 0.5f);
  EXPECT_GT(peak, 20u);
  EXPECT_DOUBLE_EQ(cfg.frame_offset_s(), (441.0 - 1024.0) / 44100.0);
}

TEST(LogSpectrogram, BlocksOfAnySizeGiveTheWholeSignalsFrames) {
  const auto x = test::drum_pattern(100.0, 2.0);
  const FeatureMatrix whole = log_spectrogram(x);
  LogSpectrogram spec;
  FeatureMatrix pushed;
  // Blocks shorter than a hop, a hop, longer, and one that ends mid-hop.
  const std::size_t sizes[] = {1, 440, 441, 3000, 7, 0};
  std::size_t at = 0;
  for (std::size_t i = 0; at < x.size(); ++i) {
    const std::size_t n = std::min(sizes[i % 6], x.size() - at);
    spec.push_samples(std::span(x).subspan(at, n), pushed);
    at += n;
  }
  EXPECT_EQ(pushed.bands, whole.bands);
  EXPECT_EQ(pushed.data, whole.data);  // bit for bit
  FeatureMatrix other;
  other.bands = 3;
  EXPECT_THROW(spec.push_samples(std::span(x).first(10), other), Error);
}

TEST(LogSpectrogram, AFrameOfItsStftGivesWhatTheHopGives) {
  const auto x = test::drum_pattern(100.0, 2.0);
  LogSpectrogram by_hop, by_frame;
  Stft stft(by_frame.stft());
  EXPECT_EQ(by_frame.stft().frame, 2048);
  EXPECT_EQ(by_frame.stft().hop, 441);
  for (std::size_t at = 0; at + 441 <= x.size(); at += 441) {
    const auto hop = std::span(x).subspan(at, 441);
    const auto a = by_hop.push(hop);
    const std::vector<float> want(a.begin(), a.end());
    const auto b = by_frame.push_spectrum(stft.push(hop));
    ASSERT_EQ(std::vector<float>(b.begin(), b.end()), want) << at;  // bit for bit
  }
  const std::vector<std::complex<float>> short_frame(100);
  EXPECT_EQ(test::error_of([&] { by_frame.push_spectrum(short_frame); }),
            "spectrogram: push_spectrum needs exactly 1025 bins, got 100");
}

TEST(BeatNetwork, InferenceEqualsAPlainLoopForwardPass) {
  for (bool causal : {false, true}) {
    const TinyNet tiny(causal, causal ? 3u : 4u);
    test::TempDir dir;
    write(dir.file("net.rdnn"), tiny.bytes());
    const auto net = BeatNetwork::load(dir.file("net.rdnn"));
    EXPECT_EQ(net->causal(), causal);
    EXPECT_EQ(net->receptive_field(), causal ? 2 + 2 * 7 : 1 + 7);
    const FeatureMatrix f = log_spectrogram(test::drum_pattern(120.0, 3.0), net->features());
    const Activations a = net->run(f);
    const auto ref = tiny.reference(f);
    ASSERT_EQ(a.frames(), f.frames());
    double worst = 0.0;
    for (std::size_t t = 0; t < ref.size(); ++t) {
      worst = std::max(worst, std::abs(a.beat[t] - ref[t][0]));
      worst = std::max(worst, std::abs(a.downbeat[t] - ref[t][1]));
    }
    EXPECT_LT(worst, 1e-4) << (causal ? "causal" : "non-causal");
  }
}

TEST(BeatNetwork, TheTempoHeadEqualsAPlainLoopOverItsWindows) {
  for (bool causal : {false, true}) {
    const TinyNet tiny(causal, causal ? 5u : 6u, 4);
    test::TempDir dir;
    write(dir.file("net.rdnn"), tiny.bytes());
    const auto net = BeatNetwork::load(dir.file("net.rdnn"));
    ASSERT_TRUE(net->has_tempo_head());
    EXPECT_EQ(net->parameters(), [&] {
      std::size_t n = 0;
      for (const auto& t : tiny.tensors) n += t.size();
      return n - 2 * std::size_t(tiny.bands);  // the input normalisation is not a parameter
    }());
    const FeatureMatrix f = log_spectrogram(test::drum_pattern(120.0, 4.5), net->features());
    const Activations a = net->run(f);
    std::vector<std::vector<double>> ref;
    const auto beats = tiny.reference(f, &ref);
    ASSERT_EQ(a.tempo.classes, tiny.tempo_hi - tiny.tempo_lo + 1);
    ASSERT_EQ(a.tempo.rows(), ref.size());
    double worst = 0.0;
    for (std::size_t r = 0; r < ref.size(); ++r)
      for (int k = 0; k < a.tempo.classes; ++k)
        worst = std::max(worst, std::abs(a.tempo.at(r * 100, tiny.tempo_lo + k) - ref[r][std::size_t(k)]));
    EXPECT_LT(worst, 1e-4) << (causal ? "causal" : "non-causal");
    // A period outside the classes is as unlikely as the least likely class.
    float least = 0.0f;
    for (int k = 0; k < a.tempo.classes; ++k) least = std::min(least, a.tempo.at(0, tiny.tempo_lo + k));
    EXPECT_EQ(a.tempo.at(0, tiny.tempo_hi + 5), least);
    // The beat outputs are the same with the head as without.
    for (std::size_t t = 0; t < beats.size(); ++t) ASSERT_NEAR(a.beat[t], beats[t][0], 1e-4);
  }
}

TEST(BeatNetwork, StreamingGivesTheOfflineActivations) {
  const TinyNet tiny(true, 9u);
  test::TempDir dir;
  write(dir.file("net.rdnn"), tiny.bytes());
  const auto net = BeatNetwork::load(dir.file("net.rdnn"));
  const FeatureMatrix f = log_spectrogram(test::drum_pattern(100.0, 4.0), net->features());
  expect_streaming_equals_offline(net, f, net->run(f));
}

TEST(BeatNetwork, StreamingRefusesANetworkThatLooksAhead) {
  const TinyNet tiny(false, 1u);
  test::TempDir dir;
  write(dir.file("net.rdnn"), tiny.bytes());
  EXPECT_THROW(BeatNetworkStream(BeatNetwork::load(dir.file("net.rdnn"))), Error);
}

TEST(BeatNetwork, AnEnsembleGivesTheMeanOfItsMembersActivationsOfflineAndStreaming) {
  for (bool causal : {false, true}) {
    // Offline, one member is causal: a causal network may join offline ones.
    const TinyNet a(causal, 11u), b(true, 12u);
    TinyNet c(causal, 13u);
    c.dilations = {1, 3};  // members may differ in depth
    c.shapes.erase(c.shapes.begin() + 4 + 2 * 4, c.shapes.begin() + 4 + 3 * 4);
    c.tensors.erase(c.tensors.begin() + 4 + 2 * 4, c.tensors.begin() + 4 + 3 * 4);
    test::TempDir dir;
    write(dir.file("ens.rdnn"), ensemble_bytes({a.bytes(), b.bytes(), c.bytes()}));
    const auto net = BeatNetwork::load(dir.file("ens.rdnn"));
    EXPECT_EQ(net->members(), 3u);
    EXPECT_EQ(net->causal(), causal);
    EXPECT_EQ(net->receptive_field(), 2 + 2 * 7);  // the widest member's: b's look-back
    EXPECT_NE(net->description().find("mean of 3 networks"), std::string::npos) << net->description();
    const FeatureMatrix f = log_spectrogram(test::drum_pattern(110.0, 3.0), net->features());
    const Activations got = net->run(f);
    const auto ra = a.reference(f), rb = b.reference(f), rc = c.reference(f);
    ASSERT_EQ(got.frames(), f.frames());
    double worst = 0.0;
    for (std::size_t t = 0; t < f.frames(); ++t)
      for (int o = 0; o < 2; ++o) {
        const double want = (ra[t][std::size_t(o)] + rb[t][std::size_t(o)] + rc[t][std::size_t(o)]) / 3.0;
        worst = std::max(worst, std::abs((o ? got.downbeat[t] : got.beat[t]) - want));
      }
    EXPECT_LT(worst, 1e-4) << (causal ? "causal" : "non-causal");
    if (!causal) {
      EXPECT_THROW(BeatNetworkStream{net}, Error);  // a and c look ahead
      continue;
    }
    expect_streaming_equals_offline(net, f, got);
  }
}

TEST(BeatNetwork, AOneMemberEnsembleIsItsMemberBitForBit) {
  const TinyNet a(false, 21u);
  test::TempDir dir;
  write(dir.file("one.rdnn"), a.bytes());
  write(dir.file("ens.rdnn"), ensemble_bytes({a.bytes()}));
  const FeatureMatrix f = log_spectrogram(test::drum_pattern(95.0, 2.0));
  const Activations x = BeatNetwork::load(dir.file("one.rdnn"))->run(f);
  const Activations y = BeatNetwork::load(dir.file("ens.rdnn"))->run(f);
  EXPECT_EQ(x.beat, y.beat);
  EXPECT_EQ(x.downbeat, y.downbeat);
}

TEST(BeatNetwork, ACorruptEnsembleIsAOneLineErrorNamingTheFileAndTheMember) {
  const TinyNet a(false, 31u), b(false, 32u), with_tempo(false, 34u, 3);
  const std::string good = ensemble_bytes({a.bytes(), b.bytes()});
  std::string flipped = b.bytes();
  flipped[40] ^= 0x01;  // inside member 2's header; the container's checksum is made over it
  std::string other_gain = b.header();
  other_gain.replace(other_gain.find(R"("log_gain":1000.0)"), 17, R"("log_gain":100.0)");
  const std::vector<CorruptCase> cases = {
      {"none", ensemble_bytes({}), "ensemble of 0 members"},
      {"too many", ensemble_bytes({a.bytes()}, 17), "ensemble of 17 members"},
      {"past end", ensemble_bytes({a.bytes()}, 2), "runs past the end"},
      {"member checksum", ensemble_bytes({a.bytes(), flipped}), "ensemble member 2: checksum mismatch"},
      {"member not a network", ensemble_bytes({a.bytes(), "RDBEATNN0123456789abcdefgh"}),
       "ensemble member 2: not a version-1 beat network"},
      {"nested", ensemble_bytes({a.bytes(), good}), "ensemble member 2: not a version-1 beat network"},
      {"features", ensemble_bytes({a.bytes(), b.bytes(other_gain)}), "ensemble member 2: its feature settings differ"},
      {"tempo head", ensemble_bytes({a.bytes(), with_tempo.bytes()}), "cannot have a tempo head"},
      {"member header", ensemble_bytes({a.bytes(), b.bytes("{not json")}), "ensemble member 2: beat network header is not JSON"},
  };
  test::TempDir dir;
  expect_one_line_errors(cases, dir);
  std::string trailing = good.substr(0, good.size() - 8) + "xyz";
  const std::uint64_t h = TinyNet::fnv(trailing);
  trailing.append(reinterpret_cast<const char*>(&h), 8);
  write(dir.file("trailing.rdnn"), trailing);
  EXPECT_NE(load_error(dir.file("trailing.rdnn")).find("3 bytes after its members"), std::string::npos)
      << load_error(dir.file("trailing.rdnn"));
  write(dir.file("good.rdnn"), good);
  EXPECT_EQ(load_error(dir.file("good.rdnn")), "");
}

TEST(BeatNetwork, ACorruptFileIsAOneLineErrorNamingTheFile) {
  const TinyNet tiny(false, 2u);
  test::TempDir dir;
  const std::string good = tiny.bytes();
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  std::string bad_magic = good;
  bad_magic[0] = 'X';
  std::vector<CorruptCase> cases = {
      {"empty", "", "bad magic"},
      {"magic", bad_magic, "bad magic"},
      {"truncated", good.substr(0, good.size() - 100), "checksum"},
      {"flipped", flipped, "checksum"},
      {"version", tiny.bytes(tiny.header(), 7), "format version 7"},
      {"arch", tiny.bytes(tiny.header("lstm")), "unknown network architecture 'lstm'"},
      {"header", tiny.bytes("{not json"), "header is not JSON"},
  };
  TinyNet wrong = tiny;
  wrong.shapes[2].second[0] = 4;  // conv0 claims 4 channels
  cases.push_back({"shape", wrong.bytes(), "'conv0.weight' has the wrong shape"});
  TinyNet missing = tiny;
  missing.tensors.pop_back();
  missing.shapes.pop_back();
  cases.push_back({"tensors", missing.bytes(), "tensors, its architecture needs"});
  TinyNet nan = tiny;
  nan.tensors[4][0] = std::nanf("");
  cases.push_back({"nan", nan.bytes(), "NaN"});
  const TinyNet with_tempo(false, 2u, 3);
  // A tempo head's weights behind a header that does not list them.
  cases.push_back({"outputs", with_tempo.bytes(tiny.header()), "bytes of weights, its shapes need"});
  TinyNet tempo_shape = with_tempo;
  tempo_shape.shapes.back().second[0] = 5;  // tempo.out.bias: 5 classes where [28, 40] makes 13
  cases.push_back({"tempo shape", tempo_shape.bytes(), "'tempo.out.bias' has the wrong shape"});
  TinyNet tempo_range = with_tempo;
  tempo_range.tempo_hi = tempo_range.tempo_lo;
  cases.push_back({"tempo range", tempo_range.bytes(), "tempo_intervals' last must be in"});
  std::string unknown = tiny.header();
  unknown.replace(unknown.find(R"("downbeat"])"), 11, R"("downbeat","key"])");
  cases.push_back({"unknown output", tiny.bytes(unknown), "network outputs must be"});
  expect_one_line_errors(cases, dir);
  EXPECT_NE(load_error(dir.file("absent.rdnn")).find("cannot open"), std::string::npos);
  write(dir.file("good.rdnn"), good);
  EXPECT_EQ(load_error(dir.file("good.rdnn")), "");
}

}  // namespace
}  // namespace robodance::beat
