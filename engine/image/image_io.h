// Writes a rendered frame: an 8-bit sRGB colour image (PNG or any format
// OpenImageIO writes, chosen by the file extension) and the per-pixel float32
// OpenEXR of docs/spec.md §2 with channels R G B A Z N.X N.Y N.Z.
#pragma once
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace beamcast {

// One frame on the host, row-major, row 0 at the top of the image.
struct Frame {
  int width = 0, height = 0;
  std::vector<float> rgba;    // 4 per pixel: linear colour composited over the
                              // background, and coverage A in [0,1]
  std::vector<float> depth;   // 1 per pixel: Euclidean distance eye→hit, +inf on a miss
  std::vector<float> normal;  // 3 per pixel: unit world normal, 0 on a miss
};

// The encoding is OpenImageIO's, loaded (a shared module beside the
// executable) on the first read or write below; a module that cannot be
// loaded is an Error(ErrorKind::Io) naming the path and the module.
// image_io_loaded: whether the module is in the process (for tests of the
// lazy load).
bool image_io_loaded();

// Linear → sRGB transfer (IEC 61966-2-1), for the 8-bit image.
float linear_to_srgb(float v);

// Writes the colour image (RGB, 8-bit, sRGB-encoded; alpha dropped: the colour
// is already composited). Throws Error(ErrorKind::Io) naming the path. Like
// every write here, whole or absent (util/atomic_file.h): on a failure an
// existing file at `path` is left as it was.
void write_color_image(const Frame& f, const std::string& path);

// Writes the float32 EXR with channels R G B A Z N.X N.Y N.Z (linear).
void write_exr(const Frame& f, const std::string& path);

// The bytes those functions write, for a command that writes several outputs
// together (OutputFiles of util/atomic_file.h). The colour image's format
// follows `path`'s extension; nothing is written to `path` (except by a
// format OpenImageIO cannot encode to memory: a scratch file beside it,
// removed).
std::string encode_color_image(const Frame& f, const std::string& path);

// Reads an EXR written by write_exr back (for tests and tools). Throws
// Error(Io) naming the path for a missing, unreadable or truncated file or a
// missing channel.
Frame read_exr(const std::string& path);

// Text attributes stored in an EXR's header beside the pixels (for example
// the key a cached reference frame was computed for). Names are stored with a
// "beamcast:" prefix, which read_exr strips; other attributes are not returned.
using ExrAttributes = std::map<std::string, std::string>;
void write_exr(const Frame& f, const std::string& path, const ExrAttributes& attributes);
Frame read_exr(const std::string& path, ExrAttributes* attributes);
std::string encode_exr(const Frame& f, const ExrAttributes& attributes = {});
// Reads EXR bytes held in memory (a cache entry's payload); `name` for messages.
Frame decode_exr(std::string_view bytes, const std::string& name, ExrAttributes* attributes = nullptr);

}  // namespace beamcast
