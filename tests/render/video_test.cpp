// Tests for src/render/: a short dance video (checked with ffprobe and by
// decoding its frames), a poster and a pose sheet, and the errors.
#include "robodance/render/video.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "robodance/audio/decoder.hpp"
#include "robodance/dance/export.hpp"
#include "robodance/error.hpp"
#include "robodance/render/overlay.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "support/test_support.hpp"

namespace robodance::dance {
namespace {

namespace fs = std::filesystem;

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

bool have(const char* program) { return !run(std::string("command -v ") + program + " 2>/dev/null").empty(); }

/// ffprobe's view: "video.width", "audio.codec_name", "format.duration", ...
std::map<std::string, std::string> probe(const std::string& file) {
  const auto j = nlohmann::json::parse(run("ffprobe -v error -show_entries stream=codec_type,codec_name,width,height,"
                                           "r_frame_rate,nb_frames:format=duration -of json '" + file + "'"));
  std::map<std::string, std::string> out;
  auto put = [&out](const std::string& prefix, const nlohmann::json& o) {
    for (const auto& [k, v] : o.items()) out[prefix + "." + k] = v.is_string() ? v.get<std::string>() : v.dump();
  };
  for (const auto& s : j.at("streams")) put(s.at("codec_type").get<std::string>(), s);
  put("format", j.at("format"));
  return out;
}

/// All frames of a video or picture as RGB bytes (width * height * 3 each).
std::vector<std::vector<unsigned char>> frames_of(const std::string& file, int w, int h) {
  const std::string raw = run("ffmpeg -v error -i '" + file + "' -f rawvideo -pix_fmt rgb24 -");
  const std::size_t size = std::size_t(w) * std::size_t(h) * 3;
  std::vector<std::vector<unsigned char>> frames;
  for (std::size_t at = 0; at + size <= raw.size(); at += size)
    frames.emplace_back(raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(at + size));
  return frames;
}

double stddev(const std::vector<unsigned char>& px) {
  double s = 0, s2 = 0;
  for (unsigned char c : px) {
    s += c;
    s2 += double(c) * c;
  }
  const double n = double(px.size());
  return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
}

double mean_abs_diff(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += std::abs(int(a[i]) - int(b[i]));
  return d / double(a.size());
}

class VideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have("ffmpeg") || !have("ffprobe")) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
    // 2.5 s: a move home -> arms_up over 4 beats at 120 BPM (2 s), then holding.
    sim.go_to(poses.poses[0].q);
    sim.set_recording(60.0);
    const int up = poses.index_of("arms_up");
    const robot::MoveResult r =
        sim.execute(robot::make_move_command(model, sim.observe(), poses.poses[std::size_t(up)].q, 0.25, 2.0));
    clip.motion = r.trace;
    const robot::MoveResult hold =
        sim.execute(robot::make_move_command(model, sim.observe(), poses.poses[std::size_t(up)].q, 2.25, 0.25));
    clip.motion.insert(clip.motion.end(), hold.trace.begin(), hold.trace.end());
    for (int k = 0; k < 5; ++k) clip.beats_s.push_back(0.25 + 0.5 * k);
    clip.poses = {{0.0, "home"}, {0.25, "arms_up"}};
    clip.bpm = 120.0;
    clip.duration_s = 2.5;
    audio_path = dir.file("music.wav");
    const std::vector<float> music = test::click_track(120.0, 4.0, 44100, 0.25);
    audio::write_wav(audio_path, music, 44100, 1);
    cfg.width = 320;
    cfg.height = 180;
  }

  robot::Model model = robot::baxter();
  robot::PoseSet poses = robot::baxter_poses();
  robot::MujocoBackend sim{model};
  MotionClip clip;
  VideoConfig cfg;
  test::TempDir dir;
  std::string audio_path;
};

TEST(Resimulate, APoseNotInTheSetNamesTheFileAndTheMove) {
  robot::MujocoBackend sim{robot::baxter()};
  const Choreography c = parse_choreography(R"({"bpm": 120, "beats_per_move": 4, "moves": [
      {"start": 0.5, "end": 2.5, "from": "home", "to": "arms_up", "reward": 2},
      {"start": 2.5, "end": 4.5, "from": "arms_up", "to": "nosuchpose", "reward": 2}]})",
                                            "dance.json");
  EXPECT_EQ(test::error_of([&] { resimulate_clip(sim, c, robot::baxter_poses()); }),
            "dance.json: move 1: pose 'nosuchpose' is not one of the 21 poses the video is danced with");
}

