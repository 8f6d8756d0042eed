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

int member_receptive_field(const BeatNetwork::Weights& w) {
  const int div = w.causal ? 1 : 2;
  int rf = (w.input_kernel - 1) / div;
  for (int d : w.dilations) rf += d * (w.kernel - 1) / div;
  return rf;
}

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

// The tempo head over windows of tempo_window frames, one row per stride:
// centred on the row's frame (a non-causal net, as in training, where the
// window was the segment), or ending at it (causal). Prefix sums in double
// so the means of an hour of frames stay exact enough.
TempoActivation tempo_rows(const BeatNetwork::Weights& w, const Eigen::MatrixXf& u) {
  TempoActivation out;
  out.min_interval = w.tempo_min_interval;
  out.classes = w.tempo_classes();
  const std::size_t T = std::size_t(u.cols()), H = std::size_t(u.rows()), stride = std::size_t(out.stride);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(Eigen::Index(H), Eigen::Index(T + 1));
  for (std::size_t t = 0; t < T; ++t) sum.col(Eigen::Index(t + 1)) = sum.col(Eigen::Index(t)) + u.col(Eigen::Index(t)).cast<double>();
  const std::size_t W = std::size_t(w.tempo_window), rows = (T - 1) / stride + 1;
  out.log_prob.resize(rows * std::size_t(out.classes));
  Eigen::VectorXf mean, logit;
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t t = r * stride;
    const std::size_t lo = w.causal ? (t + 1 > W ? t + 1 - W : 0) : (t > W / 2 ? t - W / 2 : 0);
    const std::size_t hi = w.causal ? t + 1 : std::min(T, t + (W - W / 2));
    mean = ((sum.col(Eigen::Index(hi)) - sum.col(Eigen::Index(lo))) / double(hi - lo)).cast<float>();
    logit.noalias() = w.tempo_out * mean;
    logit += w.tempo_out_b;
    const float top = logit.maxCoeff();
    const float lse = top + std::log((logit.array() - top).exp().sum());
    for (int k = 0; k < out.classes; ++k) out.log_prob[r * std::size_t(out.classes) + std::size_t(k)] = logit(k) - lse;
  }
  return out;
}

}  // namespace

BeatNetwork::BeatNetwork() = default;
BeatNetwork::~BeatNetwork() = default;
const SpectrogramConfig& BeatNetwork::features() const { return w_.front()->features; }
int BeatNetwork::bands() const { return w_.front()->bands; }
bool BeatNetwork::causal() const {
  return std::all_of(w_.begin(), w_.end(), [](const auto& m) { return m->causal; });
}
bool BeatNetwork::has_tempo_head() const { return w_.front()->tempo_hidden > 0; }
std::size_t BeatNetwork::members() const { return w_.size(); }
const std::string& BeatNetwork::description() const { return description_; }
const BeatNetwork::Weights& BeatNetwork::weights(std::size_t member) const {
  if (member >= w_.size())
    throw Error("beat network", "no member " + std::to_string(member) + " (it has " + std::to_string(w_.size()) +
                                    ", counted from 0)");
  return *w_[member];
}

int BeatNetwork::receptive_field() const {
  int widest = 0;
  for (const auto& m : w_) widest = std::max(widest, member_receptive_field(*m));
  return widest;
}

std::size_t BeatNetwork::parameters() const {
  std::size_t n = 0;
  for (const auto& m : w_) {
    const Weights& w = *m;
    n += std::size_t(w.channels) * (std::size_t(w.bands) * std::size_t(w.input_kernel) + 1);
    n += w.blocks.size() * std::size_t(w.channels) * (std::size_t(w.channels) * std::size_t(w.kernel + 1) + 2);
    n += 2 * std::size_t(w.channels) + 2;
    const std::size_t H = std::size_t(w.tempo_hidden), K = std::size_t(w.tempo_classes());
    n += H * (std::size_t(w.channels) + 1) + K * (H + 1);
  }
  return n;
}

