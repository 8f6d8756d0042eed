// End-to-end tests of the robodance command: music in, beats and a dance out,
// and every kind of bad input answered with one line and a non-zero status.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cmath>
#include <thread>
#include <csignal>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <sstream>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/version.hpp"
#include "support/child_process.hpp"
#include "support/test_support.hpp"

namespace {
using robodance::test::run_command;
using robodance::test::TempDir;

const std::string kCli = ROBODANCE_CLI;

std::string q(const std::string& s) { return "'" + s + "'"; }

std::vector<double> parse_times(const std::string& text) {
  std::vector<double> t;
  std::istringstream in(text);
  for (double v; in >> v;) t.push_back(v);
  return t;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    track_ = new robodance::audio::SynthTrack(robodance::audio::synth_track({.bpm = 120, .duration_s = 20}));
    wav_ = dir_->file("track.wav");
    robodance::audio::write_wav(wav_, track_->samples, track_->sample_rate, 1);
  }
  static void TearDownTestSuite() {
    delete track_;
    delete dir_;
  }
  static TempDir* dir_;
  static robodance::audio::SynthTrack* track_;
  static std::string wav_;
};
TempDir* Cli::dir_ = nullptr;
robodance::audio::SynthTrack* Cli::track_ = nullptr;
std::string Cli::wav_;

TEST_F(Cli, VersionMatchesTheProject) {
  auto r = run_command(kCli + " --version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find(robodance::kVersion), std::string::npos) << r.out;
}

TEST_F(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"beats", "tempo", "plot", "example", "poses"}) {
    auto r = run_command(kCli + " " + sub + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub << ": " << r.out;
  }
}

TEST_F(Cli, UnknownSubcommandIsAUsageError) {
  auto r = run_command(kCli + " dancefloor");
  EXPECT_EQ(r.status, 2);
}

TEST_F(Cli, BeatsOfTheExampleTrackMatchTheTruth) {
  for (const char* method : {"multifeature", "paper", "learned", "learned --realtime", "paper --realtime"}) {
    auto r = run_command(kCli + " beats " + q(wav_) + " --method " + method);
    ASSERT_EQ(r.status, 0) << method << ": " << r.err;
    const auto est = parse_times(r.out);
    // Millisecond precision, one time a line.
    EXPECT_EQ(count_lines(r.out), int(est.size()));
    EXPECT_GE(robodance::test::beat_f_measure(track_->beats_s, est), 0.9) << method;
  }
}

TEST_F(Cli, TempoPrintsOneNumber) {
  auto r = run_command(kCli + " tempo " + q(wav_));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NEAR(std::stod(r.out), 120.0, 1.0) << r.out;
  EXPECT_EQ(count_lines(r.out), 1);
}

// A clip shorter than the paper's first analysis has onsets but no beat:
// nan and a warning, as for silence, not a tempo of 0.0.
TEST_F(Cli, AClipTooShortForABeatHasNoTempo) {
  const std::string clip = dir_->file("clip.wav");
  const std::vector<float> head(track_->samples.begin(), track_->samples.begin() + track_->sample_rate / 10);
  robodance::audio::write_wav(clip, head, track_->sample_rate, 1);
  for (const std::string method : {"paper", "multifeature"}) {
    auto r = run_command(kCli + " tempo " + q(clip) + " --method " + method);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.out, "nan\n") << method;
    EXPECT_EQ(count_lines(r.err), 1) << method << ": " << r.err;
    EXPECT_EQ(r.err.rfind("robodance: " + clip + ": ", 0), 0u) << r.err;
  }
}

// A CSV table has no visit counts, so the varied dance cannot keep to the
// moves learning saw earn +2: said, and not said for the JSON table.
TEST_F(Cli, AVariedDanceFromACsvTableSaysItHasNoVisitCounts) {
  const std::string json = dir_->file("v.json"), csv = dir_->file("v.csv");
  auto l = run_command(kCli + " learn " + q(wav_) + " --moves 100 -o " + q(json) + " --csv " + q(csv));
  ASSERT_EQ(l.status, 0) << l.err;
  auto from_json = run_command(kCli + " dance " + q(wav_) + " --q " + q(json) + " -o " + q(dir_->file("dj.json")));
  ASSERT_EQ(from_json.status, 0) << from_json.err;
  EXPECT_EQ(from_json.err.find("no visit counts"), std::string::npos) << from_json.err;
  auto from_csv = run_command(kCli + " dance " + q(wav_) + " --q " + q(csv) + " -o " + q(dir_->file("dc.json")));
  ASSERT_EQ(from_csv.status, 0) << from_csv.err;
  EXPECT_NE(from_csv.err.find("robodance: " + csv + ": no visit counts (a CSV table)"), std::string::npos)
      << from_csv.err;
  auto greedy = run_command(kCli + " dance " + q(wav_) + " --q " + q(csv) + " --policy greedy -o " +
                            q(dir_->file("dg.json")));
  ASSERT_EQ(greedy.status, 0) << greedy.err;
  EXPECT_EQ(greedy.err.find("no visit counts"), std::string::npos) << "the greedy dance needs only the values";
}

