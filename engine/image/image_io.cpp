// Frame output through OpenImageIO: the 8-bit sRGB colour image and the
// float32 EXR of docs/spec.md §2 ("Outputs").
#include "image/image_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <system_error>

#include <OpenImageIO/imageio.h>

#include "util/error.h"

namespace beamcast {
namespace {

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

void make_parent_dir(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) io_error(path, "cannot create directory " + parent.string() + ": " + ec.message());
}

void write_pixels(const std::string& path, const OIIO::ImageSpec& spec, const void* pixels) {
  make_parent_dir(path);
  auto out = OIIO::ImageOutput::create(path);
  if (!out) io_error(path, OIIO::geterror());
  if (!out->open(path, spec)) io_error(path, out->geterror());
  if (!out->write_image(spec.format, pixels)) {
    const std::string err = out->geterror();
    out->close();
    io_error(path, err);
  }
  if (!out->close()) io_error(path, out->geterror());
}

}  // namespace

float linear_to_srgb(float v) {
  if (v <= 0.0031308f) return 12.92f * v;
  return 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

void write_color_image(const Frame& f, const std::string& path) {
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
  write_pixels(path, spec, rgb.data());
}

constexpr const char* kAttributePrefix = "beamcast:";

void write_exr(const Frame& f, const std::string& path) { write_exr(f, path, ExrAttributes{}); }

void write_exr(const Frame& f, const std::string& path, const ExrAttributes& attributes) {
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
  write_pixels(path, spec, px.data());
}

Frame read_exr(const std::string& path) { return read_exr(path, nullptr); }

Frame read_exr(const std::string& path, ExrAttributes* attributes) {
  auto in = OIIO::ImageInput::open(path);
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

}  // namespace beamcast
