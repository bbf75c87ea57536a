// qdstar storage: GADGET-2 flavoured HDF5 snapshots (HDF5 C API) and the XDMF time series.
// Layout and units: see snapshot_writer.hpp.
#include "storage/snapshot_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <variant>

#include "files/atomic_file.hpp"
#include "hdf5/handle.hpp"

namespace qdstar::storage {
namespace {

// ---- HDF5 plumbing: common/hdf5/handle.hpp -------------------------------------------------------

using hdf5::check;
using hdf5::Handle;

Handle scalar_space() { return {H5Screate(H5S_SCALAR), H5Sclose, "create scalar dataspace"}; }

Handle simple_space(std::initializer_list<hsize_t> dims) {
  const std::vector<hsize_t> d(dims);
  return {H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose, "create dataspace"};
}

Handle group(hid_t parent, const char* name) {
  return {H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
          std::string("create group ") + name};
}

void attribute(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* data, hsize_t n,
               bool scalar) {
  Handle space = scalar ? scalar_space() : simple_space({n});
  Handle attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              std::string("create attribute ") + name);
  check(H5Awrite(attr.get(), mem_type, data), std::string("write attribute ") + name);
  attr.close(std::string("close attribute ") + name);
}

void attr_double(hid_t obj, const char* name, double v) {
  attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, 1, true);
}
void attr_int(hid_t obj, const char* name, std::int32_t v) {
  attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v, 1, true);
}
template <std::size_t N>
void attr_doubles(hid_t obj, const char* name, const std::array<double, N>& v) {
  attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), N, false);
}
template <std::size_t N>
void attr_ints(hid_t obj, const char* name, const std::array<std::int32_t, N>& v) {
  attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, v.data(), N, false);
}
template <std::size_t N>
void attr_uints(hid_t obj, const char* name, const std::array<std::uint32_t, N>& v) {
  attribute(obj, name, H5T_STD_U32LE, H5T_NATIVE_UINT32, v.data(), N, false);
}

/// Variable-length UTF-8 string attribute (h5py reads it as str).
void attr_string(hid_t obj, const char* name, const std::string& v) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), "set string size");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set string charset");
  const char* p = v.c_str();
  attribute(obj, name, type.get(), type.get(), &p, 1, true);
}

void dataset(hid_t parent, const char* name, hid_t file_type, hid_t mem_type, const void* data, hsize_t rows,
             hsize_t cols) {
  Handle space = cols == 0 ? simple_space({rows}) : simple_space({rows, cols});
  Handle set(H5Dcreate2(parent, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
             std::string("create dataset ") + name);
  if (rows > 0) {
    check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write dataset ") + name);
  }
  set.close(std::string("close dataset ") + name);
}

// ---- snapshot checks -----------------------------------------------------------------------------

void expect_size(const char* field, std::size_t got, std::size_t want) {
  if (got != want) {
    throw std::invalid_argument("snapshot field " + std::string(field) + " has " + std::to_string(got) +
                                " values, expected " + std::to_string(want));
  }
}

/// BoxSize for GADGET readers: the largest periodic length, else the particles' largest extent.
double box_size(const sim::Snapshot& s, const std::vector<double>& x, std::size_t n) {
  double size = 0;
  for (double b : s.box) size = std::max(size, b);
  if (size > 0 || n == 0) return size;
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
      lo = std::min(lo, x[3 * i + static_cast<std::size_t>(k)]);
      hi = std::max(hi, x[3 * i + static_cast<std::size_t>(k)]);
    }
    size = std::max(size, hi - lo);
  }
  return size;
}

/// HDF5 file and memory types of a field's values.
std::pair<hid_t, hid_t> hdf5_types(const sim::SnapshotField::Values& v) {
  if (std::holds_alternative<std::vector<double>>(v)) return {H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE};
  if (std::holds_alternative<std::vector<std::uint64_t>>(v)) return {H5T_STD_U64LE, H5T_NATIVE_UINT64};
  return {H5T_STD_I32LE, H5T_NATIVE_INT32};
}

/// The fields of a snapshot as written: its own, then the GADGET datasets it lacks (ParticleIDs
/// 0..N-1, MaterialIDs 0).
struct Columns {
  std::size_t n = 0;
  std::vector<const sim::SnapshotField*> list;
  std::vector<sim::SnapshotField> defaults;
  const std::vector<double>* x = nullptr;  ///< Coordinates
};

