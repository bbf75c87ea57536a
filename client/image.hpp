// qdstar client: RGB images, a 5x7 pixel font for labels, perceptual colour maps (inferno, viridis:
// matplotlib's, at eleven stops, interpolated linearly), and the PNG (zlib deflate, CRC-32 per chunk)
// and binary PPM (P6) writers.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace qdstar::client {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major, top row first, 3 bytes a pixel

  Image(int w, int h, Rgb fill = {});
  void set(int x, int y, Rgb c);  ///< ignored outside the image
  Rgb get(int x, int y) const;
  void fill_rect(int x, int y, int w, int h, Rgb c);
};

/// Draw `text` with its top-left corner at (x, y), each font pixel `scale` x `scale` image pixels.
/// Characters outside the font (digits, lowercase, " .,:;-+=/^*()[]_%") are left blank.
void draw_text(Image& image, int x, int y, const std::string& text, Rgb color, int scale = 1);
int text_width(const std::string& text, int scale = 1);  ///< pixels (6 a character, times scale)
inline int text_height(int scale = 1) { return 7 * scale; }

enum class Colormap { kInferno, kViridis };
/// Colour at t in [0, 1] (clamped).
Rgb colormap(double t, Colormap map);

std::vector<std::uint8_t> encode_png(const Image& image);  ///< 8-bit RGB, one IDAT chunk
std::vector<std::uint8_t> encode_ppm(const Image& image);  ///< P6
/// CRC-32 (ISO 3309, as PNG uses) of `data`.
std::uint32_t crc32_of(const std::uint8_t* data, std::size_t size);

/// Write a PNG (".png") or PPM (".ppm") by the extension, under a temporary name then renamed.
/// Throws UsageError for another extension, IoError when the file cannot be written.
void write_image(const std::filesystem::path& path, const Image& image);

}  // namespace qdstar::client
