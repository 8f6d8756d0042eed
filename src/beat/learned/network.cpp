// Inference of the beat TCN: per layer, one matrix product per kernel tap
// over a block of frames (Eigen), ELU, residual 1x1 mixing, sigmoid head.
// Offline runs in chunks with the receptive field as context on each side, so
// memory stays bounded on long files and the result equals a whole-file run.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>

#include "network_weights.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::beat {
namespace {

constexpr std::size_t kChunk = 16384;  // frames per offline block (~2.6 min)

void elu(Eigen::Ref<Eigen::MatrixXf> m) { m = m.array().max(0.0f) + (m.array().min(0.0f).exp() - 1.0f); }

// out = bias + sum_k W_k * in shifted by the tap's offset, zeros outside [0, T).
void conv(const std::vector<Eigen::MatrixXf>& taps, const Eigen::VectorXf& bias, const Eigen::MatrixXf& in, int d,
          const BeatNetwork::Weights& w, Eigen::MatrixXf& out) {
  const Eigen::Index T = in.cols();
  out.resize(bias.size(), T);
  out.colwise() = bias;
  const int K = int(taps.size());
  for (int k = 0; k < K; ++k) {
    const Eigen::Index o = w.tap_offset(k, K, d);
    if (std::abs(o) >= T) continue;
    if (o >= 0)
      out.leftCols(T - o).noalias() += taps[std::size_t(k)] * in.rightCols(T - o);
    else
      out.rightCols(T + o).noalias() += taps[std::size_t(k)] * in.leftCols(T + o);
  }
}

}  // namespace

BeatNetwork::BeatNetwork() : w_(std::make_unique<Weights>()) {}
BeatNetwork::~BeatNetwork() = default;
const SpectrogramConfig& BeatNetwork::features() const { return w_->features; }
int BeatNetwork::bands() const { return w_->bands; }
bool BeatNetwork::causal() const { return w_->causal; }
const std::string& BeatNetwork::description() const { return w_->description; }
const BeatNetwork::Weights& BeatNetwork::weights() const { return *w_; }

int BeatNetwork::receptive_field() const {
  const Weights& w = *w_;
  const int div = w.causal ? 1 : 2;
  int rf = (w.input_kernel - 1) / div;
  for (int d : w.dilations) rf += d * (w.kernel - 1) / div;
  return rf;
}

std::size_t BeatNetwork::parameters() const {
  const Weights& w = *w_;
  std::size_t n = std::size_t(w.channels) * (std::size_t(w.bands) * std::size_t(w.input_kernel) + 1);
  n += w.blocks.size() * std::size_t(w.channels) * (std::size_t(w.channels) * std::size_t(w.kernel + 1) + 2);
  return n + 2 * std::size_t(w.channels) + 2;
}

Activations BeatNetwork::run(const FeatureMatrix& f) const {
  const Weights& w = *w_;
  if (f.bands != w.bands)
    throw Error("beat network", "features have " + std::to_string(f.bands) + " bands, the network needs " +
                                    std::to_string(w.bands));
  Activations a;
  a.frame_rate_hz = w.features.frame_rate_hz();
  a.frame_offset_s = w.features.frame_offset_s();
  const std::size_t T = f.frames();
  a.beat.resize(T);
  a.downbeat.resize(T);
  const std::size_t rf = std::size_t(receptive_field());
  const std::size_t before = rf, after = w.causal ? 0 : rf;
  Eigen::MatrixXf x, h, y, z;
  for (std::size_t start = 0; start < T; start += kChunk) {
    const std::size_t end = std::min(T, start + kChunk);
    const std::size_t lo = start > before ? start - before : 0, hi = std::min(T, end + after);
    const Eigen::Map<const Eigen::MatrixXf> in(f.data.data() + lo * std::size_t(w.bands), w.bands,
                                               Eigen::Index(hi - lo));
    x = ((in.colwise() - w.in_mean).array().colwise() * w.in_inv_std.array()).matrix();
    conv(w.conv0, w.conv0_b, x, 1, w, h);
    elu(h);
    for (const auto& b : w.blocks) {
      conv(b.dil, b.dil_b, h, b.dilation, w, y);
      elu(y);
      z.noalias() = b.mix * y;
      h += z;
      h.colwise() += b.mix_b;
    }
    y.noalias() = w.head * h;
    y.colwise() += w.head_b;
    for (std::size_t t = start; t < end; ++t) {
      const Eigen::Index c = Eigen::Index(t - lo);
      a.beat[t] = 1.0f / (1.0f + std::exp(-y(0, c)));
      a.downbeat[t] = 1.0f / (1.0f + std::exp(-y(1, c)));
    }
  }
  return a;
}

