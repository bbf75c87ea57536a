// Tests for client/image.cpp and client/render.cpp: PNG bytes (chunks, CRCs checked with a CRC-32
// written here, pixels inflated back with zlib), PPM, colour maps, the font, the projection of two
// particles, mass conservation of the column projection and reading a snapshot file.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <tuple>
#include <vector>

#include "common.hpp"
#include "image.hpp"
#include "render.hpp"

namespace qdstar::client {
namespace {

/// Bitwise CRC-32 (reflected polynomial 0xEDB88320), independent of zlib.
std::uint32_t crc32_bitwise(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

TEST(ClientPng, Crc32KnownValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32_of(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xCBF43926u);
}

TEST(ClientPng, TinyImageChunksAndPixels) {
  Image img(2, 2);
  img.set(0, 0, {255, 0, 0});
  img.set(1, 0, {0, 0, 255});
  img.set(0, 1, {1, 2, 3});
  const auto png = encode_png(img);
  const std::vector<std::uint8_t> signature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ASSERT_GT(png.size(), 8u + 25 + 12 + 12);
  EXPECT_TRUE(std::equal(signature.begin(), signature.end(), png.begin()));
  // IHDR, byte for byte.
  const std::vector<std::uint8_t> ihdr{0, 0, 0, 13, 'I', 'H', 'D', 'R', 0, 0, 0, 2, 0, 0, 0, 2, 8, 2, 0, 0, 0};
  EXPECT_TRUE(std::equal(ihdr.begin(), ihdr.end(), png.begin() + 8));
  // Walk the chunks, checking each CRC (over type and data).
  std::size_t at = 8;
  std::vector<std::string> types;
  std::vector<std::uint8_t> idat;
  while (at + 12 <= png.size()) {
    const std::uint32_t length = be32(png, at);
    const std::string type(png.begin() + static_cast<std::ptrdiff_t>(at + 4),
                           png.begin() + static_cast<std::ptrdiff_t>(at + 8));
    types.push_back(type);
    EXPECT_EQ(be32(png, at + 8 + length), crc32_bitwise(png.data() + at + 4, length + 4)) << type;
    if (type == "IDAT")
      idat.assign(png.begin() + static_cast<std::ptrdiff_t>(at + 8),
                  png.begin() + static_cast<std::ptrdiff_t>(at + 8 + length));
    at += 12 + length;
  }
  EXPECT_EQ(at, png.size());
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  // IEND is always the same 12 bytes.
  const std::vector<std::uint8_t> iend{0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  EXPECT_TRUE(std::equal(iend.begin(), iend.end(), png.end() - 12));
  // Inflate: each row starts with filter type 0.
  std::vector<std::uint8_t> raw(2 * (1 + 2 * 3));
  uLongf size = static_cast<uLongf>(raw.size());
  ASSERT_EQ(uncompress(raw.data(), &size, idat.data(), static_cast<uLong>(idat.size())), Z_OK);
  EXPECT_EQ(size, raw.size());
  EXPECT_EQ(raw, (std::vector<std::uint8_t>{0, 255, 0, 0, 0, 0, 255, 0, 1, 2, 3, 0, 0, 0}));
}

TEST(ClientPpm, HeaderAndPixels) {
  Image img(2, 1, {9, 8, 7});
  const auto ppm = encode_ppm(img);
  const std::string expected = "P6\n2 1\n255\n\x09\x08\x07\x09\x08\x07";
  EXPECT_EQ(std::string(ppm.begin(), ppm.end()), expected);
}

TEST(ClientImage, ColormapsAndText) {
  EXPECT_EQ(colormap(0, Colormap::kInferno), (Rgb{0, 0, 4}));
  EXPECT_EQ(colormap(1, Colormap::kInferno), (Rgb{252, 255, 164}));
  EXPECT_EQ(colormap(2, Colormap::kInferno), (Rgb{252, 255, 164}));
  EXPECT_EQ(colormap(0.5, Colormap::kViridis), (Rgb{33, 145, 140}));
  EXPECT_EQ(colormap(0.025, Colormap::kViridis), (Rgb{69, 10, 92}));  // a quarter of the way to the second stop
  Image img(12, 7);
  draw_text(img, 0, 0, "1", {255, 255, 255});
  // '1': the stem in column 2, the foot across columns 1-3 of the last row.
  EXPECT_EQ(img.get(2, 0), (Rgb{255, 255, 255}));
  EXPECT_EQ(img.get(0, 0), (Rgb{0, 0, 0}));
  EXPECT_EQ(img.get(1, 6), (Rgb{255, 255, 255}));
  EXPECT_EQ(img.get(4, 6), (Rgb{0, 0, 0}));
  EXPECT_EQ(text_width("12", 2), 22);
}

Particles two_particles() {
  Particles p;
  p.position = {{-4.5, 4.5, 0.0}, {2.5, -3.5, 10.0}};
  p.density = {100, 200};
  p.mass = {1, 2};
  return p;
}

View ten_by_ten() {
  View v;
  v.axis = 2;
  v.center = {0, 0};
  v.pixel = 1;
  v.nx = v.ny = 10;
  return v;
}

TEST(ClientRender, TwoParticlesLandOnTheirPixels) {
  const Grid g = project(two_particles(), ten_by_ten(), Projection::kMax, 0);
  EXPECT_EQ(g.at(0, 0), 100);  // (-4.5, 4.5): top left
  EXPECT_EQ(g.at(7, 8), 200);  // (2.5, -3.5): u = 7.5 px, v = 8.5 px from the top
  EXPECT_EQ(std::count_if(g.value.begin(), g.value.end(), [](double v) { return v != 0; }), 2);
  const Grid c = project(two_particles(), ten_by_ten(), Projection::kColumn, 0);
  EXPECT_EQ(c.at(0, 0), 1);  // kg / 1 m^2
  EXPECT_EQ(c.at(7, 8), 2);
  // Along x: (u, v) = (y, z).
  View side = ten_by_ten();
  side.axis = 0;
  const Grid s = project(two_particles(), side, Projection::kMax, 0);
  EXPECT_EQ(s.at(9, 5), 100);  // y = 4.5 -> column 9; z = 0 -> row 5
  // A slab 8 m thick around the centre of mass (z = 20/3 m) keeps only the second particle.
  const Grid slab = project(two_particles(), ten_by_ten(), Projection::kMax, 8);
  EXPECT_EQ(slab.at(0, 0), 0);
  EXPECT_EQ(slab.at(7, 8), 200);
}

TEST(ClientRender, SmoothedParticles) {
  Particles p;
  p.position = {{0.0, 0.0, 0.0}};
  p.density = {50};
  p.mass = {50 * std::pow(8.0 / 3.0, 3)};  // spacing (m/rho)^(1/3) = 8/3 m: a disc of radius 2 m
  p.smoothing_length = {2.0};
  View v = ten_by_ten();
  v.nx = v.ny = 20;
  const Grid g = project(p, v, Projection::kMax, 0);
  // Pixel centres within 2 px of (10, 10): 12 pixels.
  EXPECT_EQ(std::count_if(g.value.begin(), g.value.end(), [](double x) { return x == 50; }), 12);
  const Grid c = project(p, v, Projection::kColumn, 0);
  EXPECT_NEAR(std::accumulate(c.value.begin(), c.value.end(), 0.0), p.mass[0], 1e-12 * p.mass[0]);  // 1 m^2 pixels
  p.smoothing_length = {5.0};  // analytic normalisation; the image holds the footprint (3h) whole
  v.nx = v.ny = 40;
  const Grid big = project(p, v, Projection::kColumn, 0);
  EXPECT_NEAR(std::accumulate(big.value.begin(), big.value.end(), 0.0), p.mass[0], 1e-4 * p.mass[0]);
  p.mass.clear();  // max: discs of h/2 then
  p.smoothing_length = {4.0};
  v.nx = v.ny = 20;
  const Grid h = project(p, v, Projection::kMax, 0);
  EXPECT_EQ(std::count_if(h.value.begin(), h.value.end(), [](double x) { return x == 50; }), 12);
  EXPECT_THROW(project(p, v, Projection::kColumn, 0), UsageError);
}

TEST(ClientRender, ColorbarTicks) {
  EXPECT_EQ(colorbar_ticks(1, 1000), (std::vector<double>{1, 10, 100, 1000}));
  EXPECT_EQ(colorbar_ticks(3, 3e3), (std::vector<double>{10, 100, 1000}));
  EXPECT_EQ(colorbar_ticks(1e-2, 1e14), (std::vector<double>{1e-2, 1, 1e2, 1e4, 1e6, 1e8, 1e10, 1e12, 1e14}));
  EXPECT_EQ(colorbar_ticks(1000, 3000), (std::vector<double>{1000, 1500, 2000, 2500, 3000}));
  EXPECT_EQ(colorbar_ticks(2.9, 7.5), (std::vector<double>{3, 4, 5, 6, 7}));
  EXPECT_TRUE(colorbar_ticks(5, 5).empty());
  EXPECT_EQ(tick_label(2000), "2000");
  EXPECT_EQ(tick_label(0.5), "0.5");
  EXPECT_EQ(tick_label(1e7), "1e7");
  EXPECT_EQ(tick_label(2.5e-4), "2.5e-4");
}

TEST(ClientRender, ViewAndImage) {
  const Particles p = two_particles();
  const View v = fit_view(p, 2, 100, 0);
  EXPECT_NEAR(v.center[0], -1.0, 1e-12);
  EXPECT_NEAR(v.center[1], 0.5, 1e-12);
  EXPECT_NEAR(v.pixel, 1.05 * 7 / 100, 1e-12);
  EXPECT_EQ(v.ny, static_cast<int>(std::lround(1.05 * 8 / v.pixel)));
  const View sq = fit_view(p, 2, 50, 20);
  EXPECT_EQ(sq.ny, 50);
  EXPECT_NEAR(sq.pixel, 0.4, 1e-12);

  const Grid g = project(p, ten_by_ten(), Projection::kMax, 0);
  RenderStyle style;
  style.range = std::array<double, 2>{10, 1000};
  const Image img = compose_image(g, ten_by_ten(), style);
  EXPECT_EQ(img.width, 10 + 130);
  EXPECT_EQ(img.get(0, 0), colormap(0.5, Colormap::kInferno));  // log10(100) half way in [1, 3]
  EXPECT_EQ(img.get(7, 8), colormap((std::log10(200.0) - 1) / 2, Colormap::kInferno));
  EXPECT_EQ(img.get(1, 1), (Rgb{0, 0, 0}));
  EXPECT_EQ(img.get(10 + 20 + 8, 60), colormap(1.0 - (60.0 - 36) / (img.height - 24 - 36 - 1), Colormap::kInferno));
}

TEST(ClientRender, ScaleBar) {
  const std::vector<std::tuple<double, double, std::string>> cases{
      {2300, 2000, "2 km"}, {45, 20, "20 m"}, {0.7, 0.5, "0.5 m"}, {1e5, 1e5, "100 km"}};
  for (const auto& [target, length, label] : cases) {
    const auto [l, text] = scale_bar_length(target);
    EXPECT_DOUBLE_EQ(l, length);
    EXPECT_EQ(text, label);
  }
}

/// A minimal GADGET-2 style file: /PartType0/Coordinates, Density (and optionally Masses), /Header Time.
void write_snapshot(const std::string& path, bool with_density, int dimension = 0) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t group = H5Gcreate2(f, "/PartType0", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double xyz[2][3] = {{1, 2, 3}, {4, 5, 6}};
  const hsize_t dims[2] = {2, 3};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t ds = H5Dcreate2(f, "/PartType0/Coordinates", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz);
  H5Dclose(ds);
  H5Sclose(space);
  if (with_density) {
    const double rho[2] = {2700, 2800};
    space = H5Screate_simple(1, dims, nullptr);
    ds = H5Dcreate2(f, "/PartType0/Density", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, rho);
    H5Dclose(ds);
    H5Sclose(space);
  }
  const hid_t header = H5Gcreate2(f, "/Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double t = 12.5;
  space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(header, "Time", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, H5T_NATIVE_DOUBLE, &t);
  H5Aclose(attr);
  if (dimension > 0) {
    const hid_t dim = H5Acreate2(header, "Dimension", H5T_NATIVE_INT, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(dim, H5T_NATIVE_INT, &dimension);
    H5Aclose(dim);
  }
  H5Sclose(space);
  H5Gclose(header);
  H5Gclose(group);
  H5Fclose(f);
}

TEST(ClientRender, ReadsASnapshotFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("qdstar_client_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.hdf5").string(), bad = (dir / "bad.hdf5").string(),
                    text = (dir / "x.txt").string();
  write_snapshot(good, true);
  write_snapshot(bad, false);
  const std::string flat = (dir / "flat.hdf5").string();
  write_snapshot(flat, true, 1);
  std::ofstream(text) << "not hdf5";
  const Particles p = read_snapshot(good);
  ASSERT_EQ(p.position.size(), 2u);
  EXPECT_EQ(p.position[1][2], 6);
  EXPECT_EQ(p.density[1], 2800);
  EXPECT_TRUE(p.mass.empty());
  EXPECT_EQ(p.time, 12.5);
  EXPECT_EQ(p.dimension, 3);
  EXPECT_THROW(read_snapshot(bad), UsageError);
  EXPECT_THROW(read_snapshot(flat), UsageError);  // 1D
  EXPECT_THROW(read_snapshot(text), UsageError);
  EXPECT_THROW(read_snapshot((dir / "missing.hdf5").string()), UsageError);
  // The whole path: write a PNG and a PPM.
  const Grid g = project(p, fit_view(p, 2, 64, 0), Projection::kMax, 0);
  const Image img = compose_image(g, fit_view(p, 2, 64, 0), RenderStyle{});
  write_image(dir / "a.png", img);
  write_image(dir / "a.ppm", img);
  EXPECT_THROW(write_image(dir / "a.jpg", img), UsageError);
  EXPECT_GT(std::filesystem::file_size(dir / "a.png"), 100u);
  EXPECT_EQ(std::filesystem::file_size(dir / "a.ppm"), 3u * img.width * img.height + 15);  // "P6\n194 260\n255\n"
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qdstar::client
