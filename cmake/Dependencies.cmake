# Every third-party dependency, all Debian 12 packages (scripts/setup.sh installs them).
find_package(PkgConfig REQUIRED)
include(MuJoCo)  # optional physics backend and video: ROBODANCE_HAVE_MUJOCO, ROBODANCE_HAVE_VIDEO
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
# FFmpeg decodes what libsndfile cannot read: M4A/AAC, ALAC, WebM, WMA, AC-3, a video's audio
pkg_check_modules(AVFORMAT REQUIRED IMPORTED_TARGET libavformat libavcodec libswresample libavutil)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)  # live input
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(urdfdom REQUIRED)  # URDF models of other robots, and the reference check
if(ROBODANCE_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(ROBODANCE_BUILD_BENCH)
  find_package(benchmark QUIET)
endif()
