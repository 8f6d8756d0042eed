#include "portaudio_util.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "robodance/error.hpp"

namespace robodance::audio::pa {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

int channels(const PaDeviceInfo* d, Direction dir) {
  return dir == Direction::input ? d->maxInputChannels : d->maxOutputChannels;
}

}  // namespace

Session::Session(const char* what) {
  QuietStderr quiet;
  if (const PaError e = Pa_Initialize(); e != paNoError)
    throw Error(what, std::string("cannot start PortAudio (") + Pa_GetErrorText(e) + ")");
}

Session::~Session() {
  if (!abandoned_) Pa_Terminate();
}

std::vector<PaDeviceIndex> devices(Direction dir) {
  std::vector<PaDeviceIndex> out;
  const PaDeviceIndex n = Pa_GetDeviceCount();
  for (PaDeviceIndex i = 0; i < n; ++i)
    if (const PaDeviceInfo* d = Pa_GetDeviceInfo(i); d && channels(d, dir) > 0) out.push_back(i);
  return out;
}

std::string describe(PaDeviceIndex i, Direction dir) {
  const PaDeviceInfo* d = Pa_GetDeviceInfo(i);
  char buf[320];
  std::snprintf(buf, sizeof buf, "%d: %s (%d channels, %.0f Hz)", int(i), d->name, channels(d, dir),
                d->defaultSampleRate);
  return buf;
}

std::string available(Direction dir) {
  std::string s;
  for (PaDeviceIndex i : devices(dir)) s += (s.empty() ? "" : "; ") + describe(i, dir);
  return s.empty() ? std::string("none") : s;
}

PaDeviceIndex find_device(Direction dir, const std::string& want, const char* what, const std::string& none,
                          const std::string& hint) {
  const bool in = dir == Direction::input;
  const auto found = devices(dir);
  if (want.empty()) {
    const PaDeviceIndex d = in ? Pa_GetDefaultInputDevice() : Pa_GetDefaultOutputDevice();
    if (d == paNoDevice || found.empty())
      throw Error(what, none + " (PortAudio sees " + std::to_string(std::max(0, int(Pa_GetDeviceCount()))) +
                            " devices, none with " + (in ? "input" : "output") + " channels)" + hint);
    return d;
  }
  if (std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const int i = std::stoi(want);
    if (std::find(found.begin(), found.end(), PaDeviceIndex(i)) != found.end()) return PaDeviceIndex(i);
  }
  for (PaDeviceIndex i : found)
    if (Pa_GetDeviceInfo(i)->name == want) return i;
  for (PaDeviceIndex i : found)
    if (lower(Pa_GetDeviceInfo(i)->name).find(lower(want)) != std::string::npos) return i;
  throw Error(what, std::string("no ") + (in ? "input" : "output") + " device matches '" + want +
                        "' (have: " + available(dir) + ")");
}

}  // namespace robodance::audio::pa
