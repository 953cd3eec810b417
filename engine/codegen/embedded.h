// The shader sources under shaders/, embedded into the binary at build time
// (cmake/embed_shaders.cmake), so beamcast runs from any directory.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace beamcast::embedded {

struct File {
  const char* path;  // relative to shaders/, e.g. "lib/interval.glsl"
  const char* text;
};
const std::vector<File>& files();

// The text of shaders/<path>; throws Error(Internal) if it is not embedded.
std::string_view source(std::string_view path);

}  // namespace beamcast::embedded
