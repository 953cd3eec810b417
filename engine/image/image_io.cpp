// Frame output: the 8-bit sRGB colour image and the float32 EXR of
// docs/spec.md §2 ("Outputs"). The encoding is OpenImageIO's, in the module
// beamcast_image_oiio (image_codec.h), loaded here on the first image read
// or write so that commands that write no image never map OpenImageIO's
// libraries.
#include "image/image_io.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <mutex>

#include "image/image_codec.h"
#include "util/atomic_file.h"
#include "util/error.h"

#ifndef BC_IMAGE_MODULE_DIR
#define BC_IMAGE_MODULE_DIR ""
#endif

namespace beamcast {
namespace {

constexpr const char* kModuleFile = "beamcast_image_oiio.so";

void check_frame(const Frame& f) {
  const size_t n = static_cast<size_t>(f.width) * static_cast<size_t>(f.height);
  if (f.width <= 0 || f.height <= 0 || f.rgba.size() != 4 * n || f.depth.size() != n || f.normal.size() != 3 * n)
    throw Error(ErrorKind::Internal, "frame buffers do not match its size " + std::to_string(f.width) + "x" +
                                         std::to_string(f.height));
}

// Where the module may be: beside the running executable (an installed or
// copied build), then the build folder it was built in.
std::vector<std::string> module_candidates() {
  std::vector<std::string> out;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path() / kModuleFile).string());
  const std::string built = (std::filesystem::path(BC_IMAGE_MODULE_DIR) / kModuleFile).string();
  if (*BC_IMAGE_MODULE_DIR && std::find(out.begin(), out.end(), built) == out.end()) out.push_back(built);
  return out;
}

struct Loaded {
  const image_codec::Table* table = nullptr;
  std::string error;  // why there is no table
};

Loaded load_module() {
  Loaded l;
  std::string tried;
  for (const std::string& path : module_candidates()) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      tried += "\n  " + path + ": not found";
      continue;
    }
    // Never unloaded: OpenImageIO keeps process-wide state until exit.
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* why = dlerror();
      tried += "\n  " + path + ": " + (why ? why : "cannot be loaded");
      continue;
    }
    using Entry = const image_codec::Table* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(h, "beamcast_image_codec"));
    const image_codec::Table* t = entry ? entry() : nullptr;
    if (!t || t->abi != image_codec::kAbi) {
      tried += "\n  " + path + ": not a beamcast_image_oiio module of this build";
      continue;
    }
    l.table = t;
    return l;
  }
  l.error = std::string("image I/O needs the module ") + kModuleFile + " (OpenImageIO), which could not be loaded:" + tried;
  return l;
}

// The module's table, loaded once; Error(Io) naming `path` when it cannot be.
const image_codec::Table& codec(const std::string& path) {
  static std::once_flag once;
  static Loaded loaded;
  std::call_once(once, [] { loaded = load_module(); });
  if (!loaded.table) throw Error(ErrorKind::Io, path + ": " + loaded.error);
  return *loaded.table;
}

}  // namespace

bool image_io_loaded() {
  // RTLD_NOLOAD: a handle only if the module is already in the process.
  for (const std::string& path : module_candidates())
    if (void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD)) {
      dlclose(h);  // drops only the reference RTLD_NOLOAD added
      return true;
    }
  return false;
}

float linear_to_srgb(float v) {
  if (v <= 0.0031308f) return 12.92f * v;
  return 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

std::string encode_color_image(const Frame& f, const std::string& path) {
  check_frame(f);
  const size_t n = static_cast<size_t>(f.width) * static_cast<size_t>(f.height);
  std::vector<uint8_t> rgb(3 * n);
  for (size_t p = 0; p < n; ++p) {
    for (size_t c = 0; c < 3; ++c) {
      const float s = linear_to_srgb(f.rgba[4 * p + c]);
      // NaN fails both comparisons of the clamp and becomes 0.
      const float clamped = s > 0.0f ? std::min(s, 1.0f) : 0.0f;
      rgb[3 * p + c] = static_cast<uint8_t>(std::lround(clamped * 255.0f));
    }
  }
  std::string bytes, error;
  if (!codec(path).encode_rgb8(path, f.width, f.height, rgb.data(), bytes, error)) throw Error(ErrorKind::Io, error);
  return bytes;
}

void write_color_image(const Frame& f, const std::string& path) {
  write_file_atomically(path, encode_color_image(f, path));
}

void write_exr(const Frame& f, const std::string& path) { write_exr(f, path, ExrAttributes{}); }

std::string encode_exr(const Frame& f, const ExrAttributes& attributes) {
  check_frame(f);
  std::string bytes, error;
  if (!codec("frame.exr").encode_exr(f, attributes, bytes, error)) throw Error(ErrorKind::Io, error);
  return bytes;
}

void write_exr(const Frame& f, const std::string& path, const ExrAttributes& attributes) {
  write_file_atomically(path, encode_exr(f, attributes));
}

Frame read_exr(const std::string& path) { return read_exr(path, nullptr); }

Frame read_exr(const std::string& path, ExrAttributes* attributes) {
  Frame f;
  std::string error;
  if (!codec(path).read_exr(path, nullptr, f, attributes, error)) throw Error(ErrorKind::Io, error);
  return f;
}

Frame decode_exr(std::string_view bytes, const std::string& name, ExrAttributes* attributes) {
  Frame f;
  std::string error;
  if (!codec(name).read_exr(name, &bytes, f, attributes, error)) throw Error(ErrorKind::Io, error);
  return f;
}

}  // namespace beamcast
