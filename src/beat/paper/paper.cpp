#include "robodance/beat/paper.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/hop_cutter.hpp"
#include "robodance/beat/block_tracker.hpp"
#include "robodance/error.hpp"

namespace robodance::beat {
namespace {

// Cuts a stream of blocks of any length into hops for the tracker and
// collects what it predicts.
class PaperRun final : public BlockTracker {
 public:
  explicit PaperRun(const PaperConfig& cfg) : tracker_(cfg.tracker), cut_(std::size_t(cfg.tracker.hop)) {}
  int sample_rate() const override { return tracker_.config().sample_rate; }

  void push(std::span<const float> samples) override {
    cut_.push(samples, [&](std::span<const float> hop) { push_hop(hop); });
  }

  Beats finish() override {
    if (const auto tail = cut_.take_zero_padded(); !tail.empty()) push_hop(tail);  // the paper pads its last hop
    collect(tracker_.finish());
    const DaviesConfig& cfg = tracker_.config();
    Beats b;
    b.duration_s = double(cut_.samples_pushed()) / cfg.sample_rate;
    b.silent = !any_onset_;
    for (Seconds t : times_)
      if (t >= 0.0 && t < b.duration_s) b.times_s.push_back(t);
    std::sort(b.times_s.begin(), b.times_s.end());
    b.tempo_curve = std::move(curve_);
    b.meter = last_meter_ > 0 ? last_meter_ : 4;
    if (b.times_s.size() >= 2) {
      std::vector<double> intervals(b.times_s.size() - 1);
      for (std::size_t i = 0; i + 1 < b.times_s.size(); ++i) intervals[i] = b.times_s[i + 1] - b.times_s[i];
      const auto mid = intervals.begin() + intervals.size() / 2;
      std::nth_element(intervals.begin(), mid, intervals.end());
      double median = *mid;
      if (intervals.size() % 2 == 0) median = 0.5 * (median + *std::max_element(intervals.begin(), mid));
      b.bpm = 60.0 / median;
    } else if (!b.tempo_curve.empty()) {
      b.bpm = b.tempo_curve.back().bpm;
    }
    return b;
  }

 private:
  void push_hop(std::span<const float> hop) {
    collect(tracker_.push_audio(hop));
    any_onset_ = any_onset_ || tracker_.last_onset_value() > 0.0f;
  }
  void collect(std::span<const TrackedBeat> beats) {
    for (const TrackedBeat& t : beats) times_.push_back(t.time_s);
    if (tracker_.analyses() != seen_analyses_) {
      seen_analyses_ = tracker_.analyses();
      const Analysis& a = tracker_.last_analysis();
      if (a.bpm > 0.0) curve_.push_back(TempoPoint{a.time_s, a.bpm});
      if (a.meter > 0) last_meter_ = a.meter;
    }
  }

  DaviesTracker tracker_;
  audio::HopCutter cut_;
  std::int64_t seen_analyses_ = 0;
  bool any_onset_ = false;
  int last_meter_ = 0;
  std::vector<Seconds> times_;
  std::vector<TempoPoint> curve_;
};

}  // namespace

Beats track_paper(audio::MonoStream& stream, const PaperConfig& cfg) {
  cfg.validate();
  if (stream.sample_rate() != cfg.tracker.sample_rate)
    throw Error(stream.info().path, "stream rate " + std::to_string(stream.sample_rate()) +
                                        " Hz differs from the tracker's " + std::to_string(cfg.tracker.sample_rate) +
                                        " Hz");
  PaperRun run(cfg);
  return track_blocks(stream, run);
}

std::unique_ptr<BlockTracker> paper_block_tracker(const PaperConfig& cfg) {
  cfg.validate();
  return std::make_unique<PaperRun>(cfg);
}

Beats track_paper(std::span<const float> samples, const PaperConfig& cfg) {
  cfg.validate();
  PaperRun run(cfg);
  run.push(samples);
  return run.finish();
}

}  // namespace robodance::beat
