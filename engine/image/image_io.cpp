// Frame output through OpenImageIO: the 8-bit sRGB colour image and the
// float32 EXR of docs/spec.md §2 ("Outputs").
#include "image/image_io.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <system_error>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include "util/atomic_file.h"
#include "util/error.h"

namespace beamcast {
namespace {

// Bounds on what read_exr accepts: beyond any image a scene may ask for
// (scene/scene.h kMaxImageSide), and room for other tools' extra channels.
constexpr int kMaxFrameSide = 65536;
constexpr int kMaxChannels = 64;

constexpr std::array<const char*, 8> kExrChannels = {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"};

[[noreturn]] void io_error(const std::string& path, const std::string& what) {
  throw Error(ErrorKind::Io, path + ": " + what);
}

void check_frame(const Frame& f) {
  const size_t n = static_cast<size_t>(f.width) * static_cast<size_t>(f.height);
  if (f.width <= 0 || f.height <= 0 || f.rgba.size() != 4 * n || f.depth.size() != n || f.normal.size() != 3 * n)
    throw Error(ErrorKind::Internal, "frame buffers do not match its size " + std::to_string(f.width) + "x" +
                                         std::to_string(f.height));
}

// Reads a whole file into memory; false on any failure.
bool slurp(const std::string& path, std::string& bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  bytes.assign(std::istreambuf_iterator<char>(in), {});
  return !in.bad();
}

// The file bytes of an image in the format `path`'s extension names. The
// image is encoded in memory and written by util/atomic_file.h, so that
// every write is checked and a failure replaces nothing; other formats are
// written by OpenImageIO to a scratch file beside the target, read back and
// removed.
std::string encode_pixels(const std::string& path, const OIIO::ImageSpec& spec, const void* pixels) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) io_error(path, OIIO::geterror());
  // Only the two formats beamcast itself writes go through memory: other
  // writers that claim to (TIFF in OpenImageIO 2.4) write broken files there.
  const std::string format = out->format_name();
  if ((format == "png" || format == "openexr") && out->supports("ioproxy")) {
    OIIO::Filesystem::IOVecOutput vec;
    if (!out->set_ioproxy(&vec) || !out->open(path, spec)) io_error(path, out->geterror());
    if (!out->write_image(spec.format, pixels)) {
      const std::string err = out->geterror();
      out->close();
      io_error(path, err);
    }
    if (!out->close()) io_error(path, out->geterror());
    const std::vector<unsigned char>& b = vec.buffer();
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path target(path);
  const std::filesystem::path folder = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) io_error(path, "cannot create the folder " + folder.string() + ": " + ec.message());
  const std::string scratch = (folder / ("." + target.stem().string().substr(0, 100) + ".enc-" +
                                         std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                                         target.extension().string()))
                                  .string();
  struct Remove {
    const std::string& p;
    ~Remove() { std::remove(p.c_str()); }
  } remove_scratch{scratch};
  bool ok = out->open(scratch, spec) && out->write_image(spec.format, pixels);
  std::string err = ok ? std::string() : out->geterror();
  if (!out->close() && ok) {
    ok = false;
    err = out->geterror();
  }
  if (!ok) io_error(path, err);
  std::string bytes;
  if (!slurp(scratch, bytes)) io_error(path, "cannot read back " + scratch);
  return bytes;
}

}  // namespace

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
  OIIO::ImageSpec spec(f.width, f.height, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  return encode_pixels(path, spec, rgb.data());
}

void write_color_image(const Frame& f, const std::string& path) {
  write_file_atomically(path, encode_color_image(f, path));
}

constexpr const char* kAttributePrefix = "beamcast:";

void write_exr(const Frame& f, const std::string& path) { write_exr(f, path, ExrAttributes{}); }

std::string encode_exr(const Frame& f, const ExrAttributes& attributes) {
  check_frame(f);
  const size_t n = static_cast<size_t>(f.width) * static_cast<size_t>(f.height);
  std::vector<float> px(kExrChannels.size() * n);
  for (size_t p = 0; p < n; ++p) {
    float* o = &px[kExrChannels.size() * p];
    for (size_t c = 0; c < 4; ++c) o[c] = f.rgba[4 * p + c];
    o[4] = f.depth[p];
    for (size_t c = 0; c < 3; ++c) o[5 + c] = f.normal[3 * p + c];
  }
  OIIO::ImageSpec spec(f.width, f.height, static_cast<int>(kExrChannels.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames.assign(kExrChannels.begin(), kExrChannels.end());
  spec.alpha_channel = 3;
  spec.z_channel = 4;
  spec.attribute("compression", "zip");  // lossless
  spec.attribute("oiio:ColorSpace", "Linear");
  for (const auto& [name, value] : attributes) spec.attribute(kAttributePrefix + name, value);
  return encode_pixels("frame.exr", spec, px.data());
}

void write_exr(const Frame& f, const std::string& path, const ExrAttributes& attributes) {
  write_file_atomically(path, encode_exr(f, attributes));
}

Frame read_exr(const std::string& path) { return read_exr(path, nullptr); }

namespace {

// Reads an EXR through `in` (opened on a file or on memory); `name` for messages.
Frame read_exr_from(const std::string& name, std::unique_ptr<OIIO::ImageInput> in, ExrAttributes* attributes) {
  const std::string& path = name;
  if (!in) io_error(path, OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (attributes) {
    attributes->clear();
    const std::string prefix = kAttributePrefix;
    for (const OIIO::ParamValue& p : spec.extra_attribs)
      if (p.type() == OIIO::TypeString && p.name().string().rfind(prefix, 0) == 0)
        (*attributes)[p.name().string().substr(prefix.size())] = p.get_string();
  }
  std::array<int, kExrChannels.size()> index{};
  for (size_t c = 0; c < kExrChannels.size(); ++c) {
    index[c] = spec.channelindex(kExrChannels[c]);
    if (index[c] < 0) io_error(path, std::string("no channel named ") + kExrChannels[c]);
  }
  // A damaged header must not ask for more memory than any frame needs.
  if (spec.width < 1 || spec.height < 1 || spec.width > kMaxFrameSide || spec.height > kMaxFrameSide ||
      spec.nchannels > kMaxChannels || spec.depth > 1)
    io_error(path, "a " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " image of " +
                       std::to_string(spec.nchannels) + " channels is not a frame");
  const size_t nch = static_cast<size_t>(spec.nchannels);
  const size_t n = static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height);
  std::vector<float> px(nch * n);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) io_error(path, in->geterror());
  in->close();

  Frame f;
  f.width = spec.width;
  f.height = spec.height;
  f.rgba.resize(4 * n);
  f.depth.resize(n);
  f.normal.resize(3 * n);
  for (size_t p = 0; p < n; ++p) {
    const float* s = &px[nch * p];
    for (size_t c = 0; c < 4; ++c) f.rgba[4 * p + c] = s[index[c]];
    f.depth[p] = s[index[4]];
    for (size_t c = 0; c < 3; ++c) f.normal[3 * p + c] = s[index[5 + c]];
  }
  return f;
}

}  // namespace

Frame read_exr(const std::string& path, ExrAttributes* attributes) {
  return read_exr_from(path, OIIO::ImageInput::open(path), attributes);
}

Frame decode_exr(std::string_view bytes, const std::string& name, ExrAttributes* attributes) {
  OIIO::Filesystem::IOMemReader mem(bytes.data(), bytes.size());
  // The name's extension picks the reader; the bytes come from `mem`.
  return read_exr_from(name, OIIO::ImageInput::open("frame.exr", nullptr, &mem), attributes);
}

}  // namespace beamcast
