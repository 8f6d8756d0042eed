// JackDevice: jackd -d dummy and jack_metro as child processes.
#include "support/jack_device.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "support/test_support.hpp"

namespace robodance::test {
namespace {

bool on_path(const std::string& tool) { return run_command("command -v " + tool).status == 0; }

// jack_lsp exits 0 whether or not a port matches: grep says whether it is
// there. In a subshell, or run_command's </dev/null would be grep's input.
bool has_port(const std::string& port) {
  return run_command("(jack_lsp 2>/dev/null | grep -qxF '" + port + "')").status == 0;
}

std::string last_line(const std::string& path) {
  std::ifstream f(path);
  std::string line, last = "no message";
  while (std::getline(f, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

std::optional<std::string> JackDevice::unavailable() {
  for (const char* tool : {"jackd", "jack_metro", "jack_lsp", "jack_connect"})
    if (!on_path(tool))
      return std::string(tool) + " is not installed (Debian package jackd2; scripts/setup.sh installs it)";
  return std::nullopt;
}

JackDevice::JackDevice(double bpm) {
  std::ostringstream name;
  name << "robodance_test_" << ::getpid() << "_" << std::chrono::steady_clock::now().time_since_epoch().count();
  server_ = name.str();
  log_ = dir_.file("jackd.log");
  ::setenv("JACK_DEFAULT_SERVER", server_.c_str(), 1);
  ::setenv("JACK_NO_AUDIO_RESERVATION", "1", 1);  // no D-Bus device reservation
  ::setenv("JACK_NO_START_SERVER", "1", 1);       // a client never starts a server of its own
  jackd_ = start_server();
  if (!jackd_->running()) {
    jackd_.reset();
    throw std::runtime_error("jack device: the JACK server did not start within 30 s (jackd: " + last_line(log_) + ")");
  }
  if (bpm > 0.0) {
    std::ostringstream b;
    b << bpm;
    // A 1.5 kHz click, 30 ms long, at -2 dB: the onset detector's clearest case.
    metro_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{"jack_metro", "-n", "metro", "-b", b.str(), "-f", "1500", "-D", "30", "-A", "0.8"});
    metro_port_ = "metro:" + std::to_string(int(bpm)) + "_bpm";
    if (!wait_until([&] { return !metro_->running() || has_port(metro_port_); }, 30.0) || !metro_->running()) {
      kill();
      throw std::runtime_error("jack device: jack_metro did not start within 30 s");
    }
  }
}

JackDevice::~JackDevice() { kill(); }

// Running once its ports are listed, else ended (a server that fails, e.g.
// "Too many servers already active", exits by itself). Not real-time: a test
// machine grants no RT priority, and the dummy driver keeps time by its clock.
std::unique_ptr<ChildProcess> JackDevice::start_server() {
  auto jackd = std::make_unique<ChildProcess>(std::vector<std::string>{"jackd", "--no-realtime", "-d", "dummy", "-r",
                                                                       "44100", "-p", "512", "-C", "2", "-P", "2"},
                                              "", log_);
  if (!wait_until([&] { return !jackd->running() || has_port("system:capture_2"); }, 30.0)) {
    jackd->signal(SIGKILL);
    jackd->wait(60.0);
  }
  return jackd;
}

bool JackDevice::connect_metronome(const std::string& client, double timeout_s) {
  if (!metro_) return false;
  // PortAudio registers a stream's ports (in_0, in_1) when it opens it.
  if (!wait_until([&] { return has_port(client + ":in_1"); }, timeout_s)) return false;
  for (const char* in : {":in_0", ":in_1"})
    if (run_command("jack_connect '" + metro_port_ + "' '" + client + in + "'").status != 0) return false;
  return true;
}

void JackDevice::kill() {
  if (!jackd_) return;
  jackd_->signal(SIGKILL);  // first, as an unplugged card goes: with the metronome still playing
  jackd_->wait(60.0);
  jackd_.reset();
  metro_.reset();  // SIGKILL: jack_metro outlives its server (it waits on, unaware)
  // A killed server stays in JACK's machine-wide registry (/dev/shm/
  // jack-shm-registry, 8 servers at most: then "Too many servers already
  // active") until a server of the same name starts; one that ends
  // normally leaves nothing. So a server of this name is started and ended.
  if (auto reaper = start_server(); reaper->running()) {
    reaper->signal(SIGTERM);
    reaper->wait(60.0);
  }
  // Its socket and semaphores, should the reaper not have run.
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec))
    if (e.path().filename().string().find("_" + server_ + "_") != std::string::npos)
      std::filesystem::remove(e.path(), ec);
}

}  // namespace robodance::test
