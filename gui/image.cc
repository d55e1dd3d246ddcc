#include "gui/image.h"

#include <png.h>

#include <cassert>
#include <cstdlib>
#include <limits>

#include "core/io/file.h"

namespace pb::gui {

Image::Image(int w, int h, Rgba fill) : width(w), height(h) {
  assert(w >= 0 && h >= 0);
  rgba.resize(4 * static_cast<size_t>(w) * static_cast<size_t>(h));
  for (size_t i = 0; i < rgba.size(); i += 4) {
    rgba[i] = fill.r;
    rgba[i + 1] = fill.g;
    rgba[i + 2] = fill.b;
    rgba[i + 3] = fill.a;
  }
}

Rgba Image::At(int x, int y) const {
  assert(x >= 0 && x < width && y >= 0 && y < height);
  const size_t i =
      4 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x));
  return Rgba{rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]};
}

void Image::Set(int x, int y, Rgba c) {
  assert(x >= 0 && x < width && y >= 0 && y < height);
  const size_t i =
      4 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x));
  rgba[i] = c.r;
  rgba[i + 1] = c.g;
  rgba[i + 2] = c.b;
  rgba[i + 3] = c.a;
}

// libpng's simplified API (png_image) reports errors in image.message
// instead of longjmp-ing through our frames.
Result<std::string> EncodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() !=
          4 * static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
    return Fail(ErrorCode::kInvalidArgument, "cannot encode an empty or inconsistent image as PNG");
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGBA;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgba.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return Fail(ErrorCode::kInvalidArgument, "libpng: " + message);
  }
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, image.rgba.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return Fail(ErrorCode::kInvalidArgument, "libpng: " + message);
  }
  out.resize(size);
  return out;
}

Result<Image> DecodePng(std::string_view bytes, const std::string& file_for_errors) {
  const auto fail = [&](const std::string& what) {
    Error e{ErrorCode::kParse, what, file_for_errors, 0, 0, -1, {}};
    return Fail(std::move(e));
  };
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    const std::string message = png.message;
    png_image_free(&png);
    return fail("not a PNG libpng reads: " + message);
  }
  png.format = PNG_FORMAT_RGBA;
  constexpr png_uint_32 kMaxSide = 8192;  // what the renderer makes: 256 MiB of RGBA at most
  if (png.width == 0 || png.height == 0 || png.width > kMaxSide || png.height > kMaxSide) {
    png_image_free(&png);
    return fail("a PNG of " + std::to_string(png.width) + " x " + std::to_string(png.height) +
                " pixels (this reader takes 1 to 8192 on a side)");
  }
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, nullptr, image.rgba.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return fail("libpng: " + message);
  }
  return image;
}

Result<void> SavePng(const std::string& path, const Image& image) {
  Result<std::string> bytes = EncodePng(image);
  if (!bytes) return Fail(bytes.error().InFile(path));
  return WriteFileAtomic(path, *bytes);
}

Result<Image> LoadPng(const std::string& path) {
  Result<std::string> bytes = ReadFile(path);
  if (!bytes) return Fail(bytes.error());
  return DecodePng(*bytes, path);
}

Result<ImageDifference> CompareImages(const Image& a, const Image& b, int tolerance) {
  if (a.width != b.width || a.height != b.height) {
    return Fail(ErrorCode::kInvalidArgument,
                "images of different sizes: " + std::to_string(a.width) + " x " +
                    std::to_string(a.height) + " and " + std::to_string(b.width) + " x " +
                    std::to_string(b.height));
  }
  ImageDifference d;
  size_t over = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) {
    int worst = 0;
    for (size_t c = 0; c < 4; ++c) worst = std::max(worst, std::abs(a.rgba[i + c] - b.rgba[i + c]));
    d.max_channel_difference = std::max(d.max_channel_difference, worst);
    if (worst > tolerance) ++over;
  }
  const size_t pixels = a.rgba.size() / 4;
  d.share_over_tolerance =
      pixels == 0 ? 0.0 : static_cast<double>(over) / static_cast<double>(pixels);
  return d;
}

}  // namespace pb::gui
