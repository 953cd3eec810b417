// The interface between the engine's image I/O (image_io.cpp) and the
// OpenImageIO module that does the encoding (image_oiio.cpp, built as the
// shared module beamcast_image_oiio and loaded on the first image read or
// write: OpenImageIO as distributions build it maps a few hundred libraries,
// which a command that writes no image should not pay for).
//
// Both sides are built together by one compiler, so the table passes C++
// types; failures come back as a message (`path: what`), never as an
// exception across the module's boundary.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "image/image_io.h"

namespace beamcast::image_codec {

// Bumped whenever the table below changes, so a stale module is refused.
inline constexpr uint32_t kAbi = 1;

struct Table {
  uint32_t abi = kAbi;
  // `rgb`: width*height 8-bit sRGB triples. The file bytes of the image in
  // the format `path`'s extension names (nothing is written to `path`).
  bool (*encode_rgb8)(const std::string& path, int width, int height, const uint8_t* rgb, std::string& bytes,
                      std::string& error);
  // The float32 EXR of image_io.h (channels R G B A Z N.X N.Y N.Z) with
  // `attributes` stored as "beamcast:NAME" string attributes.
  bool (*encode_exr)(const Frame& f, const ExrAttributes& attributes, std::string& bytes, std::string& error);
  // Reads an EXR from the file `name`, or from `bytes` when it is not null
  // (then `name` is only for messages).
  bool (*read_exr)(const std::string& name, const std::string_view* bytes, Frame& f, ExrAttributes* attributes,
                   std::string& error);
};

}  // namespace beamcast::image_codec

// The module's one exported symbol.
extern "C" const beamcast::image_codec::Table* beamcast_image_codec();