TEST_F(Cli, JsonHasBpmBeatsTempoCurveAndMeter) {
  auto r = run_command(kCli + " beats " + q(wav_) + " --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j.at("bpm").get<double>(), 120.0, 1.0);
  EXPECT_GT(j.at("beats").size(), 30u);
  ASSERT_FALSE(j.at("tempo_curve").empty());
  EXPECT_EQ(j.at("tempo_curve")[0].size(), 2u);
  EXPECT_EQ(j.at("meter").get<int>(), 4);
}

TEST_F(Cli, CommitteeJsonNamesTheTrackerItKept) {
  auto r = run_command(kCli + " beats " + q(wav_) + " --method committee --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("method"), "committee");
  const std::string kept = j.at("kept_tracker");
  EXPECT_TRUE(kept == "learned" || kept == "learned causal" || kept == "multifeature") << kept;
  EXPECT_NEAR(j.at("bpm").get<double>(), 120.0, 1.0);
  // The other methods have no such field.
  EXPECT_FALSE(nlohmann::json::parse(run_command(kCli + " beats " + q(wav_) + " --format json").out).contains("kept_tracker"));
}

TEST_F(Cli, LearningOnTheCommitteesBeatsSaysWhoseTheyAre) {
  TempDir d;
  auto r = run_command(kCli + " learn " + q(wav_) + " --method committee --moves 40 -o " + q(d.file("q.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE((r.out + r.err).find(", kept by the committee\n"), std::string::npos) << r.out << r.err;
  r = run_command(kCli + " learn " + q(wav_) + " --moves 40 -o " + q(d.file("q2.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ((r.out + r.err).find("committee"), std::string::npos) << "other methods do not say it";
}

TEST_F(Cli, CsvHasAHeaderAndARowPerBeat) {
  auto r = run_command(kCli + " beats " + q(wav_) + " --format csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("beat,time_s\n", 0), 0u);
  EXPECT_GT(count_lines(r.out), 30);
}

TEST_F(Cli, OutputFileIsWrittenWhole) {
  const std::string out = dir_->file("beats.txt");
  auto r = run_command(kCli + " beats " + q(wav_) + " -o " + q(out));
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream f(out);
  std::stringstream s;
  s << f.rdbuf();
  EXPECT_GT(parse_times(s.str()).size(), 30u);
}

TEST_F(Cli, BadFilesGetOneLineNamingTheFile) {
  TempDir d;
  const std::string missing = d.file("missing.wav");
  const std::string text = d.file("notes.wav");
  std::ofstream(text) << "this is not audio\n";
  const std::string empty = d.file("empty.flac");
  std::ofstream(empty).close();
  for (const std::string& bad : {missing, text, empty, d.path().string()}) {
    auto r = run_command(kCli + " beats " + q(bad));
    EXPECT_EQ(r.status, 1) << bad;
    EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
    // mpg123 may add its own note on stderr for non-audio bytes; ours is one line.
    int ours = 0;
    std::istringstream lines(r.err);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("robodance:", 0) == 0) ++ours;
    EXPECT_EQ(ours, 1) << r.err;
  }
}

// Outputs that are not regular files are written, never replaced: as root a
// rename over a device node would destroy it. Nodes are made in a temp folder.
TEST_F(Cli, OutputsThatAreNotRegularFilesAreWrittenInPlace) {
  TempDir d;
  auto r = run_command(kCli + " beats " + q(wav_) + " --method paper -o -");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GT(parse_times(r.out).size(), 20u);
  const std::string link = d.file("link.txt"), real = d.file("real.txt");
  std::ofstream(real) << "old";
  std::filesystem::create_symlink(real, link);
  r = run_command(kCli + " beats " + q(wav_) + " --method paper -o " + q(link));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::is_symlink(std::filesystem::symlink_status(link)));
  EXPECT_GT(std::filesystem::file_size(real), 100u);
  if (::geteuid() != 0) GTEST_SKIP() << "mknod needs root";
  const std::string null = d.file("null"), full = d.file("full");
  ASSERT_EQ(::mknod(null.c_str(), S_IFCHR | 0666, makedev(1, 3)), 0);
  ASSERT_EQ(::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)), 0);
  r = run_command(kCli + " beats " + q(wav_) + " --method paper -o " + q(null));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::is_character_file(null));
  r = run_command(kCli + " beats " + q(wav_) + " --method paper --format json -o " + q(full));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(full + ": write failed (No space left on device)"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_TRUE(std::filesystem::is_character_file(full));
}

// Inputs that are pipes or devices. A text input is read once (a pipe gives
// its bytes once: render used to open its file twice and wait for ever on a
// named pipe), and an endless device given as one is an error at a cap, not
// a read that never ends. The nodes are made in a temp folder.
TEST_F(Cli, InputsThatArePipesOrDevicesAreReadOnceAndBounded) {
  TempDir d;
  const std::string log = d.file("session.jsonl"), fifo = d.file("fifo");
  auto r = run_command(kCli + " live --input " + q(wav_) + " --speed 0 --method paper --log " + q(log));
  ASSERT_EQ(r.status, 0) << r.err;
  std::string text;
  {
    std::ifstream in(log);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // The log fits the pipe's buffer, so the writer's write never waits for a reader.
  ASSERT_LT(text.size(), 65536u);
  std::thread writer([&] { std::ofstream(fifo) << text; });
  // The session ran without --dance: read whole from the pipe, it has no moves.
  r = run_command("timeout 60 " + kCli + " render " + q(fifo) + " -o " + q(d.file("x.mp4")));
  // Had render never opened the pipe, this lets the writer's open return.
  const int unblock = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  writer.join();
  if (unblock >= 0) ::close(unblock);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err, "robodance: " + fifo + ": the session has no moves to show (was it run with --dance?)\n");
  // The commands that read their music twice refuse a pipe before any work
  // (dance --video used to learn, dance, then fail to find the music).
  for (const std::string& args : {" plot " + q(fifo) + " -o " + q(d.file("p.png")),
                                  " dance " + q(fifo) + " --video " + q(d.file("v.mp4")) + " -o " + q(d.file("d.json")),
                                  " render " + q(log) + " " + q(fifo) + " -o " + q(d.file("v.mp4"))}) {
    r = run_command("timeout 60 " + kCli + args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("robodance: " + fifo + ": a pipe, not a file: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("reads the music"), std::string::npos) << r.err;
  }
  if (::geteuid() != 0) GTEST_SKIP() << "mknod needs root";
  const std::string zero = d.file("zero");
  ASSERT_EQ(::mknod(zero.c_str(), S_IFCHR | 0666, makedev(1, 5)), 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" poses " + q(zero), "more than 16 MiB: not a pose file"},
      {" learn " + q(wav_) + " --moves 100 --poses " + q(zero) + " -o " + q(d.file("q.json")),
       "more than 16 MiB: not a pose file"},
      {" dance " + q(wav_) + " --q " + q(zero) + " -o " + q(d.file("d.json")), "more than 256 MiB: not a Q table file"},
      {" render " + q(zero) + " -o " + q(d.file("x.mp4")), "more than 256 MiB: not a choreography or session log"}};
  for (const auto& [args, problem] : cases) {
    r = run_command("timeout 60 " + kCli + args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err, "robodance: " + zero + ": " + problem + "\n") << args;
  }
  EXPECT_TRUE(std::filesystem::is_character_file(zero));
}

// "-" is standard input: a pipe (spooled, src/audio/spool.hpp) or a file
// redirected in reads as the file itself; nothing on it, or "-" twice, is
// one line. The commands that read the music twice take a redirected file,
// not a pipe.
TEST_F(Cli, MusicOnStandardInputIsDash) {
  auto r = run_command(kCli + " beats " + q(wav_));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string want = r.out;
  ASSERT_GT(count_lines(want), 10);
  for (const std::string& cmd : {"(cat " + q(wav_) + " | " + kCli + " beats -)", "(" + kCli + " beats - < " + q(wav_) + ")"}) {
    r = run_command(cmd);
    EXPECT_EQ(r.status, 0) << cmd << ": " << r.err;
    EXPECT_EQ(r.out, want) << cmd;
  }
  r = run_command(kCli + " beats -");  // run_command's standard input is /dev/null
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "robodance: stdin: empty (nothing came through the pipe)\n");
  // A pipe given twice, by one name or two, would be split between them; a
  // file redirected in reads twice.
  r = run_command("(cat " + q(wav_) + " | " + kCli + " beats - -)");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "robodance: stdin: given more than once: a pipe can be read once\n");
  r = run_command("(cat " + q(wav_) + " | " + kCli + " tempo - /dev/stdin)");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "robodance: /dev/stdin: the same pipe as stdin: a pipe can be read once\n");
  r = run_command("(" + kCli + " beats - - < " + q(wav_) + ")");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), 2 * count_lines(want));  // "-<TAB>time" lines, both times the whole song

  TempDir d;
  r = run_command("(" + kCli + " plot - -o " + q(d.file("p.png")) + " < " + q(wav_) + ")");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(d.file("p.png")));
  r = run_command("(cat " + q(wav_) + " | " + kCli + " plot - -o " + q(d.file("p2.png")) + ")");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("robodance: stdin: a pipe, not a file: ", 0), 0u) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("p2.png")));
}

