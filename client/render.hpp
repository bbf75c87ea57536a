// qdstar client: a density image of a snapshot file (GADGET-2 flavoured HDF5, as written by the server:
// server/storage/snapshot_writer.hpp), like the density maps of colliding bodies in the seed paper.
//
// Particles are splatted onto a pixel grid looking along one axis (z: the x-y plane, y: x-z, x: y-z):
//  - max:    the largest density along the line of sight (kg/m^3), each particle a disc of radius
//            0.75 (m/rho)^(1/d) (its spacing; d the snapshot's Dimension), or h/2 without masses;
//  - column: the column density (kg/m^2), each particle's mass spread with the Gaussian kernel of the
//            GSPH solver, exp(-(r/h)^2) cut at 3h, normalised on the pixels it covers (a particle
//            smaller than a pixel puts all its mass into one).
// An optional slab keeps the particles within W/2 of the centre of mass along the line of sight. The
// image is coloured on a log scale (inferno or viridis) with a colour bar, a scale bar and the time.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "image.hpp"

namespace qdstar::client {

struct Particles {
  std::vector<std::array<double, 3>> position;  ///< m
  std::vector<double> density;                  ///< kg/m^3
  std::vector<double> smoothing_length;         ///< m (empty when the file has none)
  std::vector<double> mass;                     ///< kg (empty when the file has none)
  double time = 0;                              ///< s (the header's Time)
  int dimension = 3;                            ///< the header's Dimension
};

/// Read /PartType0/{Coordinates, Density, SmoothingLength, Masses} and /Header Time, Dimension. Throws UsageError
/// naming the file and the dataset when the file cannot be read or lacks Coordinates or Density, and
/// for a 1D snapshot.
Particles read_snapshot(const std::string& path);

enum class Projection { kMax, kColumn };

/// What the image shows: a rectangle of the plane perpendicular to `axis`, in pixels.
struct View {
  int axis = 2;                    ///< line of sight: 0 x, 1 y, 2 z
  std::array<double, 2> center{};  ///< m, in the plane's (u, v) coordinates
  double pixel = 1;                ///< pixel size, m
  int nx = 1, ny = 1;              ///< pixels; row 0 is the top (largest v)
};
/// In-plane coordinate indices (u, v) for a line of sight along `axis`.
std::array<int, 2> plane_axes(int axis);
/// A view `width` pixels wide over the particles' extent (plus 5% and 3 median smoothing lengths),
/// or a square of `extent` m (when > 0) around their centre of mass.
View fit_view(const Particles& p, int axis, int width, double extent);

/// Per-pixel values (0: no particle), row-major from the top row.
struct Grid {
  int nx = 0, ny = 0;
  std::vector<double> value;
  double at(int i, int j) const { return value[static_cast<std::size_t>(j) * nx + i]; }
};
/// Splat the particles (those within slab/2 of the centre of mass along the axis, when slab > 0).
/// Throws UsageError for the column projection of a file without masses.
Grid project(const Particles& p, const View& view, Projection projection, double slab);

struct RenderStyle {
  Colormap colormap = Colormap::kInferno;
  std::optional<std::array<double, 2>> range;  ///< colour range; default: the top 3 (max) or 4 (column) decades
  Projection projection = Projection::kMax;
  double time = 0;  ///< s, printed in the corner
};
/// The map, a colour bar (with its unit) on the right and a scale bar at the bottom left.
Image compose_image(const Grid& grid, const View& view, const RenderStyle& style);

/// Colour-bar ticks in [lo, hi]: decades (every second, third, ... one when there are many), or 1-2-5
/// steps when the range spans less than two decades.
std::vector<double> colorbar_ticks(double lo, double hi);
/// "2000", "0.5", "1e7", "2.5e-3".
std::string tick_label(double v);

/// A "nice" length (1, 2 or 5 x 10^k m) near `target` m, and its label ("500 m", "20 km").
std::pair<double, std::string> scale_bar_length(double target);

}  // namespace qdstar::client
