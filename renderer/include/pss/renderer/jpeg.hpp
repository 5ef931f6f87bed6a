// JPEG frames for streams and dashboards: libjpeg-turbo's TurboJPEG API, baseline JPEG with 4:2:0
// chroma subsampling (what every browser and MJPEG client decodes) and the fast integer DCT.
// A 640 x 480 office frame at quality 80 encodes in well under the 2 ms the streams budget per
// frame (tests/bench/renderer_bench.cpp, BM_JpegEncode).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pss/renderer/image.hpp"

namespace pss {

inline constexpr int kDefaultJpegQuality = 80;

// Encodes `image` at `quality` 1..100. Throws pss::Error for a bad quality or image size, or
// when the encoder fails.
std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality = kDefaultJpegQuality);

// Decodes a JPEG into RGB. Throws pss::Error when `bytes` are not a JPEG it can read.
Image decode_jpeg(std::span<const std::uint8_t> bytes);

}  // namespace pss