Columns columns(const sim::Snapshot& s) {
  Columns c;
  c.n = s.particles();
  const auto* coordinates = s.find("Coordinates");
  if (!coordinates && c.n > 0) throw std::invalid_argument("snapshot has no field Coordinates");
  for (const auto& f : s.fields) {
    if (f.components < 1) throw std::invalid_argument("snapshot field " + f.name + " has no components");
    expect_size(f.name.c_str(), f.size(), static_cast<std::size_t>(f.components) * c.n);
    c.list.push_back(&f);
  }
  c.defaults.reserve(3);
  if (!coordinates) c.defaults.push_back({"Coordinates", "m", 3, std::vector<double>{}});
  if (!s.find("ParticleIDs")) {
    std::vector<std::uint64_t> ids(c.n);
    std::iota(ids.begin(), ids.end(), std::uint64_t{0});
    c.defaults.push_back({"ParticleIDs", "1", 1, std::move(ids)});
  }
  if (!s.find("MaterialIDs")) c.defaults.push_back({"MaterialIDs", "1", 1, std::vector<std::int32_t>(c.n, 0)});
  for (const auto& f : c.defaults) c.list.push_back(&f);
  for (const auto* f : c.list)
    if (f->name == "Coordinates") {
      c.x = std::get_if<std::vector<double>>(&f->values);
      if (!c.x || f->components != 3) throw std::invalid_argument("snapshot field Coordinates must be 3 doubles per particle");
    }
  return c;
}

/// The XDMF description of the columns.
std::vector<XdmfField> xdmf_fields(const Columns& c) {
  std::vector<XdmfField> out;
  for (const auto* f : c.list) {
    const bool dbl = std::holds_alternative<std::vector<double>>(f->values);
    const bool u64 = std::holds_alternative<std::vector<std::uint64_t>>(f->values);
    out.push_back({f->name, f->components, dbl ? "Float" : u64 ? "UInt" : "Int", dbl || u64 ? 8 : 4});
  }
  return out;
}

void write_contents(hid_t file, const sim::Snapshot& s, const Columns& c, const Provenance& prov) {
  const std::size_t n = c.n;
  const auto rows = static_cast<hsize_t>(n);
  {
    Handle h = group(file, "Header");
    const hid_t g = h.get();
    const auto low = static_cast<std::uint32_t>(static_cast<std::uint64_t>(n) & 0xffffffffu);
    const auto high = static_cast<std::uint32_t>(static_cast<std::uint64_t>(n) >> 32);
    attr_ints<6>(g, "NumPart_ThisFile", {static_cast<std::int32_t>(n), 0, 0, 0, 0, 0});
    attr_uints<6>(g, "NumPart_Total", {low, 0, 0, 0, 0, 0});
    attr_uints<6>(g, "NumPart_Total_HighWord", {high, 0, 0, 0, 0, 0});
    attr_doubles<6>(g, "MassTable", {0, 0, 0, 0, 0, 0});
    attr_double(g, "Time", s.time);
    attr_double(g, "Redshift", 0.0);
    attr_double(g, "BoxSize", box_size(s, *c.x, n));
    attr_int(g, "NumFilesPerSnapshot", 1);
    attr_double(g, "Omega0", 0.0);
    attr_double(g, "OmegaLambda", 0.0);
    attr_double(g, "HubbleParam", 1.0);
    for (const char* flag : {"Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback",
                             "Flag_Entropy_ICs"}) {
      attr_int(g, flag, 0);
    }
    attr_int(g, "Flag_DoublePrecision", 1);
    attr_int(g, "Dimension", s.dimension);
    std::array<double, 3> lengths{0, 0, 0};
    std::copy_n(s.box.begin(), std::min<std::size_t>(3, s.box.size()), lengths.begin());
    attr_doubles<3>(g, "BoxLengths", lengths);
    h.close("close /Header");
  }
  {
    Handle h = group(file, "PartType0");
    const hid_t g = h.get();
    for (const auto* f : c.list) {
      const auto [file_type, mem_type] = hdf5_types(f->values);
      const void* data = std::visit([](const auto& v) { return static_cast<const void*>(v.data()); }, f->values);
      dataset(g, f->name.c_str(), file_type, mem_type, data, rows, f->components == 1 ? 0 : static_cast<hsize_t>(f->components));
    }
    h.close("close /PartType0");
  }
  {
    Handle h = group(file, "Units");
    const hid_t g = h.get();
    // Data are SI: 1 m = 100 cm, 1 kg = 1000 g, 1 m/s = 100 cm/s.
    attr_double(g, "UnitLength_in_cm", 100.0);
    attr_double(g, "UnitMass_in_g", 1000.0);
    attr_double(g, "UnitVelocity_in_cm_per_s", 100.0);
    attr_double(g, "UnitTime_in_s", 1.0);
    attr_double(g, "Unit length in cgs (U_L)", 100.0);
    attr_double(g, "Unit mass in cgs (U_M)", 1000.0);
    attr_double(g, "Unit time in cgs (U_t)", 1.0);
    attr_double(g, "Unit current in cgs (U_I)", 1.0);
    attr_double(g, "Unit temperature in cgs (U_T)", 1.0);
    h.close("close /Units");
  }
  {
    Handle h = group(file, "Xdmf");
    std::vector<std::int64_t> idx(n);
    std::iota(idx.begin(), idx.end(), std::int64_t{0});
    dataset(h.get(), "VertexIndices", H5T_STD_I64LE, H5T_NATIVE_INT64, idx.data(), rows, 0);
    h.close("close /Xdmf");
  }
  {
    Handle h = group(file, "Provenance");
    attr_string(h.get(), "code", prov.code);
    attr_string(h.get(), "version", prov.version);
    attr_string(h.get(), "scene", prov.scene_json);
    h.close("close /Provenance");
  }
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// Write the snapshot file; returns its datasets for the XDMF.
std::vector<XdmfField> write_snapshot_file(const std::filesystem::path& path, const sim::Snapshot& s,
                                           const Provenance& provenance) {
  const Columns c = columns(s);
  const std::size_t n = c.n;
  if (s.box.size() > 3) expect_size("box", s.box.size(), 3);
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw std::invalid_argument("snapshot has " + std::to_string(n) + " particles, more than one file holds");
  }

  const auto tmp = files::temporary_path_for(path);
  hdf5::QuietErrors quiet;
  try {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "create " + tmp.string());
    write_contents(file.get(), s, c, provenance);
    file.close("close " + tmp.string());
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  files::commit_file(tmp, path);
  return xdmf_fields(c);
}

}  // namespace

