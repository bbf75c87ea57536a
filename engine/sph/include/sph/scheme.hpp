// qdstar engine: the hydro schemes as traits types, so that the code that runs a scheme asks the
// scheme instead of testing an enum. Each traits type names its density kernel, the support of its
// force kernel, its default h factor, whether it needs the gradient pass, and its force pass.
//   GsphScheme  Godunov SPH (docs/physics.md section 4, Godunov SPH), Gaussian kernels
//   SphScheme   standard SPH with a switched Monaghan viscosity and artificial conductivity (docs/physics.md
//               section 5, standard SPH), Wendland C2 kernel
// scene/hydro_options.hpp maps the scene's choice onto a Scheme, once.
#pragma once
#include <array>
#include <numbers>
#include <variant>
#include <vector>

#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/density.hpp"
#include "sph/gradient.hpp"
#include "sph/gsph_force.hpp"
#include "sph/kernel.hpp"
#include "sph/sph_force.hpp"

namespace qdstar::sph {

/// Every physics option of the hydro schemes (each scheme reads its own part).
struct HydroOptions {
  GsphOptions gsph;
  SphOptions sph;
};

/// External acceleration added to the hydro's (self-gravity), m/s^2; nullptr for none.
template <int D>
using ExtAcceleration = const std::array<std::vector<double>, D>*;

struct GsphScheme {
  static constexpr const char* kName = "gsph";
  /// Density (and gradient) kernel: the truncated Gaussian of seed eq. 2 (docs/physics.md section 2,
  /// kernels).
  template <int D>
  using DensityKernel = GaussianKernel<D>;
  /// Neighbour search support in units of h: the force kernel reaches 2.5 sqrt2 h (and the density
  /// kernel 3 h).
  static constexpr double kForceSupport = GaussianForceKernel<1>::kCut * std::numbers::sqrt2;
  /// h = eta (m/rho)^(1/d).
  static constexpr double default_eta(int /*dimension*/) { return 1.0; }
  static bool needs_gradients(const HydroOptions& o) { return o.gsph.needs_gradients(); }
  template <int D>
  static void force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                    const eos::MaterialTable& mats, const HydroOptions& o, double dt, PairWorkspace<D>& ws,
                    ExtAcceleration<D> ext) {
    gsph_force<D>(p, dom, nl, mats, o.gsph, dt, ws, ext);
  }
};

struct SphScheme {
  static constexpr const char* kName = "sph";
  /// Density kernel: Wendland C2 (docs/physics.md section 2, kernels).
  template <int D>
  using DensityKernel = WendlandC2Kernel<D>;
  /// Neighbour search support in units of h: the Wendland C2 kernel's 2 h.
  static constexpr double kForceSupport = WendlandC2Kernel<1>::kSupport;
  /// h = eta (m/rho)^(1/d): about 3.5 (1D), 2.9 (2D), 3.1 (3D) spacings inside the support. 1D: 1.75
  /// is a minimum of the Wendland C2 density bias on a lattice (6e-4 against 2.5e-3 at eta = 1.3;
  /// docs/physics.md section 5, standard SPH).
  static constexpr double default_eta(int dimension) {
    return dimension == 1 ? 1.75 : dimension == 2 ? 1.45 : 1.55;
  }
  static bool needs_gradients(const HydroOptions& /*o*/) { return false; }
  template <int D>
  static void force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                    const eos::MaterialTable& /*mats*/, const HydroOptions& o, double dt, PairWorkspace<D>& /*ws*/,
                    ExtAcceleration<D> ext) {
    sph_force<D>(p, dom, nl, o.sph, dt, ext);
  }
};

/// The scheme of a run; std::visit it with a generic lambda to get the traits type.
using Scheme = std::variant<GsphScheme, SphScheme>;

}  // namespace qdstar::sph
