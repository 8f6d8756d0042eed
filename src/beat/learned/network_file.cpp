// Reading a beat network file. The format (little-endian):
//
//   8 bytes   magic "RDBEATNN"
//   uint32    format version (1)
//   uint32    n, the header's length
//   n bytes   header, JSON: {"arch": "tcn", "causal", "bands", "channels",
//             "kernel", "input_kernel", "dilations": [...], "outputs":
//             ["beat", "downbeat"] or ["beat", "downbeat", "tempo"],
//             "features": {SpectrogramConfig's fields},
//             "tensors": [[name, [shape...]], ...], "description"}
//             With "tempo" also "tempo_hidden", "tempo_intervals": [lo, hi]
//             (the classes' beat periods in frames) and "tempo_window"
//             (the frames averaged, a training segment's length).
//   float32   every tensor in the header's order, row-major (PyTorch's)
//   uint64    FNV-1a 64 of every byte before it
//
// An ensemble (format version 2) wraps whole version-1 files:
//
//   8 bytes   magic "RDBEATNN"
//   uint32    format version (2)
//   uint32    m, the member count (1..16)
//   uint64    m lengths, one per member
//   ...       the m members, each a complete version-1 file (checksum included)
//   uint64    FNV-1a 64 of every byte before it
//
// train/train_beat_model.py writes version 1, train/join_networks.py joins
// such files into version 2. Every check names the file and the fault.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "network_weights.hpp"
#include "robodance/error.hpp"
#include "robodance/util/read_file.hpp"

namespace robodance::beat {
namespace {

constexpr char kMagic[8] = {'R', 'D', 'B', 'E', 'A', 'T', 'N', 'N'};
constexpr std::uint32_t kVersion = 1, kEnsembleVersion = 2;
constexpr std::uint32_t kMaxMembers = 16;

std::uint64_t fnv1a(const unsigned char* p, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

template <class T>
T read_le(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // the machines robodance runs on are little-endian
  return v;
}

// A file's (or an ensemble member's) last 8 bytes are the checksum of the rest.
bool checksum_ok(const unsigned char* p, std::size_t n) { return fnv1a(p, n - 8) == read_le<std::uint64_t>(p + n - 8); }

// nlohmann's get<int>() of 1e300 is undefined behaviour and of 2^32 + 1 a silent 1.
bool fits_int(const nlohmann::json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= std::uint64_t(INT_MAX);
  if (v.is_number_integer()) return v.get<std::int64_t>() >= INT_MIN && v.get<std::int64_t>() <= INT_MAX;
  return false;
}

struct Reader {
  const std::string& name;
  const unsigned char* data;
  std::size_t size;
  std::string where = "";  // "ensemble member 2: " inside an ensemble
  [[noreturn]] void fail(const std::string& problem) const { throw Error(name, where + problem); }
};

bool same_features(const SpectrogramConfig& a, const SpectrogramConfig& b) {
  return a.sample_rate == b.sample_rate && a.frame == b.frame && a.hop == b.hop && a.min_freq_hz == b.min_freq_hz &&
         a.max_freq_hz == b.max_freq_hz && a.bands_per_octave == b.bands_per_octave && a.log_gain == b.log_gain;
}

}  // namespace

struct NetworkLoader {
  static std::shared_ptr<const BeatNetwork> from_bytes(const std::string& name, const unsigned char* data,
                                                       std::size_t size) {
    Reader r{name, data, size};
    if (size < 8 || std::memcmp(data, kMagic, 8) != 0) r.fail("not a robodance beat network (bad magic)");
    if (size < 16 + 8) r.fail("beat network file truncated (" + std::to_string(size) + " bytes)");
    const auto version = read_le<std::uint32_t>(data + 8);
    if (version != kVersion && version != kEnsembleVersion)
      r.fail("beat network format version " + std::to_string(version) + ", this robodance reads versions " +
             std::to_string(kVersion) + " and " + std::to_string(kEnsembleVersion));
    if (!checksum_ok(data, size)) r.fail("beat network checksum mismatch (corrupt or truncated file)");
    auto net = std::shared_ptr<BeatNetwork>(new BeatNetwork());
    if (version == kVersion) {
      net->w_.push_back(member(r));
      net->description_ = net->w_.front()->description;
      return net;
    }
    const auto m = read_le<std::uint32_t>(data + 12);
    if (m < 1 || m > kMaxMembers)
      r.fail("beat network ensemble of " + std::to_string(m) + " members, must be 1.." + std::to_string(kMaxMembers));
    // Every length is checked against what is left, so no sum can overflow.
    std::size_t at = 16 + 8 * std::size_t(m);
    if (at + 8 > size) r.fail("beat network ensemble truncated before its members");
    std::string description = "mean of " + std::to_string(m) + " networks:";
    for (std::uint32_t k = 0; k < m; ++k) {
      const auto len = read_le<std::uint64_t>(data + 16 + 8 * k);
      if (len > size - 8 - at) r.fail("beat network ensemble member " + std::to_string(k + 1) + " runs past the end");
      Reader mr{name, data + at, std::size_t(len), "ensemble member " + std::to_string(k + 1) + ": "};
      if (len < 24 || std::memcmp(data + at, kMagic, 8) != 0 || read_le<std::uint32_t>(data + at + 8) != kVersion)
        mr.fail("not a version-1 beat network");
      if (!checksum_ok(data + at, std::size_t(len))) mr.fail("checksum mismatch");
      auto w = member(mr);
      const BeatNetwork::Weights& first = net->w_.empty() ? *w : *net->w_.front();
      if (!same_features(w->features, first.features))
        mr.fail("its feature settings differ from member 1's (an ensemble's members share one spectrogram)");
      if (w->tempo_hidden) mr.fail("an ensemble's members cannot have a tempo head");
      description += " [" + std::to_string(k + 1) + "] " + w->description;
      net->w_.push_back(std::move(w));
      at += std::size_t(len);
    }
    if (at != size - 8) r.fail("beat network ensemble has " + std::to_string(size - 8 - at) + " bytes after its members");
    net->description_ = description;
    return net;
  }