void write_snapshot_hdf5(const std::filesystem::path& path, const sim::Snapshot& s, const Provenance& provenance) {
  write_snapshot_file(path, s, provenance);
}

std::string xdmf_time_series(const std::vector<XdmfEntry>& entries) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n"
       "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
       "<Xdmf Version=\"3.0\">\n"
       "  <Domain>\n"
       "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& e : entries) {
    const std::string n = std::to_string(e.particles);
    const auto item = [&](const std::string& dims, const char* type, int precision, const std::string& set) {
      std::ostringstream d;
      d << "          <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type << "\" Precision=\""
        << precision << "\" Format=\"HDF\">" << e.file << ":" << set << "</DataItem>\n";
      return d.str();
    };
    const auto attr = [&](const char* name, const char* kind, const std::string& dims, const char* type,
                          int precision, const std::string& set) {
      return std::string("        <Attribute Name=\"") + name + "\" AttributeType=\"" + kind +
             "\" Center=\"Node\">\n" + item(dims, type, precision, set) + "        </Attribute>\n";
    };
    x << "      <Grid Name=\"" << e.file << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << format_double(e.time) << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n"
      << item(n, "Int", 8, "/Xdmf/VertexIndices") << "        </Topology>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n"
      << item(n + " 3", "Float", 8, "/PartType0/Coordinates") << "        </Geometry>\n";
    for (const auto& f : e.fields) {
      if (f.name == "Coordinates") continue;
      const char* kind = f.components == 1 ? "Scalar" : f.components == 3 ? "Vector" : f.components == 9 ? "Tensor" : "Matrix";
      const std::string dims = f.components == 1 ? n : n + " " + std::to_string(f.components);
      x << attr(f.name.c_str(), kind, dims, f.type, f.precision, "/PartType0/" + f.name);
    }
    x << "      </Grid>\n";
  }
  x << "    </Grid>\n"
       "  </Domain>\n"
       "</Xdmf>\n";
  return x.str();
}

namespace {

/// Time (s) and particle count of a snapshot file written by write_snapshot_hdf5; false if unreadable.
bool read_header(const std::filesystem::path& path, double& time, std::size_t& n) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  bool ok = false;
  const hid_t g = H5Gopen2(f, "/Header", H5P_DEFAULT);
  if (g >= 0) {
    const hid_t at = H5Aopen(g, "Time", H5P_DEFAULT);
    const hid_t an = H5Aopen(g, "NumPart_ThisFile", H5P_DEFAULT);
    std::uint64_t counts[6] = {0, 0, 0, 0, 0, 0};
    if (at >= 0 && an >= 0 && H5Aread(at, H5T_NATIVE_DOUBLE, &time) >= 0 && H5Aread(an, H5T_NATIVE_UINT64, counts) >= 0) {
      n = static_cast<std::size_t>(counts[0]);
      ok = true;
    }
    if (at >= 0) H5Aclose(at);
    if (an >= 0) H5Aclose(an);
    H5Gclose(g);
  }
  H5Fclose(f);
  return ok;
}

}  // namespace

SnapshotWriter::SnapshotWriter(std::filesystem::path dir, Provenance provenance, std::size_t first_index)
    : dir_(std::move(dir)), provenance_(std::move(provenance)) {
  for (std::size_t i = 0; i < first_index; ++i) {
    const auto path = dir_ / file_name(i);
    double t = 0;
    std::size_t n = 0;
    files_.push_back(path);
    if (read_header(path, t, n)) entries_.push_back({file_name(i), t, n, {}});
  }
}

std::string SnapshotWriter::file_name(std::size_t index) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "snapshot_%04zu.hdf5", index);
  return buf;
}

std::filesystem::path SnapshotWriter::write(const sim::Snapshot& s) {
  const std::string name = file_name(files_.size());
  const auto path = dir_ / name;
  auto fields = write_snapshot_file(path, s, provenance_);
  files_.push_back(path);
  // Files of the run before a resume were written with the same fields.
  for (auto& e : entries_)
    if (e.fields.empty()) e.fields = fields;
  entries_.push_back({name, s.time, s.particles(), std::move(fields)});
  files::write_file_atomic(xdmf_path(), xdmf_time_series(entries_));
  return path;
}

}  // namespace qdstar::storage
