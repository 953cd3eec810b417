// The OpenImageIO side of the frame output (docs/spec.md §2 "Outputs"),
// built as the shared module beamcast_image_oiio (image_codec.h): encodes the
// 8-bit sRGB colour image and the float32 EXR in memory, and reads EXRs back.
// Nothing here throws across the module's boundary: each entry point turns
// a failure into its message.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <system_error>

#include "image/image_codec.h"

namespace beamcast {
namespace {

// Bounds on what read_exr accepts: beyond any image a scene may ask for
// (scene/scene.h kMaxImageSide), and room for other tools' extra channels.
constexpr int kMaxFrameSide = 65536;
constexpr int kMaxChannels = 64;

constexpr std::array<const char*, 8> kExrChannels = {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"};
constexpr const char* kAttributePrefix = "beamcast:";

// A failure inside the module, caught at its entry points.
struct Failure {
  std::string message;
};

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw Failure{path + ": " + what}; }

// Reads a whole file into memory; false on any failure.
bool slurp(const std::string& path, std::string& bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  bytes.assign(std::istreambuf_iterator<char>(in), {});
  return !in.bad();
}

// The file bytes of an image in the format `path`'s extension names. The
// image is encoded in memory, so that the engine writes it with every write
// checked (util/atomic_file.h); other formats are written by OpenImageIO to
// a scratch file beside the target, read back and removed.
std::string encode_pixels(const std::string& path, const OIIO::ImageSpec& spec, const void* pixels) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) fail(path, OIIO::geterror());
  // Only the two formats beamcast itself writes go through memory: other
  // writers that claim to (TIFF in OpenImageIO 2.4) write broken files there.
  const std::string format = out->format_name();
  if ((format == "png" || format == "openexr") && out->supports("ioproxy")) {
    OIIO::Filesystem::IOVecOutput vec;
    if (!out->set_ioproxy(&vec) || !out->open(path, spec)) fail(path, out->geterror());
    if (!out->write_image(spec.format, pixels)) {
      const std::string err = out->geterror();
      out->close();
      fail(path, err);
    }
    if (!out->close()) fail(path, out->geterror());
    const std::vector<unsigned char>& b = vec.buffer();
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path target(path);
  const std::filesystem::path folder = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) fail(path, "cannot create the folder " + folder.string() + ": " + ec.message());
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
  if (!ok) fail(path, err);
  std::string bytes;
  if (!slurp(scratch, bytes)) fail(path, "cannot read back " + scratch);
  return bytes;
}

std::string encode_exr_bytes(const Frame& f, const ExrAttributes& attributes) {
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

// Reads an EXR through `in` (opened on a file or on memory); `path` for messages.
Frame read_exr_from(const std::string& path, std::unique_ptr<OIIO::ImageInput> in, ExrAttributes* attributes) {
  if (!in) fail(path, OIIO::geterror());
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
    if (index[c] < 0) fail(path, std::string("no channel named ") + kExrChannels[c]);
  }
  // A damaged header must not ask for more memory than any frame needs.
  if (spec.width < 1 || spec.height < 1 || spec.width > kMaxFrameSide || spec.height > kMaxFrameSide ||
      spec.nchannels > kMaxChannels || spec.depth > 1)
    fail(path, "a " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " image of " +
                   std::to_string(spec.nchannels) + " channels is not a frame");
  const size_t nch = static_cast<size_t>(spec.nchannels);
  const size_t n = static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height);
  std::vector<float> px(nch * n);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) fail(path, in->geterror());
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

// Runs `body`, turning any failure into `error`.
template <class F>
bool guarded(const std::string& path, std::string& error, F&& body) {
  try {
    body();
    return true;
  } catch (const Failure& e) {
    error = e.message;
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
  }
  return false;
}

bool encode_rgb8(const std::string& path, int width, int height, const uint8_t* rgb, std::string& bytes,
                 std::string& error) {
  return guarded(path, error, [&] {
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    bytes = encode_pixels(path, spec, rgb);
  });
}

bool encode_exr(const Frame& f, const ExrAttributes& attributes, std::string& bytes, std::string& error) {
  return guarded("frame.exr", error, [&] { bytes = encode_exr_bytes(f, attributes); });
}

bool read_exr(const std::string& name, const std::string_view* bytes, Frame& f, ExrAttributes* attributes,
              std::string& error) {
  return guarded(name, error, [&] {
    if (!bytes) {
      f = read_exr_from(name, OIIO::ImageInput::open(name), attributes);
      return;
    }
    OIIO::Filesystem::IOMemReader mem(bytes->data(), bytes->size());
    // The name's extension picks the reader; the bytes come from `mem`.
    f = read_exr_from(name, OIIO::ImageInput::open("frame.exr", nullptr, &mem), attributes);
  });
}

constexpr image_codec::Table kTable{image_codec::kAbi, &encode_rgb8, &encode_exr, &read_exr};

}  // namespace
}  // namespace beamcast

extern "C" __attribute__((visibility("default"))) const beamcast::image_codec::Table* beamcast_image_codec() {
  return &beamcast::kTable;
}
