// qdstar storage: a sim::Checkpoint as one HDF5 file (HDF5 C API), bit for bit.
//
// Layout (every double is IEEE float64 little-endian, copied without conversion, so every bit
// pattern, -0.0, denormals, infinities and NaN payloads included, comes back unchanged):
//   /             attributes format = "qdstar-checkpoint", layout = 1 (int32), driver (string)
//   /arrays/KEY   float64 [n], one dataset per Checkpoint::arrays entry
//   /ints/KEY     int64 [n], one dataset per Checkpoint::ints entry
//   /scalars      names (string [n]) and values (float64 [n]), the same order
//   /strings      names (string [n]) and values (string [n]), the same order
//   /history      columns (string [K], the union of the samples' keys, sorted), values (float64
//                 [N x K], NaN where a sample lacks the key) and present (uint8 [N x K], 1 where it
//                 has it): a sample gets back exactly the keys it had
//   /physics      string [n], Checkpoint::physics in order
//   /Provenance   string attributes code, version, scene (as snapshot files)
// Strings are variable-length UTF-8. KEY, and every name in names/columns, is the map key with
// '%', '/', control bytes, bytes >= 0x80 and a leading '.' written as %XX (hex), and the empty key
// written as "%": reversible, and plain identifiers ("x0", "sim.rho", "clumps.m") are unchanged.
// Empty maps and vectors are written as empty groups or zero-length datasets and read back empty.
#pragma once
#include <filesystem>

#include "sim/checkpoint.hpp"
#include "storage/snapshot_writer.hpp"

namespace qdstar::storage {

/// Write `cp` to `path` atomically: a hidden temporary file in the same directory, flushed and
/// fsync'ed, then renamed over `path` (and the directory fsync'ed). A crash at any moment leaves
/// the old file or the new one under `path`, never a partial one. Throws std::invalid_argument
/// naming the entry when a string value contains a NUL byte (HDF5 strings cannot hold one),
/// std::runtime_error naming the file (with the HDF5 or system error) on I/O failure; the old file
/// is then untouched and the temporary removed.
void write_checkpoint_hdf5(const std::filesystem::path& path, const sim::Checkpoint& cp, const Provenance& prov);

/// Read a file written by write_checkpoint_hdf5. Throws std::runtime_error naming the file and what
/// is wrong (missing, not HDF5, not a qdstar checkpoint, a newer layout, a damaged dataset).
sim::Checkpoint read_checkpoint_hdf5(const std::filesystem::path& path);

}  // namespace qdstar::storage
