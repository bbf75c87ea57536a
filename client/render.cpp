// qdstar client: snapshot images (HDF5 C API, common/hdf5: HighFive is not packaged).
#include "render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "common.hpp"
#include "hdf5/handle.hpp"

namespace qdstar::client {
namespace {

bool has_link(hid_t file, const char* path) { return H5Lexists(file, path, H5P_DEFAULT) > 0; }

/// A dataset as doubles with `columns` values per row (1 or 3). Empty when it is absent and optional.
std::vector<double> read_doubles(hid_t file, const std::string& file_name, const char* name, int columns,
                                 bool required) {
  if (!has_link(file, "/PartType0") || !has_link(file, name)) {
    if (required) throw UsageError(file_name + ": no dataset " + name + " (not a qdstar/GADGET-2 snapshot?)");
    return {};
  }
  const hdf5::Handle ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  const hdf5::Handle space(ds.ok() ? H5Dget_space(ds.get()) : -1, H5Sclose);
  if (!space.ok()) throw UsageError(file_name + ": cannot open " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
      (columns == 1 && rank != 1) || (columns > 1 && (rank != 2 || dims[1] != static_cast<hsize_t>(columns)))) {
    throw UsageError(file_name + ": " + name + " has an unexpected shape");
  }
  std::vector<double> values(static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(columns));
  if (!values.empty() && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    throw UsageError(file_name + ": cannot read " + name);
  }
  return values;
}

/// A scalar attribute of /Header as `type` (fallback when absent or unreadable).
template <typename T>
T read_header(hid_t file, const char* name, hid_t type, T fallback) {
  if (!has_link(file, "/Header") || H5Aexists_by_name(file, "/Header", name, H5P_DEFAULT) <= 0) return fallback;
  const hdf5::Handle attr(H5Aopen_by_name(file, "/Header", name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const hdf5::Handle space(attr.ok() ? H5Aget_space(attr.get()) : -1, H5Sclose);
  if (!space.ok() || H5Sget_simple_extent_npoints(space.get()) != 1) return fallback;
  T value = fallback;
  if (H5Aread(attr.get(), type, &value) < 0) return fallback;
  return value;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Centre of mass (plain mean without masses).
std::array<double, 3> centre_of_mass(const Particles& p) {
  std::array<double, 3> c{};
  double total = 0;
  for (std::size_t k = 0; k < p.position.size(); ++k) {
    const double m = p.mass.empty() ? 1.0 : p.mass[k];
    for (int d = 0; d < 3; ++d) c[static_cast<std::size_t>(d)] += m * p.position[k][static_cast<std::size_t>(d)];
    total += m;
  }
  if (total > 0) {
    for (auto& x : c) x /= total;
  }
  return c;
}

}  // namespace

Particles read_snapshot(const std::string& path) {
  const hdf5::QuietErrors quiet;  // our own messages instead of HDF5's error stack, for this call only
  if (H5Fis_hdf5(path.c_str()) <= 0) throw UsageError("cannot read " + path + " as HDF5");
  const hdf5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw UsageError("cannot open " + path);
  Particles p;
  const auto xyz = read_doubles(file.get(), path, "/PartType0/Coordinates", 3, true);
  p.density = read_doubles(file.get(), path, "/PartType0/Density", 1, true);
  p.smoothing_length = read_doubles(file.get(), path, "/PartType0/SmoothingLength", 1, false);
  p.mass = read_doubles(file.get(), path, "/PartType0/Masses", 1, false);
  p.dimension = std::clamp(read_header<int>(file.get(), "Dimension", H5T_NATIVE_INT, 3), 1, 3);
  if (p.dimension == 1) throw UsageError(path + " is a 1D snapshot: nothing to project");
  const std::size_t n = xyz.size() / 3;
  if (p.density.size() != n || (!p.smoothing_length.empty() && p.smoothing_length.size() != n) ||
      (!p.mass.empty() && p.mass.size() != n)) {
    throw UsageError(path + ": the /PartType0 datasets differ in length");
  }
  p.position.resize(n);
  for (std::size_t k = 0; k < n; ++k) p.position[k] = {xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]};
  p.time = read_header<double>(file.get(), "Time", H5T_NATIVE_DOUBLE, 0.0);
  return p;
}

std::array<int, 2> plane_axes(int axis) {
  if (axis == 0) return {1, 2};
  if (axis == 1) return {0, 2};
  return {0, 1};
}

View fit_view(const Particles& p, int axis, int width, double extent) {
  View view;
  view.axis = axis;
  view.nx = std::max(width, 1);
  const auto [iu, iv] = plane_axes(axis);
  if (extent > 0) {
    const auto c = centre_of_mass(p);
    view.center = {c[static_cast<std::size_t>(iu)], c[static_cast<std::size_t>(iv)]};
    view.pixel = extent / view.nx;
    view.ny = view.nx;
    return view;
  }
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (const auto& x : p.position) {
    const double uv[2] = {x[static_cast<std::size_t>(iu)], x[static_cast<std::size_t>(iv)]};
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], uv[d]);
      hi[d] = std::max(hi[d], uv[d]);
    }
  }
  if (p.position.empty()) lo[0] = lo[1] = hi[0] = hi[1] = 0;
  const double pad = 3.0 * median(p.smoothing_length);
  double span[2] = {1.05 * (hi[0] - lo[0]), 1.05 * (hi[1] - lo[1])};
  const double largest = std::max({span[0], span[1], 1e-300});
  for (auto& s : span) s = (s > 1e-3 * largest ? s : largest) + 2 * pad;  // flat (2D) data: a square
  view.center = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])};
  view.pixel = span[0] / view.nx;
  view.ny = std::clamp(static_cast<int>(std::lround(span[1] / view.pixel)), 1, 4 * view.nx);
  return view;
}

