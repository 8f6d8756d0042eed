// The one call the command line and the dance use: a file in, its beats out,
// by the method asked for. Every method streams the file (bounded memory).
#include "robodance/audio/decoder.hpp"
#include "robodance/beat/beats.hpp"
#include "robodance/beat/committee.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/beat/multifeature.hpp"
#include "robodance/beat/paper.hpp"

namespace robodance::beat {

Beats analyse_file(const std::string& path, const AnalyseConfig& cfg) {
  audio::StreamConfig scfg;
  scfg.sample_rate = cfg.sample_rate;
  scfg.on_progress = cfg.on_progress;
  // The causal tracker of every method but the paper's is the causal network
  // with the DBN filtered forward; the paper's is its own two-state model.
  if (cfg.realtime && causal_is_learned(cfg.method)) {
    const auto net = BeatNetwork::load_default_causal();
    scfg.sample_rate = net->features().sample_rate;
    audio::MonoStream stream(path, scfg);
    return track_learned_causal(stream, net);
  }
  if (cfg.method == Method::paper) {  // causal by construction: --realtime or not, the same beats
    audio::MonoStream stream(path, scfg);
    PaperConfig pcfg;
    pcfg.tracker.sample_rate = cfg.sample_rate;
    return track_paper(stream, pcfg);
  }
  if (cfg.method == Method::committee) {
    CommitteeConfig ccfg;
    ccfg.sample_rate = cfg.sample_rate;
    ccfg.parallel = cfg.parallel;
    return track_committee(path, ccfg, cfg.on_progress).kept;
  }
  if (cfg.method == Method::learned) {
    const auto net = BeatNetwork::load_default();
    scfg.sample_rate = net->features().sample_rate;  // the rate it was trained at
    audio::MonoStream stream(path, scfg);
    return track_learned(stream, *net);
  }
  audio::MonoStream stream(path, scfg);
  MultifeatureConfig mcfg;
  mcfg.sample_rate = cfg.sample_rate;
  return track_multifeature(stream, mcfg);
}

}  // namespace robodance::beat