// An output folder that does not exist is found before the work starts (a
// learning run on the robot takes most of an hour), in one line naming the
// path, and nothing is left behind.
TEST_F(Cli, AMissingOutputFolderIsNamedBeforeAnyWork) {
  TempDir d;
  const std::string missing = d.file("no-such-folder");
  for (const std::string& args : {" learn " + q(wav_) + " -o " + q(missing + "/q.json"),
                                  " dance " + q(wav_) + " -o " + q(missing + "/dance.json"),
                                  " dance " + q(wav_) + " -o " + q(d.file("dance.json")) + " --video " +
                                      q(missing + "/dance.mp4")}) {
    const auto r = run_command(kCli + args);
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("cannot write in " + missing + " (No such file or directory)"), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("learned"), std::string::npos) << "learned before failing: " << r.out;
    EXPECT_EQ(r.err.find("learned"), std::string::npos) << "learned before failing: " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(missing));
  EXPECT_TRUE(std::filesystem::is_empty(d.path()));
}

// An output that names an input (itself, through a link, or a hard link)
// would destroy what is being read: every subcommand refuses it before any
// work, in one line, and the input is left as it was. So are two outputs
// given one path (one would be lost).
TEST_F(Cli, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
  TempDir d;
  const std::string music = d.file("music.wav"), table = d.file("q.json"), link = d.file("link.wav"),
                    hard = d.file("hard.wav");
  std::filesystem::copy_file(wav_, music);
  std::filesystem::create_symlink(music, link);
  std::filesystem::create_hard_link(music, hard);
  auto r = run_command(kCli + " learn " + q(music) + " --moves 30 -o " + q(table));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string music_bytes = slurp(music), table_bytes = slurp(table);
  const std::string m = q(music), t = q(table);
  const std::vector<std::string> cases = {
      " beats " + m + " -o " + m,
      " tempo " + m + " -o " + q(link),
      " beats " + m + " -o " + q(hard),
      " plot " + m + " -o " + m,
      " learn " + m + " --moves 30 -o " + m,
      " learn " + m + " --moves 30 -o " + q(d.file("a.json")) + " --csv " + q(d.file("a.json")),
      " dance " + m + " --q " + t + " -o " + t,
      " dance " + m + " --moves 30 -o " + q(d.file("d.json")) + " --save-q " + m,
      " example -o " + q(d.file("e.wav")) + " --beats " + q(d.file("e.wav")),
      " live --input " + m + " --speed 0 --log " + m,
  };
  for (const std::string& args : cases) {
    r = run_command(kCli + args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_TRUE(r.err.find("is also an input") != std::string::npos ||
                r.err.find("the same file as the input") != std::string::npos ||
                r.err.find("named for two outputs") != std::string::npos)
        << args << "\n" << r.err;
  }
  EXPECT_TRUE(slurp(music) == music_bytes) << "an input was overwritten";
  EXPECT_TRUE(slurp(table) == table_bytes) << "the Q table was overwritten";
  EXPECT_TRUE(std::filesystem::is_symlink(std::filesystem::symlink_status(link)));
  EXPECT_FALSE(std::filesystem::exists(d.file("a.json")));
  EXPECT_FALSE(std::filesystem::exists(d.file("e.wav")));
}

// NaN passes every "lo <= x <= hi" test by failing none: a real-valued
// option refuses it as a usage error, as it does a value out of range.
TEST_F(Cli, NaNAndOutOfRangeRealOptionsAreUsageErrors) {
  TempDir d;
  const std::string out = d.file("x.wav");
  for (const std::string& args : {" example -o " + q(out) + " --bpm-end nan", " example -o " + q(out) + " --bpm nan",
                                  " example -o " + q(out) + " --duration inf",
                                  " learn " + q(wav_) + " -o " + q(d.file("q.json")) + " --alpha 0",
                                  " learn " + q(wav_) + " -o " + q(d.file("q.json")) + " --gamma nan",
                                  " live --input " + q(wav_) + " --speed nan"}) {
    const auto r = run_command(kCli + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("not in range"), std::string::npos) << args << "\n" << r.err;
  }
  EXPECT_TRUE(std::filesystem::is_empty(d.path()));
}

// A file played slower than real time hands a block over only when it has
// "played"; when the input timeout gives up first, the session ends then,
// not when the next block would have come (minutes later at this speed).
TEST_F(Cli, ASlowFileEndsAtTheInputTimeout) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_command(kCli + " live --input " + q(wav_) + " --speed 0.0001 --timeout 1");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("no audio for 1.0 s"), std::string::npos) << r.err;
  EXPECT_LT(took, 20.0) << "ended long after its input timeout";
}

// An MP4 cannot go to a pipe (its muxer seeks back to write the index, and
// ffmpeg waits for ever to open a FIFO nobody reads): refused at once.
TEST_F(Cli, AVideoToAPipeIsRefusedBeforeAnyWork) {
  TempDir d;
  const std::string fifo = d.file("video.mp4");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto r = run_command("timeout 60 " + kCli + " dance " + q(wav_) + " -o " + q(d.file("d.json")) + " --video " +
                             q(fifo));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find(fifo + ": not a regular file"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("d.json")));
}