Grid project(const Particles& p, const View& view, Projection projection, double slab) {
  if (projection == Projection::kColumn && p.mass.empty() && !p.position.empty()) {
    throw UsageError("the column projection needs particle masses (/PartType0/Masses)");
  }
  Grid g{view.nx, view.ny, std::vector<double>(static_cast<std::size_t>(view.nx) * view.ny, 0.0)};
  const auto [iu, iv] = plane_axes(view.axis);
  const auto iw = static_cast<std::size_t>(view.axis);
  const double wc = slab > 0 ? centre_of_mass(p)[iw] : 0;
  const double u0 = view.center[0] - 0.5 * view.nx * view.pixel;
  const double v_top = view.center[1] + 0.5 * view.ny * view.pixel;
  const double pixel_area = view.pixel * view.pixel;
  const auto cell = [&](int i, int j) -> double& { return g.value[static_cast<std::size_t>(j) * g.nx + i]; };
  const auto inside = [&](int i, int j) { return i >= 0 && j >= 0 && i < g.nx && j < g.ny; };

  for (std::size_t k = 0; k < p.position.size(); ++k) {
    const auto& x = p.position[k];
    if (slab > 0 && std::abs(x[iw] - wc) > 0.5 * slab) continue;
    const double fx = (x[static_cast<std::size_t>(iu)] - u0) / view.pixel;  // pixel units, centres at i + 0.5
    const double fy = (v_top - x[static_cast<std::size_t>(iv)]) / view.pixel;
    if (!std::isfinite(fx) || !std::isfinite(fy)) continue;
    const double h = p.smoothing_length.empty() ? 0.0 : p.smoothing_length[k] / view.pixel;  // pixels
    // Disc radius of the max projection, pixels: 0.75 of the spacing (a projected lattice leaves no holes).
    const double disc = !p.mass.empty() && p.density[k] > 0
                            ? 0.75 * std::pow(p.mass[k] / p.density[k], 1.0 / p.dimension) / view.pixel
                            : 0.5 * h;
    const auto i0 = static_cast<int>(std::floor(fx)), j0 = static_cast<int>(std::floor(fy));
    const double value = projection == Projection::kMax ? p.density[k] : p.mass[k] / pixel_area;
    const auto deposit = [&](int i, int j, double w) {
      if (!inside(i, j)) return;
      double& c = cell(i, j);
      c = projection == Projection::kMax ? std::max(c, value) : c + w * value;
    };
    const double reach = projection == Projection::kMax ? disc : 3.0 * h;
    if (!(reach >= 0.5) || (projection == Projection::kColumn && !(h >= 0.5))) {  // within a pixel: all in one
      deposit(i0, j0, 1.0);
      continue;
    }
    const int ia = std::max(static_cast<int>(std::floor(fx - reach)), 0);
    const int ib = std::min(static_cast<int>(std::floor(fx + reach)), g.nx - 1);
    const int ja = std::max(static_cast<int>(std::floor(fy - reach)), 0);
    const int jb = std::min(static_cast<int>(std::floor(fy + reach)), g.ny - 1);
    if (projection == Projection::kMax) {
      for (int j = ja; j <= jb; ++j) {
        for (int i = ia; i <= ib; ++i) {
          const double dx = i + 0.5 - fx, dy = j + 0.5 - fy;
          if (dx * dx + dy * dy <= disc * disc) deposit(i, j, 1.0);
        }
      }
      if (inside(i0, j0)) deposit(i0, j0, 1.0);
      continue;
    }
    // Column: Gaussian weights, normalised over the whole footprint (also the part off the image): by
    // the discrete sum for small kernels, by the integral pi h^2 (1 - e^-9) for large ones.
    const auto weight = [&](int i, int j) {
      const double dx = i + 0.5 - fx, dy = j + 0.5 - fy;
      const double q2 = (dx * dx + dy * dy) / (h * h);
      return q2 < 9.0 ? std::exp(-q2) : 0.0;
    };
    double norm = std::numbers::pi * h * h * (1.0 - std::exp(-9.0));
    if (h < 4.0) {
      norm = 0;
      const int r = static_cast<int>(std::ceil(reach)) + 1;
      for (int j = j0 - r; j <= j0 + r; ++j) {
        for (int i = i0 - r; i <= i0 + r; ++i) norm += weight(i, j);
      }
    }
    if (!(norm > 0)) {
      deposit(i0, j0, 1.0);
      continue;
    }
    for (int j = ja; j <= jb; ++j) {
      for (int i = ia; i <= ib; ++i) deposit(i, j, weight(i, j) / norm);
    }
  }
  return g;
}

