// JPEG encoding and decoding with TurboJPEG (see jpeg.hpp).
#include "pss/renderer/jpeg.hpp"

#include <turbojpeg.h>

#include <memory>
#include <string>

#include "pss/predictor/types.hpp"

namespace pss {

namespace {

struct TjFree {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TjHandle = std::unique_ptr<void, TjFree>;

// one compressor and one decompressor per thread: creating them costs more than a small frame
tjhandle compressor() {
  thread_local TjHandle handle(tjInitCompress());
  if (!handle) throw Error("encode_jpeg: cannot start the JPEG encoder");
  return handle.get();
}

tjhandle decompressor() {
  thread_local TjHandle handle(tjInitDecompress());
  if (!handle) throw Error("decode_jpeg: cannot start the JPEG decoder");
  return handle.get();
}

}  // namespace

std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality) {
  check_image_size(image.width, image.height, "encode_jpeg");
  if (quality < 1 || quality > 100)
    throw Error("quality: expected 1..100, got " + std::to_string(quality));
  if (image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw Error("encode_jpeg: the pixels do not fill the image");

  // encode into a buffer of the worst-case size, so the encoder never reallocates
  tjhandle tj = compressor();
  std::vector<std::uint8_t> out(tjBufSize(image.width, image.height, TJSAMP_420));
  unsigned char* buffer = out.data();
  unsigned long size = out.size();
  if (tjCompress2(tj, image.pixels.data(), image.width, 0, image.height, TJPF_RGB, &buffer, &size,
                  TJSAMP_420, quality, TJFLAG_FASTDCT | TJFLAG_NOREALLOC) != 0)
    throw Error(std::string("encode_jpeg: ") + tjGetErrorStr2(tj));
  out.resize(size);
  return out;
}

Image decode_jpeg(std::span<const std::uint8_t> bytes) {
  tjhandle tj = decompressor();
  int width = 0, height = 0, subsampling = 0, colorspace = 0;
  if (bytes.empty() || tjDecompressHeader3(tj, bytes.data(), bytes.size(), &width, &height,
                                           &subsampling, &colorspace) != 0)
    throw Error("decode_jpeg: not a JPEG (" + std::string(tjGetErrorStr2(tj)) + ")");
  check_image_size(width, height, "decode_jpeg");
  Image image(width, height);
  if (tjDecompress2(tj, bytes.data(), bytes.size(), image.pixels.data(), width, 0, height, TJPF_RGB,
                    0) != 0)
    throw Error(std::string("decode_jpeg: ") + tjGetErrorStr2(tj));
  return image;
}

}  // namespace pss
