// gui/image.h: RGBA images, as the renderer reads them back, and PNG files.
//
// An Image is 8-bit RGBA, rows top to bottom, each row left to right, with
// no padding: pixel (x, y) starts at byte 4 * (y * width + x). It is a plain
// value; nothing here touches OpenGL.
//
// PNG goes through libpng. EncodePng writes 8-bit RGBA, non-interlaced;
// DecodePng reads any PNG libpng reads (palette, grey, 16-bit, with or
// without alpha) of up to 8192 pixels a side into RGBA. Errors name the file and what libpng said.
// SavePng is atomic (core/io/file.h): the old file stays until the new one
// is complete.
//
// Thread safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace pb::gui {

struct Rgba {
  uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba&) const = default;
};

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // 4 * width * height bytes

  Image() = default;
  Image(int w, int h, Rgba fill = {});

  Rgba At(int x, int y) const;  // x < width, y < height (asserted)
  void Set(int x, int y, Rgba c);
};

Result<std::string> EncodePng(const Image& image);
// `file_for_errors` goes into errors only.
Result<Image> DecodePng(std::string_view bytes, const std::string& file_for_errors);

Result<void> SavePng(const std::string& path, const Image& image);
Result<Image> LoadPng(const std::string& path);

// How two images of one size differ: the largest difference of any channel
// of any pixel, and the share of pixels (0..1) where some channel differs by
// more than `tolerance`.
struct ImageDifference {
  int max_channel_difference = 0;
  double share_over_tolerance = 0.0;
};
// Fails (kInvalidArgument) when the sizes differ.
Result<ImageDifference> CompareImages(const Image& a, const Image& b, int tolerance);

}  // namespace pb::gui
