#include "common.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <thread>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/cores.hpp"

namespace robodance::cli {

Progress::Progress(std::string label, int total)
    : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() { finish(); }

void Progress::update(int done, const std::string& detail) {
  if (!tty_) return;
  std::fprintf(stderr, "\r\033[K%s [%d/%d] %s", label_.c_str(), done, total_, detail.c_str());
  std::fflush(stderr);
  open_ = true;
}

void Progress::finish() {
  if (tty_ && open_) std::fprintf(stderr, "\r\033[K");
  open_ = false;
}

CLI::Validator real_range(double lo, double hi, bool lo_open) {
  char desc[96];
  std::snprintf(desc, sizeof desc, "%c%g - %g]", lo_open ? '(' : '[', lo, hi);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = end != text.c_str() && *end == '\0' && std::isfinite(v);
        if (number && (lo_open ? v > lo : v >= lo) && v <= hi) return {};
        return "Value " + text + " not in range " + desc;
      },
      desc);
}

namespace {

// An optional sign and decimal digits: "42", "-1", "+7"; not "1e3", "2.5",
// "0x10" or " 3", which CLI11's own conversion would read or half-read.
bool is_integer_text(const std::string& text) {
  const std::size_t sign = !text.empty() && (text[0] == '-' || text[0] == '+');
  return text.size() > sign &&
         std::all_of(text.begin() + std::ptrdiff_t(sign), text.end(), [](unsigned char c) { return std::isdigit(c); });
}

// Where from_chars starts: it takes a '-' but not a '+'.
const char* digits_start(const std::string& text) { return text.data() + (text[0] == '+'); }

}  // namespace

CLI::Validator int_range(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + " - " + std::to_string(hi) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        if (!is_integer_text(text)) return "Value " + text + " is not an integer";
        long long v = 0;
        const auto r = std::from_chars(digits_start(text), text.data() + text.size(), v);
        if (r.ec != std::errc() || v < lo || v > hi) return "Value " + text + " not in range " + range;
        text = std::to_string(v);  // CLI11 converts with base 0: 010 would be 8
        return {};
      },
      range);
}

CLI::Validator seed_range(std::uint64_t max) {
  const std::string range = "[0 - " + std::to_string(max) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        if (!is_integer_text(text)) return "Value " + text + " is not an integer";
        std::uint64_t v = 0;
        const auto r = text[0] == '-' ? std::from_chars_result{nullptr, std::errc::result_out_of_range}
                                      : std::from_chars(digits_start(text), text.data() + text.size(), v);
        if (r.ec != std::errc() || v > max) return "Value " + text + " not in range " + range;
        text = std::to_string(v);
        return {};
      },
      range);
}

std::string csv_field(const std::string& field) {
  if (field.find_first_of(",\"\r\n") == std::string::npos) return field;
  std::string quoted = "\"";
  for (char c : field) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

void check_outputs(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs) {
  for (const std::string& out : outputs)
    if (!out.empty() && out != "-") util::check_writable(out);
  util::check_distinct(std::vector<std::filesystem::path>(inputs.begin(), inputs.end()),
                       std::vector<std::filesystem::path>(outputs.begin(), outputs.end()));
}

void check_read_twice(const std::string& music, const std::string& why) {
  if (music.empty()) return;
  std::error_code ec;
  // Follows links: <(...) is a link to a pipe, and "-" (standard input) is
  // fd 0, which may be a pipe or a file redirected in.
  const auto st = std::filesystem::status(audio::input_file(music), ec);
  const bool pipe = std::filesystem::is_fifo(st) || std::filesystem::is_socket(st);
  const std::string name = audio::input_name(music);
  if (pipe) throw Error(name, "a pipe, not a file: " + why + ", and a pipe can be read once; save it to a file");
  // Anything else (missing, a folder, a device) the decoder names, as for every command.
  if (music != "-" || std::filesystem::is_regular_file(st)) return;
  if (::isatty(STDIN_FILENO)) throw Error(name, "a terminal, not music: redirect the music in (< song.wav)");
  throw Error(name, "not a file: " + why + "; redirect a file in (< song.wav) or give its name");
}

std::string stdin_file() {
  struct stat in {}, named {};
  std::array<char, 4096> buf{};
  const ssize_t n = ::readlink(audio::input_file("-").c_str(), buf.data(), buf.size() - 1);
  // The link names the file; the same inode shows it was not replaced or unlinked since.
  if (n > 0 && buf[0] == '/' && ::fstat(STDIN_FILENO, &in) == 0 && S_ISREG(in.st_mode) &&
      ::stat(buf.data(), &named) == 0 && named.st_dev == in.st_dev && named.st_ino == in.st_ino)
    return std::string(buf.data(), std::size_t(n));
  throw Error(audio::input_name("-"),
              "the video's sound is read by ffmpeg, which needs the music's file: give its name");
}

void emit(const std::string& path, const std::string& content) {
  if (path.empty() || path == "-") {
    std::cout << content << std::flush;
    return;
  }
  util::write_text_atomic(path, content);
}

void print_error(const std::string& message) { std::cerr << "robodance: " << message << "\n"; }

bool cores_to_spare(int busy) { return util::usable_cores() > std::max(1, busy); }

int run_parallel(int n, int jobs, const std::function<void(int)>& job, Progress* progress,
                 const std::vector<std::string>* names) {
  std::vector<std::string> errors(n);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (int i; (i = next.fetch_add(1)) < n;) {
      try {
        job(i);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      const int d = ++done;
      if (progress) {
        std::lock_guard lock(progress_mutex);
        progress->update(d, names ? (*names)[i] : "");
      }
    }
  };
  jobs = std::max(1, std::min(jobs, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < jobs; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (progress) progress->finish();
  int failed = 0;
  for (const auto& e : errors)
    if (!e.empty()) {
      print_error(e);
      ++failed;
    }
  return failed;
}

}  // namespace robodance::cli
