// Frame output (docs/spec.md §2 "Outputs"): the EXR keeps all eight channels
// bit-exactly, the colour image holds 8-bit sRGB, and failures are Io errors.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "image/image_io.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "io_error.h"

namespace {

using namespace beamcast;
namespace fs = std::filesystem;

constexpr float kInf = std::numeric_limits<float>::infinity();

fs::path out_dir() {
  auto d = fs::path(BC_BINARY_DIR) / "test-out" / "image_io";
  fs::create_directories(d);
  return d;
}

// A w x h frame whose every value differs; pixel 0 is a miss (Z = +inf).
Frame test_frame(int w, int h) {
  Frame f;
  f.width = w;
  f.height = h;
  const size_t n = static_cast<size_t>(w) * h;
  for (size_t p = 0; p < n; ++p) {
    const float t = static_cast<float>(p) + 0.1f;
    f.rgba.insert(f.rgba.end(), {t / 97.0f, 1.0f / (t + 3.0f), -t * 1e-3f, std::fmod(t, 1.0f)});
    f.depth.push_back(p == 0 ? kInf : t * 3.14159f);
    f.normal.insert(f.normal.end(), {std::sin(t), std::cos(t), p % 2 ? -0.0f : 1e-40f});
  }
  return f;
}

void expect_bits_equal(const std::vector<float>& a, const std::vector<float>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::bit_cast<uint32_t>(a[i]), std::bit_cast<uint32_t>(b[i])) << what << "[" << i << "]";
}

int expected_byte(float linear) {
  const float s = linear_to_srgb(linear);
  const float c = std::isnan(s) ? 0.0f : std::fmin(std::fmax(s, 0.0f), 1.0f);
  return static_cast<int>(std::lround(c * 255.0f));
}

TEST(ImageIo, LinearToSrgbMatchesTheStandard) {
  EXPECT_EQ(linear_to_srgb(0.0f), 0.0f);
  EXPECT_NEAR(linear_to_srgb(1.0f), 1.0f, 1e-6);
  EXPECT_NEAR(linear_to_srgb(0.5f), 0.735357f, 1e-5);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.461356f, 1e-5);
  EXPECT_NEAR(linear_to_srgb(0.002f), 0.02584f, 1e-6);  // linear segment: 12.92 v
  EXPECT_NEAR(linear_to_srgb(0.0031308f), 0.04045f, 1e-5);  // both pieces meet
}

TEST(ImageIo, ExrRoundTripIsBitExact) {
  const Frame f = test_frame(7, 5);
  const std::string path = (out_dir() / "roundtrip.exr").string();
  write_exr(f, path);
  const Frame g = read_exr(path);
  EXPECT_EQ(g.width, 7);
  EXPECT_EQ(g.height, 5);
  expect_bits_equal(f.rgba, g.rgba, "rgba");
  expect_bits_equal(f.depth, g.depth, "depth");
  expect_bits_equal(f.normal, g.normal, "normal");
  EXPECT_EQ(g.depth[0], kInf);
}

TEST(ImageIo, ExrHasTheEightFloatChannels) {
  const std::string path = (out_dir() / "channels.exr").string();
  write_exr(test_frame(3, 2), path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(spec.nchannels, 8);
  EXPECT_EQ(spec.channelnames, (std::vector<std::string>{"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"}));
  for (const char* name : {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"}) {
    EXPECT_GE(spec.channelindex(name), 0) << name;
    EXPECT_EQ(spec.channelformat(spec.channelindex(name)), OIIO::TypeDesc::FLOAT) << name;
  }
  EXPECT_EQ(in->format_name(), std::string("openexr"));
}

TEST(ImageIo, PngHoldsSrgbBytes) {
  const std::vector<float> values = {0.0f, 1.0f, 0.5f, 0.214f, 0.002f, 0.18f, 2.0f, -1.0f, NAN};
  Frame f;
  f.width = static_cast<int>(values.size());
  f.height = 2;
  for (int row = 0; row < 2; ++row)
    for (float v : values) {
      // row 0: grey; row 1: the value in one channel only, to catch channel swaps
      f.rgba.insert(f.rgba.end(), {v, row ? 0.0f : v, row ? 1.0f : v, 0.25f});
      f.depth.push_back(kInf);
      f.normal.insert(f.normal.end(), {0, 0, 0});
    }
  const std::string path = (out_dir() / "srgb.png").string();
  write_color_image(f, path);

  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.width, f.width);
  ASSERT_EQ(spec.height, 2);
  ASSERT_EQ(spec.nchannels, 3);  // alpha dropped
  EXPECT_EQ(spec.format, OIIO::TypeDesc::UINT8);
  std::vector<uint8_t> px(3 * values.size() * 2);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data())) << in->geterror();

  EXPECT_EQ(px[3 * 2], 188);  // 0.5 linear is 0.7354 in sRGB
  for (size_t i = 0; i < values.size(); ++i) {
    SCOPED_TRACE("linear " + std::to_string(values[i]));
    for (int c = 0; c < 3; ++c) EXPECT_EQ(px[3 * i + c], expected_byte(values[i]));
    const uint8_t* q = &px[3 * (values.size() + i)];
    EXPECT_EQ(q[0], expected_byte(values[i]));
    EXPECT_EQ(q[1], 0);
    EXPECT_EQ(q[2], 255);
  }
  EXPECT_EQ(expected_byte(2.0f), 255);
  EXPECT_EQ(expected_byte(-1.0f), 0);
}

