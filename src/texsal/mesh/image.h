// Decoded 8-bit images (base-colour textures) and their IO.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace texsal {

/// An 8-bit image as decoded from PNG/JPEG. Row 0 is the top row of the file (image convention);
/// texture coordinate v = 1 is the top (OBJ/glTF flip this differently: see texture/sampling.h).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;              ///< 1 (grey), 2 (grey+alpha), 3 (RGB) or 4 (RGBA)
  std::vector<uint8_t> pixels;   ///< height x width x channels, row-major
  std::string name;              ///< file name (OBJ) or glTF image name/uri, for messages
  std::string source_path;       ///< absolute path of the file it came from, empty if embedded
  std::string mime_type;         ///< "image/png" or "image/jpeg" of the encoded bytes
  std::vector<uint8_t> encoded;  ///< the original file bytes, kept so saving does not re-encode

  bool empty() const { return width <= 0 || height <= 0 || pixels.empty(); }
  const uint8_t* pixel(int x, int y) const {
    return pixels.data() + (static_cast<size_t>(y) * width + x) * channels;
  }
};

/// Decodes PNG, JPEG, BMP, TGA (stb_image). `what` names the source in error messages.
/// Throws InvalidInputError when the bytes are not a decodable image.
Image decode_image(const uint8_t* data, size_t size, const std::string& what);

/// Reads and decodes an image file, keeping the encoded bytes. Throws IOError if it cannot be read.
Image load_image(const std::string& path);

/// Encodes as PNG (stb_image_write). Returns the bytes.
std::vector<uint8_t> encode_png(const Image& image);

/// The encoded bytes of `image`: the original file bytes if kept, else a fresh PNG.
/// `mime_type` receives the bytes' type.
std::vector<uint8_t> encoded_bytes(const Image& image, std::string* mime_type);

}  // namespace texsal