std::vector<double> colorbar_ticks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0) || !(hi > lo)) return ticks;
  const double llo = std::log10(lo), lhi = std::log10(hi);
  const auto in_range = [&](double v) { return v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9); };
  if (lhi - llo >= 2) {
    const int every = std::max(1, static_cast<int>(std::ceil((lhi - llo) / 8)));
    for (int k = static_cast<int>(std::ceil(llo - 1e-9)); k <= static_cast<int>(std::floor(lhi + 1e-9)); ++k) {
      if (k % every == 0 && in_range(std::pow(10.0, k))) ticks.push_back(std::pow(10.0, k));
    }
    return ticks;
  }
  // A 1-2-5 step giving three to eight ticks.
  double step = std::pow(10.0, std::floor(std::log10(hi - lo)));
  for (const double m : {0.1, 0.2, 0.5, 1.0}) {
    if ((hi - lo) / (m * step) <= 8) {
      step *= m;
      break;
    }
  }
  for (double v = std::ceil(lo / step) * step; v <= hi * (1 + 1e-9); v += step) {
    if (v > 0 && in_range(v)) ticks.push_back(std::round(v / step) * step);
  }
  return ticks;
}

std::string tick_label(double v) {
  char buf[32];
  if (v != 0 && (std::abs(v) >= 1e4 || std::abs(v) < 1e-3)) {
    const int e = static_cast<int>(std::floor(std::log10(std::abs(v)) + 1e-9));
    std::snprintf(buf, sizeof buf, "%ge%d", std::round(v / std::pow(10.0, e) * 100) / 100, e);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

std::pair<double, std::string> scale_bar_length(double target) {
  if (!(target > 0) || !std::isfinite(target)) return {1.0, "1 m"};
  const double decade = std::pow(10.0, std::floor(std::log10(target)));
  const double mantissa = target / decade;
  const double nice = (mantissa >= 5 ? 5.0 : mantissa >= 2 ? 2.0 : 1.0) * decade;
  char buf[48];
  if (nice >= 1000) {
    std::snprintf(buf, sizeof buf, "%g km", nice / 1000);
  } else {
    std::snprintf(buf, sizeof buf, "%g m", nice);
  }
  return {nice, buf};
}

Image compose_image(const Grid& grid, const View& view, const RenderStyle& style) {
  constexpr int kMarginRight = 130, kMinHeight = 260;
  const Rgb white{255, 255, 255};
  const int scale = grid.nx >= 500 ? 2 : 1;  // text size
  Image image(grid.nx + kMarginRight, std::max(grid.ny, kMinHeight), Rgb{0, 0, 0});

  // Colour range, log scale.
  double vmax = 0, vmin_positive = std::numeric_limits<double>::infinity();
  for (const double v : grid.value) {
    if (v > 0 && std::isfinite(v)) {
      vmax = std::max(vmax, v);
      vmin_positive = std::min(vmin_positive, v);
    }
  }
  double lo = 1, hi = 10;
  if (style.range) {
    lo = (*style.range)[0];
    hi = (*style.range)[1];
  } else if (vmax > 0) {
    hi = vmax;
    lo = std::max(vmin_positive, vmax * (style.projection == Projection::kMax ? 1e-3 : 1e-4));
  }
  if (!(lo > 0)) lo = hi > 0 ? hi * 1e-3 : 1;
  if (!(hi > lo)) hi = lo * 10;
  const double llo = std::log10(lo), lhi = std::log10(hi);
  const auto t_of = [&](double v) { return (std::log10(v) - llo) / (lhi - llo); };

  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const double v = grid.at(i, j);
      if (v > 0) image.set(i, j, colormap(t_of(v), style.colormap));
    }
  }

  // Colour bar with ticks at decades (and 2, 5 times them over less than two decades).
  const int bar_x = grid.nx + 20, bar_w = 16, top = 22 + 2 * text_height(scale), bottom = image.height - 24;
  const int bar_h = std::max(bottom - top, 10);
  for (int y = 0; y < bar_h; ++y) {
    const Rgb c = colormap(1.0 - static_cast<double>(y) / (bar_h - 1), style.colormap);
    image.fill_rect(bar_x, top + y, bar_w, 1, c);
  }
  image.fill_rect(bar_x - 1, top - 1, bar_w + 2, 1, white);
  image.fill_rect(bar_x - 1, top + bar_h, bar_w + 2, 1, white);
  image.fill_rect(bar_x - 1, top - 1, 1, bar_h + 2, white);
  image.fill_rect(bar_x + bar_w, top - 1, 1, bar_h + 2, white);
  auto ticks = colorbar_ticks(lo, hi);
  int last_y = -1000;
  for (auto it = ticks.rbegin(); it != ticks.rend(); ++it) {  // from the top; labels never overlap
    const double v = *it;
    const int y = top + static_cast<int>(std::lround((1.0 - t_of(v)) * (bar_h - 1)));
    if (y - last_y < 2 * text_height(scale)) continue;
    last_y = y;
    image.fill_rect(bar_x + bar_w, y, 5, 1, white);
    draw_text(image, bar_x + bar_w + 8, y - text_height(scale) / 2, tick_label(v), white, scale);
  }
  const std::string unit = style.projection == Projection::kMax ? "kg/m^3" : "kg/m^2";
  const std::string what = style.projection == Projection::kMax ? "max rho" : "column";
  draw_text(image, bar_x - 6, 8, what, white, scale);
  draw_text(image, bar_x - 6, 12 + text_height(scale), unit, white, scale);

  // Scale bar (about a fifth of the width) and the time.
  const auto [length, label] = scale_bar_length(0.2 * grid.nx * view.pixel);
  const int px = std::max(static_cast<int>(std::lround(length / view.pixel)), 1);
  const int sy = grid.ny - 14;
  image.fill_rect(12, sy, px, 3, white);
  image.fill_rect(12, sy - 3, 1, 9, white);
  image.fill_rect(12 + px - 1, sy - 3, 1, 9, white);
  draw_text(image, 12, sy - 6 - text_height(scale), label, white, scale);
  char time[48];
  std::snprintf(time, sizeof time, "t = %.4g s", style.time);
  draw_text(image, 10, 10, time, white, scale);
  return image;
}

}  // namespace qdstar::client