namespace {
std::shared_ptr<const BeatNetwork> load_shipped(const char* env_name, std::span<const unsigned char> (*builtin)(),
                                                const char* file, std::shared_ptr<const BeatNetwork>& cached) {
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  if (cached) return cached;
  if (const char* env = std::getenv(env_name); env && *env) {
    cached = BeatNetwork::load(env);
  } else {
    const auto bytes = builtin();
    if (bytes.empty())
      throw Error("beat network", std::string("none built in (data/") + file + " was missing at build time); set " +
                                      env_name + " to a model file");
    cached = load_network_bytes(std::string("built-in ") + file, bytes);
  }
  return cached;
}
}  // namespace

std::shared_ptr<const BeatNetwork> BeatNetwork::load_default() {
  static std::shared_ptr<const BeatNetwork> cached;
  return load_shipped("ROBODANCE_BEAT_MODEL", builtin_network_bytes, "beat_tcn.rdnn", cached);
}

std::shared_ptr<const BeatNetwork> BeatNetwork::load_default_causal() {
  static std::shared_ptr<const BeatNetwork> cached;
  return load_shipped("ROBODANCE_BEAT_MODEL_CAUSAL", builtin_causal_network_bytes, "beat_tcn_causal.rdnn", cached);
}

// --- causal streaming -------------------------------------------------------

struct BeatNetworkStream::Impl {
  std::shared_ptr<const BeatNetwork> net;
  const BeatNetwork::Weights& w;
  // History of each layer's input: column (pos % len) holds the newest.
  struct Ring {
    Eigen::MatrixXf m;
    Eigen::Index pos = -1;
    void push(const Eigen::VectorXf& v) {
      pos = (pos + 1) % m.cols();
      m.col(pos) = v;
    }
    // The input `back` frames ago (0 = newest); zeros before the stream began.
    auto at(Eigen::Index back) const { return m.col(((pos - back) % m.cols() + m.cols()) % m.cols()); }
  };
  Ring input;
  std::vector<Ring> layer;
  Eigen::VectorXf x, h, y;

  explicit Impl(std::shared_ptr<const BeatNetwork> n) : net(std::move(n)), w(net->weights()) {
    if (!w.causal) throw Error("beat network", "streaming needs a causal network, this one looks ahead");
    input.m = Eigen::MatrixXf::Zero(w.bands, w.input_kernel);
    for (const auto& b : w.blocks) layer.push_back({Eigen::MatrixXf::Zero(w.channels, (w.kernel - 1) * b.dilation + 1)});
  }

  static void elu_vec(Eigen::VectorXf& v) { v = v.array().max(0.0f) + (v.array().min(0.0f).exp() - 1.0f); }

  Output push(std::span<const float> frame) {
    util::check_size("beat network", "push needs", std::size_t(w.bands), frame.size(), "bands");
    x = (Eigen::Map<const Eigen::VectorXf>(frame.data(), w.bands) - w.in_mean).cwiseProduct(w.in_inv_std);
    input.push(x);
    h = w.conv0_b;
    for (int k = 0; k < w.input_kernel; ++k) h.noalias() += w.conv0[std::size_t(k)] * input.at(-w.tap_offset(k, w.input_kernel, 1));
    elu_vec(h);
    for (std::size_t l = 0; l < w.blocks.size(); ++l) {
      const auto& b = w.blocks[l];
      layer[l].push(h);
      y = b.dil_b;
      for (int k = 0; k < w.kernel; ++k) y.noalias() += b.dil[std::size_t(k)] * layer[l].at(-w.tap_offset(k, w.kernel, b.dilation));
      elu_vec(y);
      h.noalias() += b.mix * y;
      h += b.mix_b;
    }
    const float beat = w.head.row(0).dot(h) + w.head_b(0), down = w.head.row(1).dot(h) + w.head_b(1);
    return {1.0f / (1.0f + std::exp(-beat)), 1.0f / (1.0f + std::exp(-down))};
  }
};

BeatNetworkStream::BeatNetworkStream(std::shared_ptr<const BeatNetwork> net)
    : impl_(std::make_unique<Impl>(std::move(net))) {}
BeatNetworkStream::~BeatNetworkStream() = default;
BeatNetworkStream::BeatNetworkStream(BeatNetworkStream&&) noexcept = default;
BeatNetworkStream& BeatNetworkStream::operator=(BeatNetworkStream&&) noexcept = default;
BeatNetworkStream::Output BeatNetworkStream::push(std::span<const float> frame) { return impl_->push(frame); }

}  // namespace robodance::beat
