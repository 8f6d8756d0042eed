// robodance: music in, beats and a robot dance out.
// Exit status: 0 success, 1 a file or the job failed, 2 bad usage.
#include <CLI/CLI.hpp>

#include <iostream>
#include <string_view>

#include "backends.hpp"
#include "common.hpp"
#include "video.hpp"
#include "robodance/util/warning.hpp"
#include "robodance/version.hpp"

int main(int argc, char** argv) {
  // The library's warnings: one line on stderr, as the command prints its errors.
  robodance::util::set_warning_sink([](std::string_view message) { std::cerr << "robodance: " << message << "\n"; });
  CLI::App app{"robodance: a robot that learns to dance to any music.\n"
               "Beat extraction (STFT, onset function, Davies' tempo tracker) and Q-learning on a simulated Baxter."};
  app.set_version_flag("--version", std::string("robodance ") + robodance::kVersion);
  app.require_subcommand(1);
  app.fallthrough(false);
  // One line, as the command's own errors: CLI11 would add a second.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "robodance: " + std::string(e.what()) + " (see --help)\n";
  });
  robodance::cli::register_beat_commands(app);
  robodance::cli::register_example_command(app);
  robodance::cli::register_pose_command(app);
  robodance::cli::register_robot_commands(app);
  robodance::cli::register_sim_robot_command(app);
  robodance::cli::register_render_command(app);
  robodance::cli::register_live_command(app);
  robodance::cli::take_ros_arguments(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const robodance::cli::ExitStatus& e) {
    return e.status;
  } catch (const robodance::cli::UsageError& e) {
    robodance::cli::print_error(e.what());
    return 2;
  } catch (const std::exception& e) {
    // Subcommand callbacks throw robodance::Error with a one-line message.
    robodance::cli::print_error(e.what());
    return 1;
  }
  return 0;
}
