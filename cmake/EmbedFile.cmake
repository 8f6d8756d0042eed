# cmake -DIN=file -DOUT=file.cpp -DNAME=function -P EmbedFile.cmake
# Compiles a shipped beat network into the library, so the command finds its
# model wherever it is installed or run from. Without the file, the function
# returns an empty span.
if(EXISTS "${IN}")
  file(READ "${IN}" hex HEX)
  string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
  set(body "alignas(8) const unsigned char kBytes[] = {${bytes}};\n}  // namespace\nstd::span<const unsigned char> ${NAME}() { return kBytes; }")
else()
  set(body "}  // namespace\nstd::span<const unsigned char> ${NAME}() { return {}; }")
endif()
file(WRITE "${OUT}.new" "// Generated from ${IN} by cmake/EmbedFile.cmake: do not edit.\n#include <span>\nnamespace robodance::beat {\nnamespace {\n${body}\n}  // namespace robodance::beat\n")
file(COPY_FILE "${OUT}.new" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.new")
