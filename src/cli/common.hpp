// Shared pieces of the subcommands: progress on a terminal, output files,
// running a job over many files in parallel without one bad file stopping
// the rest.
#pragma once
#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "robodance/error.hpp"

namespace robodance::cli {

/// Progress on stderr, only when stderr is a terminal (pipes and CI logs stay clean).
class Progress {
 public:
  Progress(std::string label, int total);
  ~Progress();
  void update(int done, const std::string& detail = "");
  void finish();

 private:
  std::string label_;
  int total_;
  bool tty_;
  bool open_ = false;
};

/// Writes `content` to `path` atomically, or to stdout when path is "-" or empty.
void emit(const std::string& path, const std::string& content);

/// A real-valued option's check: a number from lo to hi (lo itself excluded
/// when lo_open). CLI::Range lets NaN through, as every comparison with NaN
/// is false, and a NaN option would then be ignored or fail far from where
/// it was given.
CLI::Validator real_range(double lo, double hi, bool lo_open = false);

/// An integer option's check, added with ->transform(): a whole number from
/// lo to hi, rewritten in plain decimal. CLI::Range calls 1e3 "not in range"
/// when the problem is that it is not an integer, and CLI11 reads 010 as
/// octal 8; this says which, and 010 is ten.
CLI::Validator int_range(long long lo, long long hi);

/// A seed's check, added with ->transform(): a whole number from 0 to max.
/// CLI11 wraps -1 to 2^64-1 in an unsigned option and lets 2^64 through.
CLI::Validator seed_range(std::uint64_t max);

/// Bad usage found by a subcommand's own checks (an option's value or a
/// combination CLI11's checks cannot express, or known only once the work
/// shows it): printed in one line like any error, with exit status 2.
struct UsageError : Error {
  using Error::Error;
};

/// A CSV field as RFC 4180 has it: quoted when it holds a comma, a double
/// quote, CR or LF, with its quotes doubled; as it is otherwise.
std::string csv_field(const std::string& field);

/// Before any work starts: every output can be written there
/// (util::check_writable) and none is an input or another output
/// (util::check_distinct). Empty names are skipped.
void check_outputs(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs);

/// Before any work starts, for a command that reads its music twice: throws
/// Error(music, "a pipe, not a file: <why>, ...") when `music` is a pipe or
/// a socket (or a link to one, as `<(...)` is). A pipe's second read would
/// find nothing and fail far from the cause (after learning, for `dance
/// --video`).
void check_read_twice(const std::string& music, const std::string& why);

/// The name of the file standard input is redirected from, for a program
/// that must open it itself (ffmpeg muxing the video's sound). Throws
/// Error("stdin", ...) when it is not a file that can be named.
std::string stdin_file();

/// Whether a command running `busy` jobs at once leaves a core idle
/// (util::usable_cores: under `taskset -c 0` none): one file's committee may
/// then run its members in threads of their own.
bool cores_to_spare(int busy);

/// Runs job(i) for i in [0, n) on `jobs` threads. A job that throws records its
/// message (printed as "robodance: MESSAGE" on stderr, in input order) and the
/// others go on. Returns the number of failed jobs.
int run_parallel(int n, int jobs, const std::function<void(int)>& job, Progress* progress = nullptr,
                 const std::vector<std::string>* names = nullptr);

/// Thrown by a subcommand to end with a status after it has printed its own
/// messages (e.g. some of several files failed).
struct ExitStatus {
  int status;
};

/// Prints a one-line error the way every subcommand does.
void print_error(const std::string& message);

/// Each file of the command registers its subcommands here.
void register_beat_commands(CLI::App& app);
void register_example_command(CLI::App& app);
void register_pose_command(CLI::App& app);
void register_robot_commands(CLI::App& app);
void register_live_command(CLI::App& app);
void register_sim_robot_command(CLI::App& app);

}  // namespace robodance::cli