 private:
  // One version-1 file (r.data, r.size), its magic, version and checksum already checked.
  static std::unique_ptr<BeatNetwork::Weights> member(const Reader& r) {
    const unsigned char* data = r.data;
    const std::size_t size = r.size;
    const auto header_len = read_le<std::uint32_t>(data + 12);
    if (std::size_t(header_len) > size - 24) r.fail("beat network header length past the end of the file");
    nlohmann::json h;
    try {
      h = nlohmann::json::parse(data + 16, data + 16 + header_len);
    } catch (const std::exception& e) {
      r.fail(std::string("beat network header is not JSON: ") + e.what());
    }
    auto out = std::make_unique<BeatNetwork::Weights>();
    BeatNetwork::Weights& w = *out;
    auto whole = [&](const nlohmann::json& v, const char* key) {
      if (!fits_int(v)) r.fail(std::string("beat network header: \"") + key + "\" is not a whole number of int's range");
      return v.get<int>();
    };
    try {
      if (h.at("arch").get<std::string>() != "tcn") r.fail("unknown network architecture '" + h.at("arch").get<std::string>() + "'");
      w.causal = h.at("causal").get<bool>();
      w.bands = whole(h.at("bands"), "bands");
      w.channels = whole(h.at("channels"), "channels");
      w.kernel = whole(h.at("kernel"), "kernel");
      w.input_kernel = whole(h.at("input_kernel"), "input_kernel");
      if (!h.at("dilations").is_array()) r.fail("beat network header: \"dilations\" is not a list");
      for (const auto& d : h.at("dilations")) w.dilations.push_back(whole(d, "dilations"));
      w.description = h.value("description", "");
      const auto& f = h.at("features");
      w.features.sample_rate = whole(f.at("sample_rate"), "sample_rate");
      w.features.frame = whole(f.at("frame"), "frame");
      w.features.hop = whole(f.at("hop"), "hop");
      w.features.min_freq_hz = f.at("min_freq_hz").get<double>();
      w.features.max_freq_hz = f.at("max_freq_hz").get<double>();
      w.features.bands_per_octave = whole(f.at("bands_per_octave"), "bands_per_octave");
      w.features.log_gain = f.at("log_gain").get<double>();
      const auto& outputs = h.at("outputs");
      if (outputs == nlohmann::json({"beat", "downbeat", "tempo"})) {
        w.tempo_hidden = whole(h.at("tempo_hidden"), "tempo_hidden");
        const auto& iv = h.at("tempo_intervals");
        if (!iv.is_array() || iv.size() != 2) r.fail("beat network header: \"tempo_intervals\" is not [lo, hi]");
        w.tempo_min_interval = whole(iv[0], "tempo_intervals");
        w.tempo_max_interval = whole(iv[1], "tempo_intervals");
        w.tempo_window = whole(h.at("tempo_window"), "tempo_window");
      } else if (outputs != nlohmann::json({"beat", "downbeat"})) {
        r.fail("network outputs must be [beat, downbeat] or [beat, downbeat, tempo]");
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      r.fail(std::string("beat network header: ") + e.what());
    }
    try {
      w.features.validate();
    } catch (const Error& e) {
      r.fail(e.what());
    }
    if (LogSpectrogram(w.features).bands() != w.bands)
      r.fail("network expects " + std::to_string(w.bands) + " bands, its feature settings give " +
             std::to_string(LogSpectrogram(w.features).bands()));
    auto in_range = [&](int v, int lo, int hi, const char* what) {
      if (v < lo || v > hi) r.fail(std::string("beat network ") + what + " must be in " + std::to_string(lo) + ".." +
                                   std::to_string(hi) + ", got " + std::to_string(v));
    };
    in_range(w.channels, 1, 512, "channels");
    in_range(w.kernel, 1, 15, "kernel");
    in_range(w.input_kernel, 1, 15, "input_kernel");
    in_range(int(w.dilations.size()), 0, 32, "layer count");
    for (int d : w.dilations) in_range(d, 1, 4096, "dilation");
    if (w.tempo_hidden) {
      in_range(w.tempo_hidden, 1, 512, "tempo_hidden");
      in_range(w.tempo_min_interval, 2, 1000, "tempo_intervals' first");
      in_range(w.tempo_max_interval, w.tempo_min_interval + 1, std::min(1000, w.tempo_min_interval + 511),
               "tempo_intervals' last");
      in_range(w.tempo_window, 1, 1000000, "tempo_window");
    }
    if (!w.causal && (w.kernel % 2 == 0 || w.input_kernel % 2 == 0))
      r.fail("a non-causal network needs odd kernels");

    // The tensors the architecture needs, in order, with their shapes.
    const int C = w.channels, B = w.bands, K = w.kernel;
    std::vector<std::pair<std::string, std::vector<int>>> expect = {
        {"input_mean", {B}}, {"input_std", {B}}, {"conv0.weight", {C, B, w.input_kernel}}, {"conv0.bias", {C}}};
    for (std::size_t l = 0; l < w.dilations.size(); ++l) {
      const std::string p = "blocks." + std::to_string(l) + ".";
      expect.push_back({p + "dil.weight", {C, C, K}});
      expect.push_back({p + "dil.bias", {C}});
      expect.push_back({p + "mix.weight", {C, C, 1}});
      expect.push_back({p + "mix.bias", {C}});
    }
    expect.push_back({"head.weight", {2, C, 1}});
    expect.push_back({"head.bias", {2}});
    const int H = w.tempo_hidden, Kt = w.tempo_classes();
    if (H) {
      expect.push_back({"tempo.conv.weight", {H, C, 1}});
      expect.push_back({"tempo.conv.bias", {H}});
      expect.push_back({"tempo.out.weight", {Kt, H}});
      expect.push_back({"tempo.out.bias", {Kt}});
    }
    nlohmann::json tensors;
    try {
      tensors = h.at("tensors");
      if (tensors.size() != expect.size())
        r.fail("beat network has " + std::to_string(tensors.size()) + " tensors, its architecture needs " +
               std::to_string(expect.size()));
      for (std::size_t i = 0; i < expect.size(); ++i) {
        const auto got_name = tensors[i].at(0).get<std::string>();
        if (got_name != expect[i].first) r.fail("beat network tensor " + std::to_string(i) + " is '" + got_name +
                                                "', expected '" + expect[i].first + "'");
        // Compared as JSON: a dimension of 1e300 never becomes an int.
        if (tensors[i].at(1) != nlohmann::json(expect[i].second))
          r.fail("beat network tensor '" + got_name + "' has the wrong shape");
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      r.fail(std::string("beat network tensor list: ") + e.what());
    }
    std::size_t floats = 0;
    for (const auto& [n, shape] : expect) {
      std::size_t c = 1;
      for (int s : shape) c *= std::size_t(s);
      floats += c;
    }
    const std::size_t body = size - 24 - header_len;
    if (body != floats * 4)
      r.fail("beat network holds " + std::to_string(body) + " bytes of weights, its shapes need " +
             std::to_string(floats * 4));
    const unsigned char* p = data + 16 + header_len;
    auto take = [&](std::size_t n) {
      std::vector<float> v(n);
      std::memcpy(v.data(), p, n * 4);
      p += n * 4;
      for (float x : v)
        if (!std::isfinite(x)) r.fail("beat network weights contain NaN or infinity");
      return v;
    };
    // One statement each: the file's order is the order of reading.
    const auto mean = take(std::size_t(B));
    const auto stdev = take(std::size_t(B));
    const auto c0w = take(std::size_t(C * B * w.input_kernel));
    const auto c0b = take(std::size_t(C));
    for (float s : stdev)
      if (!(s > 0.0f)) r.fail("beat network input_std must be positive");
    w.assign(mean, stdev, c0w, c0b);
    for (std::size_t l = 0; l < w.dilations.size(); ++l) {
      auto dw = take(std::size_t(C * C * K));
      auto db = take(std::size_t(C));
      auto mw = take(std::size_t(C * C));
      auto mb = take(std::size_t(C));
      w.add_block(w.dilations[l], dw, db, mw, mb);
    }
    auto hw = take(std::size_t(2 * C));
    auto hb = take(2);
    w.set_head(hw, hb);
    if (H) {
      auto cw = take(std::size_t(H * C));
      auto cb = take(std::size_t(H));
      auto ow = take(std::size_t(Kt * H));
      auto ob = take(std::size_t(Kt));
      w.set_tempo_head(cw, cb, ow, ob);
    }
    return out;
  }
};

std::shared_ptr<const BeatNetwork> BeatNetwork::load(const std::string& path) {
  constexpr std::size_t kMaxBytes = std::size_t(64) << 20;  // the shipped ensemble is under 2 MB
  const std::string bytes = util::read_file(path, "beat network file", kMaxBytes);
  return NetworkLoader::from_bytes(path, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

std::shared_ptr<const BeatNetwork> BeatNetwork::load_bytes(const std::string& name,
                                                          std::span<const unsigned char> bytes) {
  return NetworkLoader::from_bytes(name, bytes.data(), bytes.size());
}

std::shared_ptr<const BeatNetwork> load_network_bytes(const std::string& name, std::span<const unsigned char> bytes) {
  return NetworkLoader::from_bytes(name, bytes.data(), bytes.size());
}

}  // namespace robodance::beat
