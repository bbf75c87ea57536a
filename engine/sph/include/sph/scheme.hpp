// qdstar engine: the hydro schemes as traits types, so that the code that runs a scheme asks the
// scheme instead of testing an enum. Each traits type names its density kernel, the support of its
// force kernel, its default h factor, whether it needs the gradient pass, and its force pass.
//   GsphScheme  Godunov SPH (docs/physics.md section 4, Godunov SPH), Gaussian or Wendland C2 kernels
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
#include "sph/gsph_kernel.hpp"
#include "sph/kernel.hpp"
#include "sph/sph_force.hpp"
#include "sph/step_set.hpp"

namespace qdstar::sph {

/// Every physics option of the hydro schemes (each scheme reads its own part).
struct HydroOptions {
  GsphOptions gsph;
  SphOptions sph;
};

/// External acceleration added to the hydro's (self-gravity), m/s^2; nullptr for none.
template <int D>
using ExtAcceleration = const std::array<std::vector<double>, D>*;

/// Godunov SPH with the kernel family F (sph/gsph_kernel.hpp: GaussianGsphKernel, WendlandC2GsphKernel).
template <template <int> class F>
struct GsphScheme {
  static constexpr const char* kName = "gsph";
  static constexpr const char* kKernelName = F<1>::kName;
  /// Density (and gradient) kernel: the truncated Gaussian of seed eq. 2 or the compact Wendland C2
  /// (docs/physics.md section 2, kernels).
  template <int D>
  using DensityKernel = typename F<D>::Density;
  /// Neighbour search support in units of h: the force kernel's (2.5 sqrt2 h for the Gaussian, whose
  /// density kernel reaches 3 h; 2 h for Wendland C2).
  static constexpr double kForceSupport = F<1>::kSupport;
  /// h = eta (m/rho)^(1/d): the Gaussian's 1 (seed); Wendland C2 as standard SPH's (about 125
  /// neighbours inside 2 h in 3D).
  static constexpr double default_eta(int dimension) {
    if (F<1>::kSupport > 3.0) return 1.0;
    return dimension == 1 ? 1.3 : dimension == 2 ? 1.45 : 1.55;
  }
  static bool needs_gradients(const HydroOptions& o) { return o.gsph.needs_gradients(); }
  template <int D>
  static void force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                    const eos::MaterialTable& mats, const HydroOptions& o, double dt, PairWorkspace<D>& ws,
                    ExtAcceleration<D> ext, const StepSet* set = nullptr) {
    gsph_force<D, F<D>>(p, dom, nl, mats, o.gsph, dt, ws, ext, set);
  }
  /// Individual time steps (sph/step_set.hpp) are supported.
  static constexpr bool kIndividualSteps = true;
};

struct SphScheme {
  static constexpr const char* kName = "sph";
  static constexpr const char* kKernelName = "Wendland C2";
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
                    const eos::MaterialTable& /*mats*/, const HydroOptions& o, double dt, PairWorkspace<D>& ws,
                    ExtAcceleration<D> ext, const StepSet* /*set*/ = nullptr) {
    sph_force<D>(p, dom, nl, o.sph, dt, ext, &ws);
  }
  /// Individual time steps are not supported (its second pass reads both particles' xdot*):
  /// scene validation and sim::Simulation refuse them.
  static constexpr bool kIndividualSteps = false;
};

/// The scheme of a run; std::visit it with a generic lambda to get the traits type.
using GsphGaussian = GsphScheme<GaussianGsphKernel>;
using GsphWendlandC2 = GsphScheme<WendlandC2GsphKernel>;
using Scheme = std::variant<GsphGaussian, GsphWendlandC2, SphScheme>;

}  // namespace qdstar::sph