namespace {

// One member's activations added into beat_p / down_p (the caller divides
// the sums by the member count), its tempo head's answer into a.tempo.
void run_member(const BeatNetwork::Weights& w, const FeatureMatrix& f, std::vector<float>& beat_p,
                std::vector<float>& down_p, Activations& a) {
  const std::size_t T = f.frames();
  const std::size_t rf = std::size_t(member_receptive_field(w));
  const std::size_t before = rf, after = w.causal ? 0 : rf;
  Eigen::MatrixXf x, h, y, z;
  // The tempo head's per-frame features, kept whole: averaging them over a
  // window needs frames from neighbouring chunks.
  Eigen::MatrixXf u(w.tempo_hidden, w.tempo_hidden ? Eigen::Index(T) : 0);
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
      beat_p[t] += 1.0f / (1.0f + std::exp(-y(0, c)));
      down_p[t] += 1.0f / (1.0f + std::exp(-y(1, c)));
    }
    if (w.tempo_hidden) {
      auto block = u.middleCols(Eigen::Index(start), Eigen::Index(end - start));
      block.noalias() = w.tempo_conv * h.middleCols(Eigen::Index(start - lo), Eigen::Index(end - start));
      block.colwise() += w.tempo_conv_b;
      elu(block);
    }
  }
  if (w.tempo_hidden && T > 0) a.tempo = tempo_rows(w, u);
}

}  // namespace

Activations BeatNetwork::run(const FeatureMatrix& f) const {
  const Weights& first = *w_.front();
  if (f.bands != first.bands)
    throw Error("beat network", "features have " + std::to_string(f.bands) + " bands, the network needs " +
                                    std::to_string(first.bands));
  Activations a;
  a.frame_rate_hz = first.features.frame_rate_hz();
  a.frame_offset_s = first.features.frame_offset_s();
  a.beat.assign(f.frames(), 0.0f);
  a.downbeat.assign(f.frames(), 0.0f);
  for (const auto& m : w_) run_member(*m, f, a.beat, a.downbeat, a);
  // The mean of probabilities, not of logits: one member sure of a peak
  // the others miss lifts it a little, it does not decide it.
  if (w_.size() > 1) {
    const float inv = 1.0f / float(w_.size());
    for (float& v : a.beat) v *= inv;
    for (float& v : a.downbeat) v *= inv;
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
  // One member network's state.
  struct Member {
    const BeatNetwork::Weights& w;
    Ring input;
    std::vector<Ring> layer;
    Eigen::VectorXf x, h, y;

    explicit Member(const BeatNetwork::Weights& weights) : w(weights) {
      input.m = Eigen::MatrixXf::Zero(w.bands, w.input_kernel);
      for (const auto& b : w.blocks) layer.push_back({Eigen::MatrixXf::Zero(w.channels, (w.kernel - 1) * b.dilation + 1)});
      x.resize(w.bands), h.resize(w.channels), y.resize(w.channels);
    }

    static void elu_vec(Eigen::VectorXf& v) { v = v.array().max(0.0f) + (v.array().min(0.0f).exp() - 1.0f); }

    Output push(std::span<const float> frame) {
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
  std::shared_ptr<const BeatNetwork> net;
  std::vector<Member> members;

  explicit Impl(std::shared_ptr<const BeatNetwork> n) : net(std::move(n)) {
    if (!net->causal()) throw Error("beat network", "streaming needs a causal network, this one looks ahead");
    members.reserve(net->members());
    for (std::size_t m = 0; m < net->members(); ++m) members.emplace_back(net->weights(m));
  }

  Output push(std::span<const float> frame) {
    util::check_size("beat network", "push needs", std::size_t(net->bands()), frame.size(), "bands");
    Output sum{0.0f, 0.0f};
    for (auto& m : members) {
      const Output o = m.push(frame);
      sum.beat += o.beat, sum.downbeat += o.downbeat;
    }
    if (members.size() > 1) sum.beat /= float(members.size()), sum.downbeat /= float(members.size());
    return sum;
  }
};

BeatNetworkStream::BeatNetworkStream(std::shared_ptr<const BeatNetwork> net)
    : impl_(std::make_unique<Impl>(std::move(net))) {}
BeatNetworkStream::~BeatNetworkStream() = default;
BeatNetworkStream::BeatNetworkStream(BeatNetworkStream&&) noexcept = default;
BeatNetworkStream& BeatNetworkStream::operator=(BeatNetworkStream&&) noexcept = default;
BeatNetworkStream::Output BeatNetworkStream::push(std::span<const float> frame) { return impl_->push(frame); }

}  // namespace robodance::beat
