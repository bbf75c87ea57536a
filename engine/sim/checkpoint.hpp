// qdstar engine: a checkpoint as plain data, so that a run can stop and resume where it was. The
// engine fills and reads it; storage (server/storage/checkpoint_io) writes it to HDF5. Files are not
// touched here.
//
// Contents are named by the driver that wrote them (`driver`, e.g. "hydro/3", "collision/hydro"),
// so a checkpoint of one kind is never read as another. Units as in the fields they copy (SI).
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"

namespace qdstar::sim {

struct Checkpoint {
  std::string driver;                                       ///< who wrote it and its layout version
  std::map<std::string, std::vector<double>> arrays;        ///< per-particle (or per-clump) data
  std::map<std::string, std::vector<std::int64_t>> ints;    ///< integer arrays (ids, materials, flags)
  std::map<std::string, double> scalars;                    ///< loop state: t, dt_prev, energies, counters
  std::map<std::string, std::string> strings;               ///< e.g. the physics lines written so far
  std::vector<std::map<std::string, double>> history;       ///< Result::history samples so far
  std::vector<std::string> physics;                         ///< Result::physics lines so far
};

/// Copy every field of `p` into `cp` under `prefix` ("x0", "v1", "rho", ..., "id", "mat", "fixed").
template <int D>
void save_particles(const Particles<D>& p, const std::string& prefix, Checkpoint& cp) {
  auto put = [&](const std::string& name, const std::vector<double>& f) { cp.arrays[prefix + name] = f; };
  for (int k = 0; k < D; ++k) {
    const std::string s = std::to_string(k);
    put("x" + s, p.x[k]); put("v" + s, p.v[k]); put("a" + s, p.a[k]);
    put("grad_rho" + s, p.grad_rho[k]); put("grad_p" + s, p.grad_p[k]);
    for (int l = 0; l < D; ++l) put("grad_v" + s + std::to_string(l), p.grad_v[k][l]);
  }
  put("m", p.m); put("rho", p.rho); put("u", p.u); put("du", p.du); put("p", p.p); put("c", p.c);
  put("h", p.h); put("vsig", p.vsig); put("gamma", p.gamma);
  cp.ints[prefix + "id"].assign(p.id.begin(), p.id.end());
  cp.ints[prefix + "mat"].assign(p.mat.begin(), p.mat.end());
  cp.ints[prefix + "fixed"].assign(p.fixed.begin(), p.fixed.end());
}

/// The inverse of save_particles. Throws NumericalFailure naming the array when one is missing or
/// its length differs from the others (a damaged or foreign checkpoint).
template <int D>
Particles<D> restore_particles(const Checkpoint& cp, const std::string& prefix) {
  Particles<D> p;
  const auto m = cp.arrays.find(prefix + "m");
  if (m == cp.arrays.end()) throw NumericalFailure("checkpoint: no array " + prefix + "m");
  const std::size_t n = m->second.size();
  p.resize(n);
  auto get = [&](const std::string& name, std::vector<double>& f) {
    const auto it = cp.arrays.find(prefix + name);
    if (it == cp.arrays.end() || it->second.size() != n)
      throw NumericalFailure("checkpoint: array " + prefix + name + " missing or not of length " + std::to_string(n));
    f = it->second;
  };
  for (int k = 0; k < D; ++k) {
    const std::string s = std::to_string(k);
    get("x" + s, p.x[k]); get("v" + s, p.v[k]); get("a" + s, p.a[k]);
    get("grad_rho" + s, p.grad_rho[k]); get("grad_p" + s, p.grad_p[k]);
    for (int l = 0; l < D; ++l) get("grad_v" + s + std::to_string(l), p.grad_v[k][l]);
  }
  get("m", p.m); get("rho", p.rho); get("u", p.u); get("du", p.du); get("p", p.p); get("c", p.c);
  get("h", p.h); get("vsig", p.vsig); get("gamma", p.gamma);
  auto geti = [&](const std::string& name, auto& f) {
    const auto it = cp.ints.find(prefix + name);
    if (it == cp.ints.end() || it->second.size() != n)
      throw NumericalFailure("checkpoint: array " + prefix + name + " missing or not of length " + std::to_string(n));
    using T = typename std::decay_t<decltype(f)>::value_type;
    f.resize(n);
    for (std::size_t i = 0; i < n; ++i) f[i] = static_cast<T>(it->second[i]);
  };
  geti("id", p.id); geti("mat", p.mat); geti("fixed", p.fixed);
  return p;
}

/// A scalar of a checkpoint; throws NumericalFailure naming it when missing.
inline double checkpoint_scalar(const Checkpoint& cp, const std::string& name) {
  const auto it = cp.scalars.find(name);
  if (it == cp.scalars.end()) throw NumericalFailure("checkpoint: no scalar " + name);
  return it->second;
}

}  // namespace qdstar::sim