TEST(Resimulate, StopsWithTheTrack) {
  // A move starting after the track's end is never shown: not simulated.
  robot::MujocoBackend sim{robot::baxter()};
  const Choreography c = parse_choreography(R"({"bpm": 120, "beats_per_move": 4, "duration": 1.0, "moves": [
      {"start": 0.5, "end": 1.5, "from": "home", "to": "arms_up", "reward": 2},
      {"start": 1.5, "end": 5.0, "from": "arms_up", "to": "home", "reward": 2}]})",
                                            "dance.json");
  const MotionClip clip = resimulate_clip(sim, c, robot::baxter_poses());
  ASSERT_FALSE(clip.motion.empty());
  EXPECT_LE(clip.motion.back().t_s, 1.5 + 1e-6);
}

TEST(RenderVideo, RefusesAClipItCannotDrawBeforeDrawingAFrame) {
  test::TempDir dir;
  robot::MujocoBackend sim{robot::baxter()};
  MotionClip clip;
  clip.source = "session.jsonl";
  clip.motion = {{0.0, robot::baxter_poses().poses[0].q}};
  clip.duration_s = 2.0 * kMaxDanceLength_s;  // frame by frame, for ever
  EXPECT_EQ(test::error_of([&] { render_video(sim, clip, "", dir.file("x.mp4")); })
                .rfind("session.jsonl: the dance lasts ", 0),
            0u);
  clip.duration_s = 1.0;
  clip.motion[0].q = robot::JointVector::Zero(3);  // a robot of 3 joints drawn as Baxter
  EXPECT_EQ(test::error_of([&] { render_video(sim, clip, "", dir.file("x.mp4")); }),
            "session.jsonl: the motion at 0.000 s (the baxter model): expected 14 joint angles, got 3");
  EXPECT_EQ(test::error_of([&] { render_poster(sim, clip, 0.0, dir.file("x.png")); }),
            "session.jsonl: the motion at 0.000 s (the baxter model): expected 14 joint angles, got 3");
  EXPECT_FALSE(fs::exists(dir.file("x.mp4")));
}

TEST_F(VideoTest, ShortVideoHasTheDurationRateSizeAndAudio) {
  const std::string out = dir.file("dance.mp4");
  std::vector<double> progress;
  render_video(sim, clip, audio_path, out, cfg, [&](double f) { progress.push_back(f); });
  ASSERT_TRUE(fs::exists(out));
  const auto p = probe(out);
  EXPECT_EQ(p.at("video.codec_name"), "h264");
  EXPECT_EQ(p.at("video.width"), "320");
  EXPECT_EQ(p.at("video.height"), "180");
  EXPECT_EQ(p.at("video.r_frame_rate"), "30/1");
  EXPECT_EQ(p.at("video.nb_frames"), "75");  // 2.5 s at 30 fps
  EXPECT_EQ(p.at("audio.codec_name"), "aac");
  EXPECT_NEAR(std::stod(p.at("format.duration")), 2.5, 0.1);  // -shortest: cut to the video
  ASSERT_EQ(progress.size(), 75u);
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);

  const auto frames = frames_of(out, 320, 180);
  ASSERT_EQ(frames.size(), 75u);
  EXPECT_GT(stddev(frames[40]), 20.0);                       // a picture, not a blank frame
  EXPECT_GT(mean_abs_diff(frames[3], frames[60]), 1.0);      // the arms moved between 0.1 s and 2 s
  EXPECT_LT(mean_abs_diff(frames[70], frames[72]), mean_abs_diff(frames[3], frames[60]));  // still at the end
  // No temp file is left beside the video.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.path().filename().string()[0] == '.' ? 100 : 1;
  EXPECT_EQ(files, 2);  // music.wav, dance.mp4
}

TEST_F(VideoTest, PosterAndPoseSheetAreNotBlank) {
  const std::string poster = dir.file("poster.png");
  render_poster(sim, clip, 1.5, poster, cfg);
  const auto frames = frames_of(poster, 320, 180);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_GT(stddev(frames[0]), 20.0);
  const std::string sheet = dir.file("sheet.png");
  robot::PoseSet three;
  three.poses = {poses.poses[0], poses.poses[2], poses.poses[7]};
  render_pose_sheet(sim, three, sheet, {.tile_width = 128, .tile_height = 96, .columns = 3, .title = ""});
  const auto p = probe(sheet);
  EXPECT_EQ(p.at("video.width"), "384");
  const auto s = frames_of(sheet, 384, std::stoi(p.at("video.height")));
  ASSERT_EQ(s.size(), 1u);
  EXPECT_GT(stddev(s[0]), 20.0);
}

// The frame's rows [top, bottom) (top first), as RGB bytes.
std::vector<unsigned char> rows(const std::vector<unsigned char>& frame, int w, int top, int bottom) {
  return {frame.begin() + std::ptrdiff_t(top) * w * 3, frame.begin() + std::ptrdiff_t(bottom) * w * 3};
}

double mean(const std::vector<unsigned char>& px) {
  double s = 0;
  for (unsigned char c : px) s += c;
  return px.empty() ? 0.0 : s / double(px.size());
}

