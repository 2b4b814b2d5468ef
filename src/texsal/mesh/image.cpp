#include "texsal/mesh/image.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <cstring>
#include <filesystem>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

namespace {
std::string sniff_mime(const uint8_t* data, size_t size) {
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return "image/jpeg";
  return "";
}
}  // namespace

Image decode_image(const uint8_t* data, size_t size, const std::string& what) {
  if (size == 0) throw InvalidInputError(what + ": image file is empty");
  if (size > static_cast<size_t>(INT32_MAX)) throw InvalidInputError(what + ": image too large");
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load_from_memory(data, static_cast<int>(size), &w, &h, &n, 0);
  if (!pixels) {
    throw InvalidInputError(what + ": cannot decode image (" + stbi_failure_reason() +
                            "); re-export it as PNG or JPEG");
  }
  Image img;
  img.width = w;
  img.height = h;
  img.channels = n;
  img.pixels.assign(pixels, pixels + static_cast<size_t>(w) * h * n);
  stbi_image_free(pixels);
  img.name = what;
  img.mime_type = sniff_mime(data, size);
  img.encoded.assign(data, data + size);
  return img;
}

Image load_image(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  Image img = decode_image(bytes.data(), bytes.size(), path);
  img.name = std::filesystem::path(path).filename().string();
  img.source_path = std::filesystem::absolute(path).string();
  return img;
}

std::vector<uint8_t> encode_png(const Image& image) {
  std::vector<uint8_t> out;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    v->insert(v->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
  };
  if (image.empty() ||
      !stbi_write_png_to_func(sink, &out, image.width, image.height, image.channels,
                              image.pixels.data(), image.width * image.channels)) {
    throw IOError(image.name + ": PNG encoding failed");
  }
  return out;
}

std::vector<uint8_t> encoded_bytes(const Image& image, std::string* mime_type) {
  if (!image.encoded.empty() && !image.mime_type.empty()) {
    if (mime_type) *mime_type = image.mime_type;
    return image.encoded;
  }
  if (mime_type) *mime_type = "image/png";
  return encode_png(image);
}

}  // namespace texsal