TEST(ImageIo, OtherFormatsByExtension) {
  const std::string path = (out_dir() / "frame.tif").string();
  write_color_image(test_frame(4, 3), path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_EQ(in->format_name(), std::string("tiff"));
  EXPECT_EQ(in->spec().nchannels, 3);
}

TEST(ImageIo, CreatesMissingParentDirectories) {
  const fs::path dir = out_dir() / "new";
  fs::remove_all(dir);
  const fs::path png = dir / "a" / "b" / "frame.png", exr = dir / "c" / "frame.exr";
  write_color_image(test_frame(2, 2), png.string());
  write_exr(test_frame(2, 2), exr.string());
  EXPECT_TRUE(fs::is_regular_file(png));
  EXPECT_TRUE(fs::is_regular_file(exr));
}

TEST(ImageIo, UnwritablePathIsIoError) {
  // A regular file where a directory is needed: fails even when run as root.
  const fs::path blocker = out_dir() / "blocker";
  std::ofstream(blocker) << "not a directory";
  const std::string png = (blocker / "frame.png").string(), exr = (blocker / "frame.exr").string();
  EXPECT_NE(test::io_error_message([&] { write_color_image(test_frame(2, 2), png); }).find(png), std::string::npos);
  EXPECT_NE(test::io_error_message([&] { write_exr(test_frame(2, 2), exr); }).find(exr), std::string::npos);
}

TEST(ImageIo, UnknownExtensionIsIoError) {
  const std::string path = (out_dir() / "frame.nosuchformat").string();
  const std::string msg = test::io_error_message([&] { write_color_image(test_frame(2, 2), path); });
  EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
}

TEST(ImageIo, ReadExrErrors) {
  const std::string missing = (out_dir() / "missing.exr").string();
  fs::remove(missing);
  EXPECT_NE(test::io_error_message([&] { read_exr(missing); }).find(missing), std::string::npos);

  // An EXR without the Z and N channels (e.g. from another tool).
  const std::string rgb = (out_dir() / "rgb_only.exr").string();
  auto out = OIIO::ImageOutput::create(rgb);
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(2, 2, 3, OIIO::TypeDesc::FLOAT);
  const std::vector<float> px(12, 0.5f);
  ASSERT_TRUE(out->open(rgb, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
  EXPECT_NE(test::io_error_message([&] { read_exr(rgb); }).find("no channel named A"), std::string::npos);
}

// Every format goes through util/atomic_file.h: a short write (the test hook,
// as on a full disk) keeps the old file byte for byte and leaves no
// temporary or scratch file.
TEST(ImageIo, AFailedWriteKeepsTheOldFileInEveryFormat) {
  const fs::path dir = out_dir() / "short";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* name : {"a.png", "a.exr", "a.tif"}) {
    SCOPED_TRACE(name);
    const std::string path = (dir / name).string();
    const bool exr = fs::path(path).extension() == ".exr";
    auto write = [&](const Frame& f) { exr ? write_exr(f, path) : write_color_image(f, path); };
    write(test_frame(3, 2));
    std::ifstream in(path, std::ios::binary);
    const std::string old((std::istreambuf_iterator<char>(in)), {});
    for (int64_t limit : std::initializer_list<int64_t>{0, 7, static_cast<int64_t>(old.size())}) {
      set_write_limit_for_testing(limit);
      const std::string msg = test::io_error_message([&] { write(test_frame(9, 7)); });
      set_write_limit_for_testing(-1);
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
      std::ifstream again(path, std::ios::binary);
      EXPECT_EQ(std::string(std::istreambuf_iterator<char>(again), {}), old) << "limit " << limit;
    }
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.exr", "a.png", "a.tif"}));
}

TEST(ImageIo, ExrBytesInMemoryRoundTripAndDamageIsAnIoError) {
  const Frame f = test_frame(6, 4);
  const std::string bytes = encode_exr(f, {{"key", "value"}});
  ExrAttributes attrs;
  const Frame g = decode_exr(bytes, "mem.exr", &attrs);
  expect_bits_equal(f.rgba, g.rgba, "rgba");
  expect_bits_equal(f.depth, g.depth, "depth");
  expect_bits_equal(f.normal, g.normal, "normal");
  EXPECT_EQ(attrs["key"], "value");
  for (size_t n : {size_t{0}, size_t{10}, bytes.size() / 2, bytes.size() - 1})
    EXPECT_NE(test::io_error_message([&] { decode_exr(bytes.substr(0, n), "mem.exr"); }).find("mem.exr"), std::string::npos)
        << "cut at " << n;
}

TEST(ImageIo, MismatchedFrameIsRejected) {
  Frame f = test_frame(3, 3);
  f.depth.pop_back();
  EXPECT_THROW(write_exr(f, (out_dir() / "bad.exr").string()), Error);
}

}  // namespace

namespace {
// Images go through the OpenImageIO module (image_codec.h), loaded by the
// first write: after one, the module is in the process.
TEST(ImageIo, WritesGoThroughTheLoadedModule) {
  const std::string png = (out_dir() / "module.png").string();
  write_color_image(test_frame(3, 2), png);
  EXPECT_TRUE(image_io_loaded());
  EXPECT_TRUE(fs::exists(png));
}
}  // namespace
