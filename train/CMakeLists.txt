# The learned beat model's training tools. The feature extractor is C++ (the
# library's own spectrogram); the training itself is train_beat_model.py with
# Debian's python3-torch, kept out of the build.
add_executable(robodance_features features.cpp)
target_link_libraries(robodance_features PRIVATE robodance_beat robodance_warnings)
set_target_properties(robodance_features PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
