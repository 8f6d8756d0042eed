// robodance live: beats of music as it plays (a capture device, a pipe, a
// file at real speed), tempo changes, and optionally a dance on a backend.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>

#include "backends.hpp"
#include "common.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/util/interrupt.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/version.hpp"

namespace robodance::cli {
namespace {

struct LiveOptions {
  std::string input;
  std::string raw;
  int rate = 0;
  int channels = 0;
  double speed = 1.0;
  double timeout_s = 5.0;
  std::string format = "txt";
  bool dance = false;
  std::string backend = "kinematic";
  std::string poses_file;
  std::string log;
  bool precompute = false;
  bool list_devices = false;
  std::string method = "default";
  bool speed_given = false;  ///< --speed was on the command line (it plays a file)
};

audio::LiveInputOptions input_options(const LiveOptions& o) {
  audio::LiveInputOptions in;
  in.input = o.input;
  in.speed = o.speed;
  if (!o.raw.empty()) in.raw = audio::RawFormat{audio::parse_raw_encoding(o.raw), o.rate, o.channels};
  return in;
}

// Whether `path` writes where the console does: "-", a name of descriptor 1
// (/dev/stdout), or the very file or pipe standard output is. A terminal or
// /dev/null under its own name is a device the two may share.
bool is_console_output(const std::string& path) {
  if (path == "-" || path == "/dev/stdout" || path == "/dev/fd/1" || path == "/proc/self/fd/1") return true;
  struct stat named {}, out {};
  if (::stat(path.c_str(), &named) != 0 || ::fstat(STDOUT_FILENO, &out) != 0) return false;
  return !S_ISCHR(named.st_mode) && named.st_dev == out.st_dev && named.st_ino == out.st_ino;
}

// Before anything opens: the combinations CLI11's needs() cannot say.
void check_live_usage(const LiveOptions& o) {
  if (!o.raw.empty() && (o.rate <= 0 || o.channels <= 0)) throw UsageError("--raw", "needs --rate N and --channels N");
  if (o.raw.empty() && (o.rate > 0 || o.channels > 0))
    throw UsageError("--rate/--channels",
                     "only describe raw PCM: add --raw s16le|f32le (a WAV stream says its own format)");
  // A file or a device says its own format.
  if (!o.raw.empty() && o.input != "-") throw UsageError("--raw", "only applies to standard input (--input -)");
  if (o.speed_given && (o.input == "-" || o.input.empty()))
    throw UsageError("--speed", "plays a file (--input FILE); standard input and a device come at their own pace");
  // The console's beat lines go to standard output: a log there would be
  // interleaved with them, and neither could be read.
  if (!o.log.empty() && is_console_output(o.log))
    throw UsageError("--log", "standard output has the console's beat lines: give the log a file of its own");
}

void run_live(const LiveOptions& o) {
  check_live_usage(o);
  if (o.list_devices) {
    const auto devices = audio::list_input_devices();
    if (devices.empty()) std::cout << "no capture devices\n";
    for (const auto& d : devices) std::cout << d << "\n";
    return;
  }
  // The log is written from the first line on: it must not be the music.
  check_outputs({o.input == "-" ? std::string() : o.input, o.poses_file}, {o.log});
  audio::LiveConfig in_cfg;
  in_cfg.timeout_s = o.timeout_s;
  dance::LiveSessionConfig session_cfg;
  if (beat::causal_is_learned(beat::parse_method(o.method)))
    session_cfg.network = beat::BeatNetwork::load_default_causal();
  dance::LiveSession session(session_cfg);
  in_cfg.sample_rate = session.sample_rate();
  const audio::LiveInputOptions in_opt = input_options(o);

  std::unique_ptr<robot::Backend> backend;
  std::optional<robot::PoseSet> poses;
  if (o.dance) {
    backend = make_backend(o.backend);
    poses = o.poses_file.empty() ? robot::baxter_poses() : load_dance_poses(o.poses_file, backend->model());
  }

  // Console, log and dancer first: learning every band (--precompute) is
  // done before the input opens, while no audio waits.
  dance::LiveConsole console(std::cout, o.format == "json" ? dance::ConsoleFormat::json : dance::ConsoleFormat::txt);
  session.add_listener(&console);
  const std::string input_name = o.input == "-" ? "stdin" : o.input.empty() ? "default capture device" : o.input;
  dance::LiveDanceConfig dance_cfg;
  if (o.dance) dance_cfg.move_margin_s = move_margin_s(*backend);
  std::unique_ptr<dance::LiveLogWriter> log;
  if (!o.log.empty()) {
    dance::LiveLogHeader h;
    h.version = kVersion;
    h.input = input_name;
    h.sample_rate = in_cfg.sample_rate;
    h.backend = o.dance ? backend->name() : "";
    h.beats_per_move = dance_cfg.learning.beats_per_move;
    if (poses) h.poses = poses->poses;
    h.started_unix_s = double(std::time(nullptr));
    log = std::make_unique<dance::LiveLogWriter>(o.log, h);
    session.add_listener(log.get());
  }
  std::unique_ptr<dance::LiveDancer> dancer;
  dance::StreamClock stream_clock;
  if (o.dance) {
    dancer = std::make_unique<dance::LiveDancer>(*backend, *poses, dance_cfg);
    // A real robot runs on the stream's clock, its moves on a thread of their
    // own (each takes 4 beats of real time; the audio must not wait for it).
    const bool real_time = tie_real_time_clock(*backend, [&stream_clock] { return stream_clock.now_s(); });
    session.set_dancer(dancer.get(), real_time);
    if (o.precompute) {
      std::vector<dance::LiveListener*> listeners{&console};
      if (log) listeners.push_back(log.get());
      const double ms = dancer->learn_all(listeners);
      std::cerr << "robodance: live: learned " << dancer->bands_learned() << " tempo bands in " << int(ms) << " ms\n";
    }
  }

  // Whatever ends this function, the dancer's thread is joined before the
  // dancer and its backend, declared after the session, are destroyed.
  struct DetachDancer {
    dance::LiveSession& session;
    ~DetachDancer() { session.set_dancer(nullptr); }
  } detach{session};

  std::unique_ptr<audio::LiveSource> input = audio::open_live_input(in_opt, in_cfg);
  const audio::LiveFormat& f = input->format();
  std::cerr << "robodance: live: " << f.name << " (" << f.kind << ", " << f.sample_rate << " Hz, " << f.channels
            << (f.channels == 1 ? " channel" : " channels") << ", " << f.encoding << ")"
            << (o.dance ? ", dancing on " + o.backend : std::string()) << "\n";
  input->set_warning_handler([&](const std::string& w) { session.warn(w); });

  util::InterruptScope signals;  // Ctrl-C ends the session cleanly (the log gets its end line), not mid-line
  const std::clock_t cpu0 = std::clock();
  const auto wall0 = std::chrono::steady_clock::now();
  std::string failure;
  try {
    for (auto block = input->next(); !block.empty() && !util::interrupted(); block = input->next()) {
      session.push(block);
      stream_clock.pushed(session.time_s());
    }
  } catch (const Error& e) {
    failure = e.what();  // the input stopped or broke: end the session cleanly first
    if (log) log->on_warning(session.time_s(), failure);  // the console gets it below, once
    if (o.format == "json") console.on_warning(session.time_s(), failure);
  }
  stream_clock.ended();
  try {
    session.finish();
  } catch (const Error& e) {
    // The robot faulted on its last move: after the session's end line.
    if (failure.empty()) failure = e.what();
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu_s = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const audio::LiveStats st = input->stats();
  char summary[256];
  std::snprintf(summary, sizeof summary,
                "robodance: live: %.1f s of audio in %.1f s, %lld beats, %d moves, CPU %.1f %% of one core, %lld "
                "overruns\n",
                session.time_s(), wall_s, static_cast<long long>(session.beats()), dancer ? dancer->moves() : 0,
                wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0, static_cast<long long>(st.overruns));
  std::cerr << summary;
  if (!failure.empty()) {
    print_error(failure);
    throw ExitStatus{1};
  }
}

}  // namespace

void register_live_command(CLI::App& app) {
  static LiveOptions o;
  auto* c = app.add_subcommand("live",
                               "Track the beat of music as it plays (capture device, standard input, or a file at real "
                               "speed); print each predicted beat, tempo changes, and optionally dance");
  c->add_option("--input", o.input,
                "Capture device (index or name; default: the default input), '-' for standard input (WAV, or raw "
                "with --raw), or a file to play at --speed");
  c->add_option("--raw", o.raw, "Standard input is raw PCM: s16le or f32le (with --rate and --channels)")
      ->check(CLI::IsMember({"s16le", "f32le"}));
  c->add_option("--rate", o.rate, "Sample rate of raw PCM [Hz]")->transform(int_range(8000, 192000));
  c->add_option("--channels", o.channels, "Channels of raw PCM")->transform(int_range(1, 64));
  auto* speed = c->add_option("--speed", o.speed, "Play a file at this many times real speed (0: as fast as possible)")
                    ->check(real_range(0.0, 1000.0))
                    ->capture_default_str();
  c->add_option("--timeout", o.timeout_s, "End with an error when no audio arrives for this long [s]")
      ->check(real_range(0.1, 3600.0))
      ->capture_default_str();
  c->add_option("--format", o.format,
                "txt, or json: one object a line, a beat is {\"beat\": s, \"bpm\": .., \"confidence\": ..}")
      ->check(CLI::IsMember({"txt", "json"}))
      ->capture_default_str();
  auto* dance = c->add_flag("--dance", o.dance, "Dance: a move on a predicted beat, 4 beats long at the current tempo");
  // The dance's options: without --dance nothing would use them.
  c->add_option("--backend", o.backend, "Robot backend for --dance (" + backend_names() + ")")
      ->check(backend_check())
      ->capture_default_str()
      ->needs(dance);
  c->add_option("--poses", o.poses_file, "Pose file for --dance (default: the shipped 21 Baxter poses)")->needs(dance);
  c->add_flag("--precompute", o.precompute,
              "Learn the Q tables of every tempo band before dancing (else on demand; with --dance)")
      ->needs(dance);
  c->add_option("--log", o.log,
                "Session log (JSON Lines, written as it happens: beats, tempo, moves, rewards); a file, not "
                "standard output, which has the beat lines");
  c->add_flag("--list-devices", o.list_devices, "List the capture devices and exit");
  c->add_option("--method", o.method,
                "Causal tracker: paper (the paper's Davies two-state model), or any other method for the learned one "
                "(causal beat network + DBN filter); default: " +
                    std::string(beat::causal_is_learned(beat::default_method) ? "learned" : "paper"))
      ->check(CLI::IsMember(beat::method_names()))
      ->capture_default_str();
  c->callback([speed] {
    o.speed_given = speed->count() > 0;
    run_live(o);
  });
}

}  // namespace robodance::cli
