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
#include <type_traits>
#include <utility>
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

/// Copy every checkpoint field of the registry (Particles::for_each_field) into `cp` under `prefix`:
/// doubles to `arrays`, integers to `ints`, one array per component ("x0", "grad_v01", "rho", "id").
template <int D, template <int> class X>
void save_particles(const Particles<D, X>& p, const std::string& prefix, Checkpoint& cp) {
  for_each_field(p, [&](const FieldInfo& f, const auto& member) {
    if (!in_checkpoint(f.where)) return;
    for_each_component(member, [&](const Component& c, const auto& a) {
      if (f.optional && a.empty()) return;  // not held by this run
      const std::string name = prefix + f.name + c.suffix();
      if constexpr (std::is_same_v<typename std::decay_t<decltype(a)>::value_type, double>) cp.arrays[name] = a;
      else cp.ints[name].assign(a.begin(), a.end());
    });
  });
}

/// The inverse of save_particles. Throws NumericalFailure naming the array when one is missing or
/// its length differs from the others (a damaged or foreign checkpoint).
template <int D, template <int> class X = NoExtraFields>
Particles<D, X> restore_particles(const Checkpoint& cp, const std::string& prefix) {
  Particles<D, X> p;
  const auto m = cp.arrays.find(prefix + "m");
  if (m == cp.arrays.end()) throw NumericalFailure("checkpoint: no array " + prefix + "m");
  const std::size_t n = m->second.size();
  p.resize(n);
  auto missing = [&](const std::string& name) {
    return NumericalFailure("checkpoint: array " + name + " missing or not of length " + std::to_string(n));
  };
  for_each_field(p, [&](const FieldInfo& f, auto& member) {
    if (!in_checkpoint(f.where)) return;
    for_each_component(member, [&](const Component& c, auto& a) {
      const std::string name = prefix + f.name + c.suffix();
      using T = typename std::decay_t<decltype(a)>::value_type;
      if constexpr (std::is_same_v<T, double>) {
        const auto it = cp.arrays.find(name);
        if (it == cp.arrays.end() && f.optional) return;  // not held by the run that wrote it: empty
        if (it == cp.arrays.end() || it->second.size() != n) throw missing(name);
        a = it->second;
      } else {
        const auto it = cp.ints.find(name);
        if (it == cp.ints.end() || it->second.size() != n) throw missing(name);
        for (std::size_t i = 0; i < n; ++i) a[i] = static_cast<T>(it->second[i]);
      }
    });
  });
  return p;
}

/// A scalar of a checkpoint; throws NumericalFailure naming it when missing.
inline double checkpoint_scalar(const Checkpoint& cp, const std::string& name) {
  const auto it = cp.scalars.find(name);
  if (it == cp.scalars.end()) throw NumericalFailure("checkpoint: no scalar " + name);
  return it->second;
}

// ---- typed state ------------------------------------------------------------------------------
// A driver's loop state as a struct, saved and restored by name instead of by hand-kept lists:
//
//   struct LoopState {
//     double t = 0;                 ///< s
//     std::int64_t steps = 0;
//     std::vector<double> soft;     ///< m
//     template <class S, class V>   // S = LoopState or const LoopState
//     static void visit(S& s, V&& v) { v("t", s.t); v("steps", s.steps); v("soft", s.soft); }
//   };
//   save_state(cp, "hydro.", state);     // scalars["hydro.t"], scalars["hydro.steps"], arrays["hydro.soft"]
//   restore_state(cp, "hydro.", state);  // throws NumericalFailure naming what is missing
//
// Members: double and integers (bool included) go to Checkpoint::scalars (integers through double, so
// exact below 2^53), std::string to strings, std::vector<double> to arrays. A class whose visit() is
// private declares `friend struct StateAccess;`.

struct StateAccess {
  template <class S, class V>
  static void visit(S& s, V&& v) {
    std::remove_const_t<S>::visit(s, std::forward<V>(v));
  }
};

/// Every member `S::visit` names, into `cp` under `prefix`.
template <class S>
void save_state(Checkpoint& cp, const std::string& prefix, const S& s) {
  StateAccess::visit(s, [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, std::string>) cp.strings[prefix + name] = value;
    else if constexpr (std::is_same_v<T, std::vector<double>>) cp.arrays[prefix + name] = value;
    else cp.scalars[prefix + name] = static_cast<double>(value);
  });
}

/// The inverse of save_state; throws NumericalFailure naming the first entry missing.
template <class S>
void restore_state(const Checkpoint& cp, const std::string& prefix, S& s) {
  StateAccess::visit(s, [&](const char* name, auto& value) {
    using T = std::decay_t<decltype(value)>;
    const std::string key = prefix + name;
    if constexpr (std::is_same_v<T, std::string>) {
      const auto it = cp.strings.find(key);
      if (it == cp.strings.end()) throw NumericalFailure("checkpoint: no string " + key);
      value = it->second;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      const auto it = cp.arrays.find(key);
      if (it == cp.arrays.end()) throw NumericalFailure("checkpoint: no array " + key);
      value = it->second;
    } else {
      value = static_cast<T>(checkpoint_scalar(cp, key));
    }
  });
}

}  // namespace qdstar::sim
