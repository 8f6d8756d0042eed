/// \file block_tracker.hpp
/// An offline tracker in aubio's shape: made once, fed a file's mono samples
/// block by block as they are decoded, asked for the beats at the end. Each
/// method's track_*(MonoStream&) is this loop over one tracker; the committee
/// feeds one decoded stream to all its members at once.
#pragma once
#include <memory>
#include <span>
#include <vector>

#include "robodance/beat/beats.hpp"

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
};

/// Decodes `stream` once into every tracker (each must take
/// stream.sample_rate(); throws Error naming the file otherwise) and returns
/// their beats in the same order.
std::vector<Beats> track_blocks(audio::MonoStream& stream, std::span<BlockTracker* const> trackers);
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
/// beat decoding at finish(). `expected_s` (0: unknown) sizes the features.
std::unique_ptr<BlockTracker> multifeature_block_tracker(const MultifeatureConfig& cfg, Seconds expected_s = 0.0);

}  // namespace robodance::beat
