#include "gui/image.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/io/file.h"
#include "tests/helpers/test_data.h"

namespace pb::gui {
namespace {

Image Gradient(int w, int h) {
  Image image(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      image.Set(
          x, y,
          Rgba{static_cast<uint8_t>(x * 255 / (w - 1)), static_cast<uint8_t>(y * 255 / (h - 1)),
               static_cast<uint8_t>((x + y) % 256), static_cast<uint8_t>(255 - x % 7)});
    }
  }
  return image;
}

TEST(Png, EncodesAndDecodesEveryPixelExactly) {
  const Image image = Gradient(37, 21);
  auto png = EncodePng(image);
  ASSERT_TRUE(png.has_value()) << png.error().ToString();
  EXPECT_EQ(png->substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  auto back = DecodePng(*png, "mem.png");
  ASSERT_TRUE(back.has_value()) << back.error().ToString();
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 21);
  EXPECT_EQ(back->rgba, image.rgba);
  EXPECT_EQ(back->At(36, 20), image.At(36, 20));
}

TEST(Png, SavesAtomicallyAndKeepsTheOldFileOnFailure) {
  const std::string dir = testing::TempDir("png-save");
  const std::string path = dir + "/a.png";
  ASSERT_TRUE(SavePng(path, Gradient(8, 8)).has_value());
  auto loaded = LoadPng(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().ToString();
  EXPECT_EQ(loaded->rgba, Gradient(8, 8).rgba);
  // An empty image cannot be written: the error names the file, and the
  // old one stays.
  auto bad = SavePng(path, Image());
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().file, path);
  EXPECT_EQ(LoadPng(path)->rgba, Gradient(8, 8).rgba);
}

TEST(Png, RejectsWhatIsNotAPngWithTheFileName) {
  auto r = DecodePng("GIF89a not a png", "x.png");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kParse);
  EXPECT_EQ(r.error().file, "x.png");
  EXPECT_NE(r.error().message.find("not a PNG"), std::string::npos) << r.error().message;
  // A PNG cut short: the header reads, the pixels do not.
  const std::string png = *EncodePng(Gradient(64, 64));
  auto cut = DecodePng(std::string_view(png).substr(0, png.size() / 2), "cut.png");
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().file, "cut.png");
  auto missing = LoadPng(testing::TempDir("png-missing") + "/none.png");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST(CompareImages, CountsPixelsPastTheTolerance) {
  Image a(10, 10, Rgba{100, 100, 100, 255});
  Image b = a;
  b.Set(3, 4, Rgba{100, 105, 100, 255});  // within 5
  b.Set(5, 5, Rgba{100, 100, 140, 255});  // 40 off
  auto d = CompareImages(a, b, 5);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->max_channel_difference, 40);
  EXPECT_DOUBLE_EQ(d->share_over_tolerance, 0.01);
  EXPECT_DOUBLE_EQ(CompareImages(a, b, 4)->share_over_tolerance, 0.02);
  EXPECT_FALSE(CompareImages(a, Image(10, 11), 0).has_value());
}

}  // namespace
}  // namespace pb::gui