// Learning moves between poses: a file of one is named, before any work.
TEST_F(Cli, APoseFileOfOnePoseIsNamed) {
  TempDir d;
  const std::string one = d.file("one.txt");
  std::ofstream(one) << "home: 0 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n";
  const auto r = run_command(kCli + " learn " + q(wav_) + " --poses " + q(one) + " -o " + q(d.file("q.json")));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find(one + ": has one pose: a dance moves between at least two"), std::string::npos) << r.err;
}

TEST_F(Cli, OneBadFileDoesNotStopTheOthers) {
  TempDir d;
  const std::string missing = d.file("missing.wav");
  auto r = run_command(kCli + " tempo " + q(wav_) + " " + q(missing) + " " + q(wav_) + " --jobs 2");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(count_lines(r.out), 2) << r.out;
  EXPECT_NE(r.out.find(wav_ + "\t"), std::string::npos);
  EXPECT_NE(r.err.find(missing), std::string::npos);
}

TEST_F(Cli, SilenceHasNoBeatsAndSaysSo) {
  TempDir d;
  const std::string silent = d.file("silence.wav");
  std::vector<float> zeros(44100 * 8, 0.0f);
  robodance::audio::write_wav(silent, zeros, 44100, 1);
  auto r = run_command(kCli + " beats " + q(silent));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("silence"), std::string::npos) << r.err;
}

TEST_F(Cli, ExampleWritesTheTrackAndItsBeats) {
  TempDir d;
  auto r = run_command(kCli + " example -o " + q(d.file("ex.wav")) + " --bpm 90 --duration 8 --beats " +
                       q(d.file("ex.beats")));
  ASSERT_EQ(r.status, 0) << r.err;
  robodance::audio::Decoder dec(d.file("ex.wav"));
  EXPECT_NEAR(dec.info().duration_s(), 8.0, 0.01);
  std::ifstream f(d.file("ex.beats"));
  std::stringstream s;
  s << f.rdbuf();
  const auto beats = parse_times(s.str());
  ASSERT_GE(beats.size(), 2u);
  EXPECT_NEAR(beats[1] - beats[0], 60.0 / 90.0, 1e-3);
}

