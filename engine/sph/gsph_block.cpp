// qdstar engine: the vectorised passes over one particle's GSPH pairs (gsph_block.hpp).
#include "sph/gsph_block.hpp"

#include <algorithm>
#include <array>

#include "sph/gsph_kernel.hpp"

namespace qdstar::sph::detail {
namespace {

/// One side of a pair as gsph_interface() and gsph_rates() read it: GsphSide's members without
/// their zero initialisers (which would cost a memset per pair in the vectorised loops).
struct Side {
  Vec<3> v;
  double m, rho, p, c, h, gamma;
  double tillotson;  ///< 1 for a Tillotson material, else 0 (a double: bool values stop vectorisation)
  Vec<3> grad_rho, grad_p;
  std::array<Vec<3>, 3> grad_v;
};

Side side_i(const GsphSide<3>& s) {
  Side o;
  o.v = s.v;
  o.m = s.m; o.rho = s.rho; o.p = s.p; o.c = s.c; o.h = s.h; o.gamma = s.gamma;
  o.tillotson = s.tillotson ? 1.0 : 0.0;
  o.grad_rho = s.grad_rho;
  o.grad_p = s.grad_p;
  o.grad_v = s.grad_v;
  return o;
}

/// Pair s's j side from the block's columns, as gsph_side() gathers it (gradients where Grad; left
/// unset otherwise, and then not read). The columns come as local pointers, so that the compiler
/// sees them invariant in the vectorised loops.
template <bool Grad>
[[gnu::always_inline]] inline Side side_of(std::size_t s, const double* v0, const double* v1, const double* v2,
                                           const double* m, const double* rho, const double* p, const double* c,
                                           const double* h, const double* gamma, const double* till,
                                           const GsphBlock& b) {
  Side j;
  j.v[0] = v0[s];
  j.v[1] = v1[s];
  j.v[2] = v2[s];
  j.m = m[s];
  j.rho = rho[s];
  j.p = p[s];
  j.c = c[s];
  j.h = h[s];
  j.gamma = gamma[s];
  j.tillotson = till[s];
  if constexpr (Grad)
    for (int k = 0; k < 3; ++k) {
      j.grad_rho[k] = b.grad_rho[k][s];
      j.grad_p[k] = b.grad_p[k][s];
      for (int l = 0; l < 3; ++l) j.grad_v[k][l] = b.grad_v[k][l][s];
    }
  return j;
}

/// The block's columns and the passes' scratch, as plain pointers.
struct Columns {
  const double *r0, *r1, *r2c, *rr, *v0, *v1, *v2, *m, *rho, *p, *c, *h, *gamma, *till;
  double *Lrho, *Lu, *Lp, *Lc, *Rrho, *Ru, *Rp, *Rc, *ds, *gwi, *gwj, *srho_i, *srho_j, *ps, *us, *gs;
  double *ai0, *ai1, *ai2, *si_s, *aj0, *aj1, *aj2, *sj_s, *vsig;
};

/// Pass 1 for pair s: the interface and its closed-form solution; gs < 0 marks a pair that needs an
/// iteration. (A loop body that is one call keeps the body's locals out of omp simd's per-lane
/// privatisation: they are the callee's, and live in registers once it is inlined.)
template <class K, bool Grad, bool Second>
[[gnu::always_inline]] inline void interface_pass(std::size_t s, const Side& si, const Columns& k, const GsphBlock& b,
                                                  const GsphOptions& opt, const PairSolver::Dispatch& pd, double dt) {
  const Side sj = side_of<Grad>(s, k.v0, k.v1, k.v2, k.m, k.rho, k.p, k.c, k.h, k.gamma, k.till, b);
  const Vec<3> r{k.r0[s], k.r1[s], k.r2c[s]};
  const GsphInterface f = gsph_interface<3, K>(si, sj, r, k.rr[s], k.gwi[s], k.gwj[s], dt, opt, Grad, Second);
  const PairSolver::ClosedForm cf = PairSolver::closed_form(f.L, f.R, sj.gamma, si.gamma, si.tillotson + sj.tillotson, pd);
  k.Lrho[s] = f.L.rho; k.Lu[s] = f.L.u; k.Lp[s] = f.L.p; k.Lc[s] = cf.cL;
  k.Rrho[s] = f.R.rho; k.Ru[s] = f.R.u; k.Rp[s] = f.R.p; k.Rc[s] = cf.cR;
  k.ds[s] = f.ds; k.srho_i[s] = f.srho_i; k.srho_j[s] = f.srho_j;
  k.ps[s] = cf.st.p;
  k.us[s] = cf.st.u;
  // An iteration (g < 0) only for a pair inside a kernel (gsph_pair() returns early for the others).
  k.gs[s] = f.gwi != 0.0 ? cf.g : (f.gwj != 0.0 ? cf.g : std::abs(cf.g));
}

/// Pass 3 for pair s: the rates; a pair outside both kernels adds nothing (as gsph_pair()'s
/// inactive result).
template <class K, Interpolation I>
[[gnu::always_inline]] inline void rates_pass(std::size_t s, const Side& si, const Columns& k, const GsphBlock& b) {
  const Side sj = side_of<false>(s, k.v0, k.v1, k.v2, k.m, k.rho, k.p, k.c, k.h, k.gamma, k.till, b);
  const Vec<3> r{k.r0[s], k.r1[s], k.r2c[s]};
  GsphInterface f;
  f.ds = k.ds[s]; f.gwi = k.gwi[s]; f.gwj = k.gwj[s]; f.srho_i = k.srho_i[s]; f.srho_j = k.srho_j[s];
  riemann::Star st;
  st.p = k.ps[s];
  st.u = k.us[s];
  const GsphPairRates<3> pr = gsph_rates<3, K, I>(si, sj, r, f, st);
  const double on = f.gwi != 0.0 ? 1.0 : (f.gwj != 0.0 ? 1.0 : 0.0);
  k.ai0[s] = on * pr.a_i[0];
  k.ai1[s] = on * pr.a_i[1];
  k.ai2[s] = on * pr.a_i[2];
  k.si_s[s] = on * pr.s_i;
  k.aj0[s] = on * pr.a_j[0];
  k.aj1[s] = on * pr.a_j[1];
  k.aj2[s] = on * pr.a_j[2];
  k.sj_s[s] = on * pr.s_j;
  k.vsig[s] = on * pr.vsig;
}

template <class K, Interpolation I, bool Grad, bool Second>
[[gnu::always_inline]] inline void run(const GsphSide<3>& side, const GsphBlock& b, const GsphOptions& options, double dt,
                                       GsphBlockSums& out) {
  const Side si = side_i(side);
  // Local copies: the compiler then knows that no store of the passes changes them.
  const GsphOptions opt = options;
  const std::size_t n = b.n;
  double* w = b.work;
  Columns k;
  k.r0 = b.r[0]; k.r1 = b.r[1]; k.r2c = b.r[2]; k.rr = b.r2;
  k.v0 = b.v[0]; k.v1 = b.v[1]; k.v2 = b.v[2]; k.m = b.m; k.rho = b.rho;
  k.p = b.p; k.c = b.c; k.h = b.h; k.gamma = b.gamma; k.till = b.tillotson;
  double** scratch[] = {&k.Lrho, &k.Lu, &k.Lp, &k.Lc, &k.Rrho, &k.Ru, &k.Rp, &k.Rc,
                        &k.ds, &k.gwi, &k.gwj, &k.srho_i, &k.srho_j, &k.ps, &k.us, &k.gs};
  for (std::size_t q = 0; q < GsphBlock::kWork; ++q) *scratch[q] = w + q * n;
  // The contributions to i reuse the reconstructed-state scratch (pass 3 reads only ds .. gs).
  k.ai0 = w; k.ai1 = w + n; k.ai2 = w + 2 * n; k.si_s = w + 3 * n;
  k.aj0 = b.a_j[0]; k.aj1 = b.a_j[1]; k.aj2 = b.a_j[2]; k.sj_s = b.s_j; k.vsig = b.vsig;
  const Columns& col = k;
  // 0: the kernel gradients, a loop of their own (the Gaussian's exp_arith works on 64-bit integers,
  // which in the same loop as the interfaces' selects stops GCC 12 vectorising it).
  {
    const double *rr = k.rr, *hj = k.h;
    double *gi = k.gwi, *gj = k.gwj;
    const double hi = si.h;
#pragma omp simd
    for (std::size_t s = 0; s < n; ++s) {
      gi[s] = K::force_dw_over_r_arith(rr[s], hi);
      gj[s] = K::force_dw_over_r_arith(rr[s], hj[s]);
    }
  }
  // 1: the interfaces and the closed-form solutions.
  const PairSolver::Dispatch pd = opt.solver.dispatch();
#pragma omp simd
  for (std::size_t s = 0; s < n; ++s) interface_pass<K, Grad, Second>(s, si, col, b, opt, pd, dt);
  // 2: the iterative solves (exact or van Leer), one by one.
  for (std::size_t s = 0; s < n; ++s) {
    if (!(k.gs[s] < 0)) continue;
    const riemann::State L{k.Lrho[s], k.Lu[s], k.Lp[s], k.Lc[s]}, R{k.Rrho[s], k.Ru[s], k.Rp[s], k.Rc[s]};
    const riemann::Star st = opt.solver.iterate(L, R, -k.gs[s], si.tillotson + k.till[s] != 0.0);
    k.ps[s] = st.p;
    k.us[s] = st.u;
  }
  // 3: the rates.
#pragma omp simd
  for (std::size_t s = 0; s < n; ++s) rates_pass<K, I>(s, si, col, b);
  const double *ai0 = k.ai0, *ai1 = k.ai1, *ai2 = k.ai2, *si_s = k.si_s;
  double ax = 0, ay = 0, az = 0, S = 0, vmax = 0;
  const double* vs = b.vsig;
#pragma omp simd reduction(+ : ax, ay, az, S) reduction(max : vmax)
  for (std::size_t s = 0; s < n; ++s) {
    ax += ai0[s];
    ay += ai1[s];
    az += ai2[s];
    S += si_s[s];
    vmax = std::max(vmax, vs[s]);
  }
  out.a[0] = ax;
  out.a[1] = ay;
  out.a[2] = az;
  out.s = S;
  out.vsig = vmax;
}

template <class K>
[[gnu::always_inline]] inline void dispatch(const GsphSide<3>& si, const GsphBlock& b, const GsphOptions& opt, double dt,
                                            GsphBlockSums& out) {
  const bool second = opt.order >= 2;
  switch (opt.interpolation) {
    case Interpolation::kPoint:
      return second ? run<K, Interpolation::kPoint, true, true>(si, b, opt, dt, out)
                    : run<K, Interpolation::kPoint, false, false>(si, b, opt, dt, out);
    case Interpolation::kCubic:
      return second ? run<K, Interpolation::kCubic, true, true>(si, b, opt, dt, out)
                    : run<K, Interpolation::kCubic, true, false>(si, b, opt, dt, out);
    case Interpolation::kLinear: break;
  }
  return second ? run<K, Interpolation::kLinear, true, true>(si, b, opt, dt, out)
                : run<K, Interpolation::kLinear, false, false>(si, b, opt, dt, out);
}

}  // namespace

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void gsph_block(KernelFamily family, const GsphSide<3>& si, const GsphBlock& b, const GsphOptions& opt, double dt,
                GsphBlockSums& out) {
  if (family == KernelFamily::kGaussian) return dispatch<GaussianGsphKernel<3>>(si, b, opt, dt, out);
  return dispatch<WendlandC2GsphKernel<3>>(si, b, opt, dt, out);
}

}  // namespace qdstar::sph::detail