/// The column of the band (rows of frame) with the most white pixels: the playhead.
int whitest_column(const std::vector<unsigned char>& band, int w) {
  const int h = int(band.size() / (std::size_t(w) * 3));
  int best = -1, best_n = -1;
  for (int x = 0; x < w; ++x) {
    int n = 0;
    for (int y = 0; y < h; ++y) {
      const unsigned char* p = &band[(std::size_t(y) * w + x) * 3];
      n += std::min({p[0], p[1], p[2]}) > 200;
    }
    if (n > best_n) best = x, best_n = n;
  }
  return best;
}

TEST_F(VideoTest, PosterShowsTheStripWithAMovingPlayhead) {
  clip.envelope_hz = 50.0;
  for (int k = 0; k < 125; ++k) clip.envelope.push_back(float(0.3 + 0.7 * std::abs(std::sin(0.2 * k))));
  const int w = cfg.width, h = cfg.height;
  const int strip_h = render::overlay_layout(w, h).strip_h;
  auto poster = [&](Seconds t, const VideoConfig& c, const std::string& name) {
    render_poster(sim, clip, t, dir.file(name), c);
    const auto f = frames_of(dir.file(name), w, h);
    EXPECT_EQ(f.size(), 1u);
    return f.empty() ? std::vector<unsigned char>(std::size_t(w) * h * 3) : f[0];
  };
  VideoConfig plain = cfg;
  plain.strip = false;
  const auto without = poster(0.5, plain, "plain.png");
  const auto early = poster(0.5, cfg, "early.png"), late = poster(2.0, cfg, "late.png");
  const auto band = rows(early, w, h - strip_h, h);
  // The strip is drawn: the bottom band is not the scene, and not one flat colour.
  EXPECT_GT(mean_abs_diff(band, rows(without, w, h - strip_h, h)), 10.0);
  EXPECT_GT(stddev(band), 10.0);
  // The scene above it is the same with or without the strip (the captions
  // and beat boxes aside: compare the middle rows).
  EXPECT_LT(mean_abs_diff(rows(early, w, h / 3, h / 2), rows(without, w, h / 3, h / 2)), 1.0);
  // The clip (2.5 s) is shorter than the window: shown whole, the playhead
  // at t / 2.5 of the width.
  const int x_early = whitest_column(band, w), x_late = whitest_column(rows(late, w, h - strip_h, h), w);
  EXPECT_NEAR(x_early, 0.2 * w, 6.0);
  EXPECT_NEAR(x_late, 0.8 * w, 6.0);
  EXPECT_GT(x_late, x_early + w / 4);
}

TEST_F(VideoTest, FlashIsBrighterOnABeatThanHalfABeatLater) {
  const int w = cfg.width, h = cfg.height;
  const render::OverlayLayout l = render::overlay_layout(w, h);
  auto flash_band = [&](Seconds t, const std::string& name) {
    render_poster(sim, clip, t, dir.file(name), cfg);
    const auto f = frames_of(dir.file(name), w, h);
    EXPECT_EQ(f.size(), 1u);
    return f.empty() ? 0.0 : mean(rows(f[0], w, h - l.strip_h - l.flash_h, h - l.strip_h));
  };
  // Beats at 0.25 + 0.5 k: 1.25 s is one (beat 3 of bar 1), 1.5 s half a beat later.
  const double on = flash_band(1.25, "on.png"), off = flash_band(1.5, "off.png");
  EXPECT_GT(on, off + 20.0) << on << " vs " << off;
  EXPECT_GT(flash_band(1.27, "near.png"), off + 10.0);
}

TEST_F(VideoTest, FailuresLeaveNoFileBehind) {
  const std::string out = dir.file("dance.mp4");
  VideoConfig no_ffmpeg = cfg;
  no_ffmpeg.ffmpeg = "robodance-no-such-ffmpeg";
  try {
    render_video(sim, clip, audio_path, out, no_ffmpeg);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
  const std::string not_audio = dir.file("notes.txt");
  { std::ofstream(not_audio) << "not music"; }
  EXPECT_THROW(render_video(sim, clip, not_audio, out, cfg), Error);  // ffmpeg cannot read it
  EXPECT_THROW(render_video(sim, clip, audio_path, dir.file("no/such/dir/dance.mp4"), cfg), Error);
  EXPECT_THROW(render_video(sim, clip, dir.file("missing.wav"), out, cfg), Error);
  VideoConfig odd = cfg;
  odd.width = 321;
  EXPECT_THROW(render_video(sim, clip, audio_path, out, odd), Error);
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_TRUE(e.path().filename() == "music.wav" || e.path().filename() == "notes.txt") << e.path();
}

}  // namespace
}  // namespace robodance::dance
