// qdstar storage: snapshots as GADGET-2 flavoured HDF5 files plus one XDMF time series for ParaView.
//
// DIR/snapshot_NNNN.hdf5 (one per sim::Snapshot, numbered in the order received, 0 = initial state):
//   /Header     attributes NumPart_ThisFile[6], NumPart_Total[6], NumPart_Total_HighWord[6],
//               MassTable[6] (all 0: masses are per particle), Time (s), Redshift = 0,
//               BoxSize (m; the largest periodic length, or the particles' largest extent when the
//               box is open), NumFilesPerSnapshot = 1, Omega0 = OmegaLambda = 0, HubbleParam = 1,
//               Flag_Sfr/Cooling/StellarAge/Metals/Feedback/Entropy_ICs = 0, Flag_DoublePrecision = 1,
//               Dimension (1, 2, 3), BoxLengths[3] (periodic lengths, 0 where open, m).
//   /PartType0  one dataset per sim::Snapshot field, named and shaped as the field says (N, or
//               N x components; float64, uint64 or int32): the particle-field registry's snapshot
//               fields (engine/core/particles.hpp): Coordinates (N x 3, m), Velocities (N x 3, m/s),
//               Density (kg/m^3), Pressure (Pa), InternalEnergy (J/kg), Masses (kg),
//               SmoothingLength (m), ParticleIDs (uint64), MaterialIDs (int32). Unused components of
//               1D/2D vectors are 0. ParticleIDs (0..N-1) and MaterialIDs (0) are added when the
//               snapshot lacks them; Coordinates is required.
//   /Units      UnitLength_in_cm = 100, UnitMass_in_g = 1000, UnitVelocity_in_cm_per_s = 100,
//               UnitTime_in_s = 1 (the data are SI), and SWIFT's "Unit length in cgs (U_L)" names.
//   /Xdmf       VertexIndices (N, int64, 0..N-1): the Polyvertex connectivity ParaView needs.
//   /Provenance string attributes code, version, scene (canonical JSON of the scene).
// DIR/snapshots.xdmf lists every snapshot written so far as one temporal collection (grids inline,
// data referenced in the HDF5 files by relative name); it is rewritten after each snapshot.
// All files are written under a hidden temporary name and renamed when complete.
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/run.hpp"

namespace qdstar::storage {

struct Provenance {
  std::string code = "qdstar";
  std::string version;
  std::string scene_json;  ///< canonical JSON of the scene that produced the data
};

/// Write one snapshot file at `path` (atomically). Throws std::invalid_argument when the fields of
/// `s` disagree in length or Coordinates is missing, std::runtime_error (with the HDF5 error) on I/O
/// failure.
void write_snapshot_hdf5(const std::filesystem::path& path, const sim::Snapshot& s,
                         const Provenance& provenance);

/// One /PartType0 dataset as the XDMF names it.
struct XdmfField {
  std::string name;         ///< dataset name
  int components = 1;       ///< 1 Scalar, 3 Vector, 9 Tensor
  const char* type = "Float";  ///< XDMF NumberType: Float, UInt, Int
  int precision = 8;        ///< bytes
};

/// One entry of the XDMF time series.
struct XdmfEntry {
  std::string file;        ///< HDF5 file name relative to the .xdmf file
  double time = 0;         ///< s
  std::size_t particles = 0;
  std::vector<XdmfField> fields;  ///< its datasets (Coordinates is the geometry)
};

/// XDMF 3 text: a temporal collection of Polyvertex grids with the snapshot fields as node data
/// (Coordinates as the geometry).
std::string xdmf_time_series(const std::vector<XdmfEntry>& entries);

/// Numbered snapshots in one directory (which must exist) plus the XDMF sidecar.
class SnapshotWriter {
 public:
  /// `first_index` > 0 continues a series (a resumed job): files 0 .. first_index-1 already in `dir`
  /// stay in the XDMF list and the next snapshot gets number first_index.
  explicit SnapshotWriter(std::filesystem::path dir, Provenance provenance = {}, std::size_t first_index = 0);

  /// Write the next snapshot; returns its path. Throws as write_snapshot_hdf5.
  std::filesystem::path write(const sim::Snapshot& s);

  const std::vector<std::filesystem::path>& files() const { return files_; }
  std::filesystem::path xdmf_path() const { return dir_ / "snapshots.xdmf"; }

  /// File name of snapshot number `index`: snapshot_0000.hdf5, ...
  static std::string file_name(std::size_t index);

 private:
  std::filesystem::path dir_;
  Provenance provenance_;
  std::vector<std::filesystem::path> files_;
  std::vector<XdmfEntry> entries_;
};

}  // namespace qdstar::storage