TEST_F(Cli, PlotWritesAPng) {
  TempDir d;
  const std::string png = d.file("fig.png");
  auto r = run_command(kCli + " plot " + q(wav_) + " -o " + q(png));
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream f(png, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST_F(Cli, PosesListsAndChecksTheShippedSet) {
  auto r = run_command(kCli + " poses");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("21 poses"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("home"), std::string::npos);
  r = run_command(kCli + " poses " + q(std::string(ROBODANCE_SOURCE_DIR) + "/data/baxter_poses.txt"));
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST_F(Cli, BadPoseFileNamesThePoseAndJoint) {
  TempDir d;
  const std::string f = d.file("poses.txt");
  std::ofstream(f) << "home: 0 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n"
                      "too_far: 0 -0.55 0 2.9 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n";
  // left_e1 = 2.9 is above its limit 2.618
  auto r = run_command(kCli + " poses " + q(f));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("too_far"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("left_e1"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

TEST_F(Cli, LearnThenDanceOnTheExampleTrack) {
  TempDir d;
  const std::string qj = d.file("q.json"), qc = d.file("q.csv"), curve = d.file("curve.png");
  auto r = run_command(kCli + " learn " + q(wav_) + " --moves 300 --seed 3 -o " + q(qj) + " --csv " + q(qc) +
                       " --curve " + q(curve));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto table = nlohmann::json::parse(slurp(qj));
  EXPECT_EQ(table.at("poses").size(), 21u);
  EXPECT_EQ(count_lines(slurp(qc)), 22);  // header + 21 states
  EXPECT_TRUE(std::filesystem::exists(curve));

  const std::string dj = d.file("dance.json"), traj = d.file("traj.csv");
  r = run_command(kCli + " dance " + q(wav_) + " --q " + q(qj) + " -o " + q(dj) + " --trajectory " + q(traj));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto dance = nlohmann::json::parse(slurp(dj));
  EXPECT_EQ(dance.at("beats_per_move").get<int>(), 4);
  EXPECT_NEAR(dance.at("bpm").get<double>(), 120.0, 1.0);
  const auto& moves = dance.at("moves");
  ASSERT_GE(moves.size(), 8u);  // 20 s at 120 BPM: 40 beats, 9 moves of 4
  // Each move spans 4 beats (2.0 s at 120 BPM), back to back, starting on the first beat.
  EXPECT_NEAR(moves[0].at("start").get<double>(), track_->beats_s[0], 0.07);
  for (std::size_t i = 0; i < moves.size(); ++i) {
    EXPECT_NEAR(moves[i].at("end").get<double>() - moves[i].at("start").get<double>(), 2.0, 0.1) << i;
    if (i > 0) {
      EXPECT_NEAR(moves[i].at("start").get<double>(), moves[i - 1].at("end").get<double>(), 1e-6);
    }
    EXPECT_NE(moves[i].at("from"), moves[i].at("to"));
  }
  // The trajectory: time + 14 joints at 100 Hz.
  std::istringstream csv(slurp(traj));
  std::string header, l1, l2;
  std::getline(csv, header);
  std::getline(csv, l1);
  std::getline(csv, l2);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 14);
  EXPECT_EQ(header.rfind("time,left_s0", 0), 0u) << header;
  EXPECT_NEAR(std::stod(l2) - std::stod(l1), 0.01, 1e-6);
}

// The quick start's steps (scripts/quickstart.sh), video aside: its 30 s dance
// of 12 moves visits at least 10 poses, every move on the beat.
TEST_F(Cli, TheQuickStartDanceVisitsTenPosesOnTheBeat) {
  TempDir d;
  const std::string wav = d.file("example.wav"), qj = d.file("q.json"), dj = d.file("dance.json");
  ASSERT_EQ(run_command(kCli + " example -o " + q(wav) + " --bpm 100 --duration 30").status, 0);
  auto r = run_command(kCli + " learn " + q(wav) + " --moves 1000 --seed 1 -o " + q(qj));
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_command(kCli + " dance " + q(wav) + " --q " + q(qj) + " -o " + q(dj));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto dance = nlohmann::json::parse(slurp(dj));
  EXPECT_EQ(dance.at("policy").get<std::string>(), "varied");
  const auto& moves = dance.at("moves");
  ASSERT_EQ(moves.size(), 12u);
  std::set<std::string> poses;
  for (const auto& m : moves) {
    EXPECT_EQ(m.at("reward").get<double>(), 2.0) << m.dump();
    poses.insert(m.at("to").get<std::string>());
  }
  EXPECT_GE(poses.size(), 10u);
  // The paper's greedy dance stays one option away (and on the beat too).
  r = run_command(kCli + " dance " + q(wav) + " --q " + q(qj) + " --policy greedy -o " + q(dj));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto greedy = nlohmann::json::parse(slurp(dj));
  EXPECT_EQ(greedy.at("policy").get<std::string>(), "greedy");
  for (const auto& m : greedy.at("moves")) EXPECT_EQ(m.at("reward").get<double>(), 2.0) << m.dump();
}

TEST_F(Cli, DanceLearnsFirstWhenNoTableIsGiven) {
  TempDir d;
  auto r = run_command(kCli + " dance " + q(wav_) + " --moves 200 -o " + q(d.file("d.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GT(nlohmann::json::parse(slurp(d.file("d.json"))).at("moves").size(), 5u);
}

TEST_F(Cli, SameSeedSameTable) {
  TempDir d;
  for (const char* name : {"a.json", "b.json"}) {
    auto r = run_command(kCli + " learn " + q(wav_) + " --moves 200 --seed 9 -o " + q(d.file(name)));
    ASSERT_EQ(r.status, 0) << r.err;
  }
  EXPECT_EQ(nlohmann::json::parse(slurp(d.file("a.json"))).at("values"),
            nlohmann::json::parse(slurp(d.file("b.json"))).at("values"));
}

TEST_F(Cli, BadQTableIsRefusedAndNothingIsWritten) {
  TempDir d;
  const std::string bad = d.file("q.json"), out = d.file("dance.json");
  std::ofstream(bad) << "{\"poses\": [\"home\"], \"values\": [[";  // corrupt
  auto r = run_command(kCli + " dance " + q(wav_) + " --q " + q(bad) + " -o " + q(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(Cli, NoBeatsNoDance) {
  TempDir d;
  const std::string silent = d.file("silence.wav"), out = d.file("q.json");
  std::vector<float> zeros(44100 * 8, 0.0f);
  robodance::audio::write_wav(silent, zeros, 44100, 1);
  auto r = run_command(kCli + " learn " + q(silent) + " -o " + q(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no detectable beats"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// A backend name is an option's value: bad usage (2), said before any work.
TEST_F(Cli, UnknownBackendIsAClearError) {
  TempDir d;
  auto r = run_command(kCli + " learn " + q(wav_) + " --backend hoverboard -o " + q(d.file("q.json")));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--backend: unknown robot backend 'hoverboard'"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

#ifdef ROBODANCE_HAVE_MUJOCO
// The video's sound from music redirected in: ffmpeg is given the file's
// name (it cannot share robodance's standard input); from a device, an error.
TEST_F(Cli, DanceVideoOfMusicOnStandardInput) {
  if (run_command("command -v ffprobe").status != 0) GTEST_SKIP() << "ffprobe is not installed";
  TempDir d;
  const std::string clip = d.file("clip.wav"), video = d.file("dance.mp4");
  const auto t = robodance::audio::synth_track({.bpm = 120, .duration_s = 6});
  robodance::audio::write_wav(clip, t.samples, t.sample_rate, 1);
  auto r = run_command("(" + kCli + " dance - --moves 100 -o " + q(d.file("d.json")) + " --video " + q(video) +
                       " --size 160x90 < " + q(clip) + ")");
  ASSERT_EQ(r.status, 0) << r.err;
  auto probe = run_command("ffprobe -v error -show_entries stream=codec_type -of csv=p=0 " + q(video));
  EXPECT_NE(probe.out.find("video"), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find("audio"), std::string::npos) << probe.out;
  r = run_command(kCli + " dance - --moves 100 -o " + q(d.file("d2.json")) + " --video " + q(d.file("v2.mp4")));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err.rfind("robodance: stdin: not a file: dance --video reads the music again", 0), 0u) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("v2.mp4")));
}

TEST_F(Cli, DanceVideoOnThePhysicsBackend) {
  if (run_command("command -v ffprobe").status != 0) GTEST_SKIP() << "ffprobe is not installed";
  TempDir d;
  // A short clip keeps the render small: 6 s at 320x180.
  const std::string clip = d.file("clip.wav"), video = d.file("dance.mp4"), poster = d.file("poster.png");
  const auto t = robodance::audio::synth_track({.bpm = 120, .duration_s = 6});
  robodance::audio::write_wav(clip, t.samples, t.sample_rate, 1);
  auto r = run_command(kCli + " dance " + q(clip) + " --backend mujoco --moves 100 -o " + q(d.file("d.json")) +
                       " --video " + q(video) + " --size 320x180 --poster " + q(poster));
  ASSERT_EQ(r.status, 0) << r.err;
  auto probe = run_command("ffprobe -v error -show_entries stream=codec_type,width,height -of csv=p=0 " + q(video));
  EXPECT_NE(probe.out.find("video,320,180"), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find("audio"), std::string::npos) << probe.out;
  EXPECT_TRUE(std::filesystem::exists(poster));
}

// A poster time after the dance would draw its last frame: an error instead,
// of usage (the option's value), though known only once the dance is.
TEST_F(Cli, APosterTimeAfterTheDanceIsAnError) {
  TempDir d;
  const auto r = run_command(kCli + " dance " + q(wav_) + " --moves 30 -o " + q(d.file("d.json")) + " --poster " +
                             q(d.file("p.png")) + " --poster-time 1000 --size 160x90");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--poster-time: 1000.00 s is after the end of the dance"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("p.png")));
}

// A user's robot: its URDF, its poses, a poster drawn from its own visuals
// (tests/render/looks_test.cpp checks the pixels), no warning about meshes.
TEST_F(Cli, UrdfRobotDancesToAPoster) {
  TempDir d;
  const std::string toy = std::string(ROBODANCE_SOURCE_DIR) + "/tests/fixtures/toy_robot";
  const std::string poster = d.file("poster.png");
  auto r = run_command(kCli + " dance " + q(wav_) + " --moves 100 -o " + q(d.file("d.json")) + " --urdf " +
                       q(toy + "/urdf/toy.urdf") + " --urdf-base base --urdf-left-tip left_hand --urdf-right-tip right_hand" +
                       " --poses " + q(toy + "/poses.txt") + " --poster " + q(poster) + " --size 320x180");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.find("capsules"), std::string::npos) << r.err;
  EXPECT_GT(std::filesystem::file_size(poster), 1000u);
}

// The "a session log can be turned into a video afterwards".
TEST_F(Cli, ALiveSessionLogRendersToAVideo) {
  if (run_command("command -v ffprobe").status != 0) GTEST_SKIP() << "ffprobe is not installed";
  TempDir d;
  const std::string clip = d.file("clip.wav"), log = d.file("session.jsonl"), video = d.file("live.mp4");
  // 9 s: a move or two after the 6 s of context, and a short render.
  const auto t = robodance::audio::synth_track({.bpm = 120, .duration_s = 9});
  robodance::audio::write_wav(clip, t.samples, t.sample_rate, 1);
  auto r = run_command(kCli + " live --input " + q(clip) + " --speed 0 --dance --log " + q(log));
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_command(kCli + " render " + q(log) + " " + q(clip) + " -o " + q(video) + " --size 160x90");
  ASSERT_EQ(r.status, 0) << r.err;
  auto probe = run_command("ffprobe -v error -show_entries stream=codec_type,width,height -of csv=p=0 " + q(video));
  EXPECT_NE(probe.out.find("video,160,90"), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find("audio"), std::string::npos) << probe.out;
  // Without the music: a silent video; a choreography without it: an error.
  r = run_command(kCli + " render " + q(log) + " -o " + q(d.file("silent.mp4")) + " --size 160x90");
  ASSERT_EQ(r.status, 0) << r.err;
  probe = run_command("ffprobe -v error -show_entries stream=codec_type -of csv=p=0 " + q(d.file("silent.mp4")));
  EXPECT_EQ(probe.out.find("audio"), std::string::npos) << probe.out;
  ASSERT_EQ(run_command(kCli + " dance " + q(clip) + " --moves 100 -o " + q(d.file("d.json"))).status, 0);
  r = run_command(kCli + " render " + q(d.file("d.json")) + " -o " + q(d.file("x.mp4")));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("give its audio file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d.file("x.mp4")));
}

// Ctrl-C in the middle of a render (`render`, and `dance --video` once it has
// danced): one line naming the file, a non-zero exit, no temp file left
// beside it, and the old video untouched.
TEST_F(Cli, CtrlCDuringARenderKeepsTheOldVideo) {
  TempDir d;
  const std::string dj = d.file("d.json"), video = d.file("dance.mp4"), err = d.file("err.txt");
  ASSERT_EQ(run_command(kCli + " dance " + q(wav_) + " --moves 100 -o " + q(dj)).status, 0);
  const std::vector<std::vector<std::string>> commands = {
      {kCli, "render", dj, wav_, "-o", video, "--size", "320x180"},
      {kCli, "dance", wav_, "--moves", "100", "-o", d.file("d2.json"), "--video", video, "--size", "320x180"}};
  for (const auto& argv : commands) {
    SCOPED_TRACE(argv[1]);
    { std::ofstream(video) << "the old video"; }
    robodance::test::ChildProcess render(argv, "", err);
    // Wait until the render has begun (ffmpeg writes into the temp file beside the target).
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    auto others = [&] {
      int n = 0;
      for (const auto& e : std::filesystem::directory_iterator(d.path()))
        n += e.path().filename().string().find("dance.mp4.") != std::string::npos;
      return n;
    };
    while (others() == 0 && render.running() && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(render.running()) << "the render ended before it could be interrupted";
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    render.signal(SIGINT);
    const auto status = render.wait(20.0);
    ASSERT_TRUE(status.has_value()) << "still running after SIGINT";
    EXPECT_EQ(*status, 1);
    const std::string message = slurp(err);
    EXPECT_NE(message.find(video + ": interrupted (SIGINT)"), std::string::npos) << message;
    // dance also says what it learned before it rendered
    EXPECT_EQ(count_lines(message), argv[1] == "render" ? 1 : 2) << message;
    EXPECT_EQ(slurp(video), "the old video");
    EXPECT_EQ(others(), 0) << "a temp file was left behind";
  }
}
#endif

}  // namespace

namespace {

// The live path end to end: a WAV on standard input, beats out as JSON lines.
TEST_F(Cli, LiveFromStandardInputPrintsBeatsAsJsonLines) {
  for (const char* method : {"paper", "learned"}) {
    // In a subshell: run_command gives the command </dev/null, the inner redirect wins.
    auto r = run_command("(" + kCli + " live --input - --format json --method " + method + " < " + q(wav_) + ")");
    ASSERT_EQ(r.status, 0) << method << ": " << r.err;
    std::vector<double> beats;
    double bpm = 0;
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("beat")) {
        beats.push_back(j.at("beat").get<double>());
        bpm = j.at("bpm").get<double>();
        EXPECT_TRUE(j.contains("confidence"));
      }
    }
    // Causal: nothing before some context (6 s for the paper's, 2 s for the
    // learned tracker's); then the known grid.
    ASSERT_GT(beats.size(), 10u) << method;
    EXPECT_NEAR(bpm, 120.0, 2.5) << method;
    std::vector<double> truth;
    for (double t : track_->beats_s)
      if (t >= beats.front() - 0.05 && t <= 20.0) truth.push_back(t);
    std::vector<double> in_track;
    for (double t : beats)
      if (t <= 20.0) in_track.push_back(t);
    EXPECT_GE(robodance::test::beat_f_measure(truth, in_track), 0.9) << method;
  }
}

// The causal tracker (`--realtime`, `live`) of every method but the paper's
// is the learned one; `--method paper` is the paper's tracker, which is causal
// whether --realtime is asked or not.
TEST_F(Cli, TheCausalTrackerIsTheLearnedOneButForThePaper) {
  auto beats = [&](const std::string& args) {
    auto r = run_command(kCli + " beats " + q(wav_) + " " + args);
    EXPECT_EQ(r.status, 0) << args << ": " << r.err;
    return r.out;
  };
  const std::string learned = beats("--method learned --realtime"), paper = beats("--method paper");
  ASSERT_GT(count_lines(learned), 10);
  ASSERT_GT(count_lines(paper), 10);
  ASSERT_NE(learned, paper);  // two trackers: the equalities below can fail
  EXPECT_EQ(beats("--realtime"), learned);
  EXPECT_EQ(beats("--method multifeature --realtime"), learned);
  EXPECT_EQ(beats("--method committee --realtime"), learned);
  EXPECT_EQ(beats("--method paper --realtime"), paper);
  EXPECT_NE(beats("--realtime --format json").find("\"causal_tracker\": \"learned\""), std::string::npos);
  EXPECT_NE(beats("--method paper --realtime --format json").find("\"causal_tracker\": \"paper\""),
            std::string::npos);

  // live's default is the learned tracker too: on a steady tone (one onset)
  // it announces no beat, where the paper's tracker, left as the paper has
  // it, follows the tone.
  TempDir d;
  const std::string tone = d.file("tone.wav");
  std::vector<float> x(std::size_t(16000 * 20));
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.5f * float(std::sin(2.0 * M_PI * 440.0 * double(i) / 16000.0));
  robodance::audio::write_wav(tone, x, 16000, 1);
  auto live_beats = [&](const std::string& args) {
    auto r = run_command(kCli + " live --input " + q(tone) + " --speed 0 --format json" + args);
    EXPECT_EQ(r.status, 0) << args << ": " << r.err;
    int n = 0;
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) n += nlohmann::json::parse(line).contains("beat");
    return n;
  };
  EXPECT_EQ(live_beats(""), 0);
  EXPECT_GT(live_beats(" --method paper"), 10);
}

TEST_F(Cli, LiveDanceWritesASessionLog) {
  TempDir d;
  const std::string log = d.file("session.jsonl");
  auto r = run_command("(" + kCli + " live --input - --dance --log " + q(log) + " < " + q(wav_) + ")");
  ASSERT_EQ(r.status, 0) << r.err;
  int moves = 0;
  std::istringstream lines(slurp(log));
  for (std::string line; std::getline(lines, line);)
    if (nlohmann::json::parse(line).contains("move")) ++moves;
  EXPECT_GE(moves, 2) << slurp(log).substr(0, 2000);
}

}  // namespace

namespace {

// RFC 4180 records: fields split at commas outside quotes, "" inside quotes
// a quote, a line break inside quotes part of the field.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1, std::vector<std::string>(1));
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted && c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
      rows.back().back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (!quoted && c == ',') {
      rows.back().emplace_back();
    } else if (!quoted && c == '\n') {
      rows.emplace_back(1);
    } else {
      rows.back().back() += c;
    }
  }
  if (rows.back() == std::vector<std::string>(1)) rows.pop_back();  // after the last line break
  return rows;
}

// Bad usage: status 2 and one line, "robodance: " and the message naming
// the option.
void expect_usage_error(const std::string& args, const std::string& message) {
  const auto r = run_command(kCli + args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("robodance: ", 0), 0u) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
}

// A file name with a comma, a double quote or a line break is one quoted
// field: every row has the header's 3 fields, and the name reads back whole.
TEST_F(Cli, CsvQuotesFileNamesAsRfc4180) {
  TempDir d;
  const std::vector<std::string> names = {d.file("a,b.wav"), d.file("say \"hi\".wav"), d.file("two\nlines.wav"),
                                          d.file("cr\r.wav")};
  std::string args;
  for (const std::string& n : names) {
    std::filesystem::copy_file(wav_, n);
    args.append(" ").append(q(n));
  }
  const auto r = run_command(kCli + " beats" + args + " --method paper --format csv");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"" + d.file("say \"\"hi\"\".wav") + "\",1,"), std::string::npos) << r.out;
  const auto rows = parse_csv(r.out);
  ASSERT_GT(rows.size(), 40u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"file", "beat", "time_s"}));
  std::map<std::string, int> per_file;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 3u) << "row " << i << ": " << r.out.substr(0, 600);
    ++per_file[rows[i][0]];
  }
  ASSERT_EQ(per_file.size(), names.size());
  for (const std::string& n : names) EXPECT_EQ(per_file[n], per_file[names[0]]) << n;
}

// The program's own checks of option values and combinations exit 2, as
// CLI11's do, in one line naming the option (not a config's field); a file
// that cannot be read stays a failure (1).
TEST_F(Cli, OptionValueErrorsAreUsageErrorsNamingTheOption) {
  TempDir d;
  const std::string table = d.file("q.json"), out = q(d.file("out.json"));
  ASSERT_EQ(run_command(kCli + " learn " + q(wav_) + " --moves 30 -o " + q(table)).status, 0);
  const std::string toy = std::string(ROBODANCE_SOURCE_DIR) + "/tests/fixtures/toy_robot/urdf/toy.urdf";
  const std::string learn = " learn " + q(wav_) + " -o " + out, dance = " dance " + q(wav_) + " -o " + out;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {learn + " --explore-after -1", "robodance: --explore-after: Value -1 not in range [0 - 1000000]"},
      {dance + " --q " + q(table) + " --poster " + q(d.file("p.png")) + " --size 10x10",
       "robodance: --size: expected WxH with even sizes from 16x16 to 7680x4320, got '10x10'"},
      {" live --input - --raw s16le", "robodance: --raw: needs --rate N and --channels N"},
      {" live --input " + q(wav_) + " --raw s16le --rate 44100 --channels 1",
       "robodance: --raw: only applies to standard input (--input -)"},
      {" live --input " + q(wav_) + " --rate 44100", "robodance: --rate/--channels: only describe raw PCM"},
      {learn + " --backend nope", "robodance: --backend: unknown robot backend 'nope' (this build has: kinematic"},
      {learn + " --urdf " + q(toy), "robodance: --urdf: a robot from a URDF needs its dance poses: --poses FILE"},
      {" poses --urdf " + q(toy), "robodance: --urdf: a robot from a URDF needs a pose file"},
      {dance + " --play", "robodance: --play: needs"},
  };
  for (const auto& [args, message] : cases) expect_usage_error(args, message);
  EXPECT_EQ(run_command(kCli + learn + " --explore-after -1").err.find("advanced_after"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(d.file("out.json")));
  EXPECT_FALSE(std::filesystem::exists(d.file("p.png")));
  // Files are not usage: an unreadable song is a failure.
  const auto r = run_command(kCli + " learn " + q(d.file("missing.wav")) + " -o " + out);
  EXPECT_EQ(r.status, 1) << r.err;
}

// Options that would be silently ignored, or half read, are refused before
// any work, in one line.
TEST_F(Cli, ConflictingOrMeaninglessOptionsAreRefused) {
  TempDir d;
  const std::string table = d.file("q.json"), out = q(d.file("out.json"));
  ASSERT_EQ(run_command(kCli + " learn " + q(wav_) + " --moves 30 -o " + q(table)).status, 0);
  const std::string dance = " dance " + q(wav_) + " -o " + out, danced = dance + " --q " + q(table);
  const std::string live = " live --input " + q(wav_) + " --speed 0", poster = " --poster " + q(d.file("p.png"));
  const std::string learn = " learn " + q(wav_) + " -o " + out;
  // A given table is danced as it is: nothing learns it, nothing would save it.
  for (const std::string& learning :
       {" --save-q " + q(d.file("sq.json")), std::string(" --moves 10"), std::string(" --seed 3"),
        std::string(" --alpha 0.5"), std::string(" --gamma 0.2"), std::string(" --explore-after 3"),
        std::string(" --learn-on-robot")}) {
    SCOPED_TRACE(learning);
    const std::string option = learning.substr(1, learning.find(' ', 1) - 1);
    const auto r = run_command(kCli + danced + learning);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_TRUE(r.err.find("--q excludes " + option) != std::string::npos ||
                r.err.find(option + " excludes --q") != std::string::npos)
        << r.err;
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {danced + " --poster-time 3", "--poster-time requires --poster"},
      {danced + " --size 320x180", "--size: is for --video or --poster, and neither is given"},
      {danced + poster + " --size 320x180junk", "--size: expected WxH"},
      {danced + poster + " --size 320x180x2", "--size: expected WxH"},
      {danced + " --dance-seed 3 --policy greedy", "--dance-seed: seeds the varied policy"},
      {danced + " --audio-device 1", "--audio-device requires --play"},
      {dance + " --learn-on-robot", "--learn-on-robot: learns on a real robot: needs --backend ros"},
      {learn + " --seed -1", "--seed: Value -1 not in range [0 - 18446744073709551615]"},
      {learn + " --seed 18446744073709551616", "--seed: Value 18446744073709551616 not in range"},
      {learn + " --urdf-base base", "--urdf-base requires --urdf"},
      {" example -o " + q(d.file("e.wav")) + " --seed -1", "--seed: Value -1 not in range [0 - 4294967295]"},
      {live + " --backend kinematic", "--backend requires --dance"},
      {live + " --backend bogus", "--backend"},
      {live + " --poses " + q(d.file("poses.txt")), "--poses requires --dance"},
      {live + " --precompute", "--precompute requires --dance"},
      {" live --input - --speed 0", "--speed: plays a file (--input FILE)"},
      {" poses --gl egl", "--gl requires --sheet"},
  };
  for (const auto& [args, message] : cases) expect_usage_error(args, message);
  for (const char* name : {"out.json", "sq.json", "p.png", "e.wav"})
    EXPECT_FALSE(std::filesystem::exists(d.file(name))) << name;
}

// The help says ".json, or .csv": Q.CSV is CSV, as q.csv is, both ways.
TEST_F(Cli, QTableFormatFollowsTheExtensionInAnyCase) {
  TempDir d;
  const std::string upper = d.file("Q.CSV"), saved = d.file("S.Csv");
  auto r = run_command(kCli + " learn " + q(wav_) + " --moves 30 -o " + q(upper));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(upper).rfind("state,home,", 0), 0u) << slurp(upper).substr(0, 200);
  EXPECT_EQ(count_lines(slurp(upper)), 22);  // header + 21 states
  r = run_command(kCli + " dance " + q(wav_) + " --q " + q(upper) + " -o " + q(d.file("d.json")));
  EXPECT_EQ(r.status, 0) << r.err;
  r = run_command(kCli + " dance " + q(wav_) + " --moves 30 --save-q " + q(saved) + " -o " + q(d.file("d2.json")));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(saved).rfind("state,home,", 0), 0u) << slurp(saved).substr(0, 200);
}

