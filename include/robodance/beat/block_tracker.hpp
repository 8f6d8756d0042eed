/// \file block_tracker.hpp
/// An offline tracker in aubio's shape: made once, fed a file's mono samples
/// block by block as they are decoded, asked for the beats at the end. Each
/// method's track_*(MonoStream&) is this loop over one tracker; the committee
/// feeds one decoded stream to all its members at once.
#pragma once
#include <complex>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "robodance/beat/beats.hpp"
#include "robodance/beat/stft.hpp"

namespace robodance::audio {
class MonoStream;
}

namespace robodance::beat {

class BlockTracker {
 public:
  virtual ~BlockTracker() = default;
  virtual int sample_rate() const = 0;  ///< of the samples push() takes [Hz]
  /// Any number of samples (a decoder's block); none are kept past what the
  /// method's features need.
  virtual void push(std::span<const float> samples) = 0;
  /// The beats of everything pushed, once: the tracker is spent after it.
  virtual Beats finish() = 0;

  /// The length of what is coming, when the file says so (0: unknown), so
  /// that features are sized once rather than grown. Only a hint: a file
  /// may say wrong.
  virtual void expect(Seconds /*duration_s*/) {}

  /// The STFT the tracker's features start from, if they start from one.
  /// Trackers with the same one can share it: track_blocks() then computes
  /// each frame once and hands it to push_spectrum() in place of push()
  /// (the committee's three members: one STFT instead of three).
  virtual std::optional<StftConfig> spectrum() const { return std::nullopt; }
  /// One frame of that STFT, from a hop of samples after the last ones.
  /// Only for a tracker whose spectrum() is set; push() then still takes
  /// the last samples short of a hop.
  virtual void push_spectrum(std::span<const std::complex<float>> frame);
};

/// Decodes `stream` once into every tracker (each must take
/// stream.sample_rate(); throws Error naming the file otherwise) and returns
/// their beats in the same order. Several trackers that all have the same
/// spectrum() share one STFT (one without it: each makes its own); their
/// beats are the same as when each makes its own.
/// `parallel`: those run each in a thread of its own (same beats, bit for
/// bit; serially when threads cannot be made). A tracker that throws stops
/// the decoding and the others; its error is rethrown (the first tracker's
/// in the list when several fail).
std::vector<Beats> track_blocks(audio::MonoStream& stream, std::span<BlockTracker* const> trackers,
                                bool parallel = false);
/// The same for one tracker: a method's track_*(MonoStream&).
Beats track_blocks(audio::MonoStream& stream, BlockTracker& tracker);

class BeatNetwork;
struct Activations;
struct LearnedConfig;
struct LearnedTrackerConfig;
struct MultifeatureConfig;
struct PaperConfig;

/// The learned method offline: the log spectrogram as the blocks come, the
/// network and the DBN at finish(). `keep` (nullable) receives the network's
/// activations at finish() (left empty for digital silence).
std::unique_ptr<BlockTracker> learned_block_tracker(std::shared_ptr<const BeatNetwork> net, const LearnedConfig& cfg,
                                                    Activations* keep = nullptr);
/// The learned causal tracker run over the blocks: the beats as it announced them.
std::unique_ptr<BlockTracker> learned_causal_block_tracker(std::shared_ptr<const BeatNetwork> net,
                                                           const LearnedTrackerConfig& cfg);
/// The paper's two-state tracker over the blocks: the beats it predicted.
std::unique_ptr<BlockTracker> paper_block_tracker(const PaperConfig& cfg);
/// Multifeature: its onset features as the blocks come, the tempo path and
/// beat decoding at finish().
std::unique_ptr<BlockTracker> multifeature_block_tracker(const MultifeatureConfig& cfg);

}  // namespace robodance::beat
