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

}  // namespace qdstar::sim
