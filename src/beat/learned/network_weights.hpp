// The loaded network's tensors, as the inference code wants them: one
// matrix per convolution tap (not installed).
#pragma once
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "robodance/beat/learned.hpp"

namespace robodance::beat {

struct BeatNetwork::Weights {
  SpectrogramConfig features;
  bool causal = false;
  int bands = 0, channels = 0, kernel = 3, input_kernel = 3;
  std::vector<int> dilations;
  std::string description;

  Eigen::VectorXf in_mean, in_inv_std;
  std::vector<Eigen::MatrixXf> conv0;  // input_kernel taps, channels x bands
  Eigen::VectorXf conv0_b;
  struct Block {
    int dilation = 1;
    std::vector<Eigen::MatrixXf> dil;  // kernel taps, channels x channels
    Eigen::VectorXf dil_b;
    Eigen::MatrixXf mix;  // 1x1 convolution
    Eigen::VectorXf mix_b;
  };
  std::vector<Block> blocks;
  Eigen::MatrixXf head;  // 2 x channels
  Eigen::VectorXf head_b;
  // The optional tempo head (tempo_hidden 0: none): ELU(tempo_conv h + b)
  // per frame, averaged over tempo_window frames, then tempo_out: one logit
  // per beat period tempo_min_interval.. tempo_max_interval [frames].
  int tempo_hidden = 0, tempo_min_interval = 0, tempo_max_interval = 0, tempo_window = 0;
  Eigen::MatrixXf tempo_conv, tempo_out;  // hidden x channels, classes x hidden
  Eigen::VectorXf tempo_conv_b, tempo_out_b;
  int tempo_classes() const { return tempo_hidden ? tempo_max_interval - tempo_min_interval + 1 : 0; }

  /// Frame offset of tap k of a kernel of `taps` at dilation d: centred
  /// (non-causal) or ending at the current frame (causal).
  int tap_offset(int k, int taps, int d) const { return (causal ? k - (taps - 1) : k - (taps - 1) / 2) * d; }

  static Eigen::VectorXf vec(const std::vector<float>& v) {
    return Eigen::Map<const Eigen::VectorXf>(v.data(), Eigen::Index(v.size()));
  }
  // PyTorch's Conv1d weight [out, in, taps], row-major, split into taps.
  static std::vector<Eigen::MatrixXf> taps(const std::vector<float>& w, int out, int in, int k) {
    std::vector<Eigen::MatrixXf> m(std::size_t(k), Eigen::MatrixXf(out, in));
    for (int o = 0; o < out; ++o)
      for (int i = 0; i < in; ++i)
        for (int t = 0; t < k; ++t) m[std::size_t(t)](o, i) = w[std::size_t((o * in + i) * k + t)];
    return m;
  }
  void assign(const std::vector<float>& mean, const std::vector<float>& stdev, const std::vector<float>& c0w,
              const std::vector<float>& c0b) {
    in_mean = vec(mean);
    in_inv_std = vec(stdev).cwiseInverse();
    conv0 = taps(c0w, channels, bands, input_kernel);
    conv0_b = vec(c0b);
  }
  void add_block(int d, const std::vector<float>& dw, const std::vector<float>& db, const std::vector<float>& mw,
                 const std::vector<float>& mb) {
    blocks.push_back({d, taps(dw, channels, channels, kernel), vec(db), taps(mw, channels, channels, 1)[0], vec(mb)});
  }
  void set_head(const std::vector<float>& hw, const std::vector<float>& hb) {
    head = taps(hw, 2, channels, 1)[0];
    head_b = vec(hb);
  }
  void set_tempo_head(const std::vector<float>& cw, const std::vector<float>& cb, const std::vector<float>& ow,
                      const std::vector<float>& ob) {
    tempo_conv = taps(cw, tempo_hidden, channels, 1)[0];
    tempo_conv_b = vec(cb);
    tempo_out = taps(ow, tempo_classes(), tempo_hidden, 1)[0];  // a Linear's [out, in] is a 1-tap conv's
    tempo_out_b = vec(ob);
  }
};

std::shared_ptr<const BeatNetwork> load_network_bytes(const std::string& name, std::span<const unsigned char> bytes);
/// The weights compiled into the library (data/beat_tcn.rdnn at build time); empty if none.
std::span<const unsigned char> builtin_network_bytes();
std::span<const unsigned char> builtin_causal_network_bytes();  ///< data/beat_tcn_causal.rdnn

}  // namespace robodance::beat