// live prints its beats on standard output: a log there too would
// interleave JSON lines with them. Refused by name (-, /dev/stdout) and as
// the very file standard output is; /dev/null under its own name is fine.
TEST_F(Cli, LiveRefusesALogOnStandardOutput) {
  TempDir d;
  const std::string live = " live --input " + q(wav_) + " --speed 0 --method paper";
  for (const char* log : {"-", "/dev/stdout"}) {
    const auto r = run_command(kCli + live + " --log " + log);
    EXPECT_EQ(r.status, 2) << log << "\n" << r.err;
    EXPECT_EQ(r.err,
              "robodance: --log: standard output has the console's beat lines: give the log a file of its own\n");
    EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 300);
  }
  const std::string file = d.file("out.txt");
  auto r = run_command("(" + kCli + live + " --log " + q(file) + " > " + q(file) + ")");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--log: standard output has the console's beat lines"), std::string::npos) << r.err;
  EXPECT_TRUE(slurp(file).empty());
  r = run_command(kCli + live + " --log /dev/null");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_GT(count_lines(r.out), 5);
}

// An integer option given 1e3 or 2.5 is told it is not an integer (not
// "not in range", which 1e3 is); a leading zero is decimal, not octal.
TEST_F(Cli, IntegerOptionsThatAreNotIntegersSaySo) {
  TempDir d;
  const std::string learn = " learn " + q(wav_) + " -o " + q(d.file("q.json"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {learn + " --moves 1e3", "--moves: Value 1e3 is not an integer"},
      {learn + " --moves 2.5", "--moves: Value 2.5 is not an integer"},
      {learn + " --moves 0x10", "--moves: Value 0x10 is not an integer"},
      {learn + " --explore-after 5e2", "--explore-after: Value 5e2 is not an integer"},
      {learn + " --seed 1e3", "--seed: Value 1e3 is not an integer"},
      {" beats " + q(wav_) + " --jobs 1.5", "--jobs: Value 1.5 is not an integer"},
      {" live --input - --raw s16le --rate 44.1e3 --channels 1", "--rate: Value 44.1e3 is not an integer"},
      {learn + " --moves 0", "--moves: Value 0 not in range [1 - 1000000]"},
  };
  for (const auto& [args, message] : cases) expect_usage_error(args, message);
  EXPECT_FALSE(std::filesystem::exists(d.file("q.json")));
  const auto r = run_command(kCli + learn + " --moves 010");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("learned 10 moves", 0), 0u) << r.out;
}

}  // namespace
