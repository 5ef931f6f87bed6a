#include "pss/renderer/jpeg.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "pss/predictor/types.hpp"

namespace pss {
namespace {

// flat areas with sharp edges, like a rendered frame: walls, floor and a robot
Image blocks(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      auto* p = img.at(x, y);
      const bool wall = y < h / 3, robot = std::abs(x - w / 2) < w / 8 && y > h / 2;
      p[0] = robot ? 200 : wall ? 230 : 150;
      p[1] = robot ? 40 : wall ? 224 : 140;
      p[2] = robot ? 30 : wall ? 212 : 120;
    }
  }
  return img;
}

double mean_abs_error(const Image& a, const Image& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) sum += std::abs(a.pixels[i] - b.pixels[i]);
  return sum / static_cast<double>(a.pixels.size());
}

TEST(Jpeg, RoundTripsCloseToTheImage) {
  const Image img = blocks(640, 480);
  const auto jpeg = encode_jpeg(img);
  // a JPEG: starts with SOI (FF D8), ends with EOI (FF D9)
  ASSERT_GT(jpeg.size(), 4u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  EXPECT_EQ(jpeg[jpeg.size() - 2], 0xFF);
  EXPECT_EQ(jpeg.back(), 0xD9);
  const Image back = decode_jpeg(jpeg);
  ASSERT_EQ(back.width, 640);
  ASSERT_EQ(back.height, 480);
  // lossy: at quality 80 flat areas come back within a level or two and only the 8 x 8 blocks
  // on an edge ring, so the mean error stays far below 2 of 255
  EXPECT_LT(mean_abs_error(img, back), 2.0);
  // and a flat-shaded frame compresses to a few per cent of its raw size
  EXPECT_LT(jpeg.size(), img.pixels.size() / 20);
}

TEST(Jpeg, QualityTradesSizeForError) {
  const Image img = blocks(320, 240);
  const auto low = encode_jpeg(img, 20), high = encode_jpeg(img, 95);
  EXPECT_LT(low.size(), high.size());
  EXPECT_LT(mean_abs_error(img, decode_jpeg(high)), mean_abs_error(img, decode_jpeg(low)));
}

TEST(Jpeg, OddSizesEncode) {
  // 4:2:0 works on 16 x 16 blocks; sizes that are not multiples of 16 are padded inside
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{17, 9}, std::pair{641, 479}}) {
    const Image back = decode_jpeg(encode_jpeg(blocks(w, h)));
    EXPECT_EQ(back.width, w);
    EXPECT_EQ(back.height, h);
  }
}

TEST(Jpeg, BadInputIsAnErrorWithAMessage) {
  const Image img = blocks(8, 8);
  for (int q : {0, 101, -5}) {
    try {
      encode_jpeg(img, q);
      FAIL() << "quality " << q;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "quality: expected 1..100, got " + std::to_string(q));
    }
  }
  EXPECT_THROW(encode_jpeg(Image{}), Error);
  const std::vector<std::uint8_t> garbage = {1, 2, 3, 4, 5};
  EXPECT_THROW(decode_jpeg(garbage), Error);
  EXPECT_THROW(decode_jpeg({}), Error);
  // a JPEG cut short decodes to an error, not a crash
  auto cut = encode_jpeg(blocks(64, 64));
  cut.resize(cut.size() / 3);
  try {
    decode_jpeg(cut);
  } catch (const Error&) {
  }
}

}  // namespace
}  // namespace pss
