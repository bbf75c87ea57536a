// Tests for server/storage: HDF5 snapshots written, then read back with the HDF5 C API.
#include "storage/snapshot_writer.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "files/atomic_file.hpp"

namespace qdstar::storage {
namespace {

namespace fs = std::filesystem;

/// A fresh directory under the test's temporary folder, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("qdstar_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

/// The values of field `name` of `s` (which must exist, with values of type T).
template <class T = double>
std::vector<T>& field(sim::Snapshot& s, const char* name) {
  sim::SnapshotField* f = s.find(name);
  if (f == nullptr) throw std::out_of_range(name);
  return std::get<std::vector<T>>(f->values);
}
template <class T = double>
const std::vector<T>& field(const sim::Snapshot& s, const char* name) {
  return s.values<T>(name);
}

/// A snapshot with the fields the engine writes (engine/core/particles.hpp's registry).
sim::Snapshot make_snapshot(std::size_t n, double time) {
  sim::Snapshot s;
  s.time = time;
  s.dimension = 2;
  std::vector<double> x, v, m, rho, p, u, h;
  std::vector<std::uint64_t> id;
  std::vector<std::int32_t> material;
  for (std::size_t i = 0; i < n; ++i) {
    const double k = static_cast<double>(i);
    x.insert(x.end(), {0.1 * k, 0.2 * k, 0.0});
    v.insert(v.end(), {-k, 2.0 * k, 0.0});
    m.push_back(1.0 + k);
    rho.push_back(10.0 + k);
    p.push_back(100.0 + k);
    u.push_back(1000.0 + k);
    h.push_back(0.01 * (k + 1));
    id.push_back(7 + i);
    material.push_back(static_cast<std::int32_t>(i % 2));
  }
  s.add<double>("Coordinates", "m", 3) = x;
  s.add<double>("Velocities", "m/s", 3) = v;
  s.add<double>("Density", "kg/m^3", 1) = rho;
  s.add<double>("Pressure", "Pa", 1) = p;
  s.add<double>("InternalEnergy", "J/kg", 1) = u;
  s.add<double>("Masses", "kg", 1) = m;
  s.add<double>("SmoothingLength", "m", 1) = h;
  s.add<std::uint64_t>("ParticleIDs", "1", 1) = id;
  s.add<std::int32_t>("MaterialIDs", "1", 1) = material;
  s.box = {1.0, 2.0, 0.0};
  return s;
}

struct H5File {
  explicit H5File(const fs::path& p) : id(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
  hid_t id;
};

std::vector<hsize_t> dataset_shape(hid_t file, const char* name) {
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  if (d < 0) return {};
  const hid_t sp = H5Dget_space(d);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  H5Sclose(sp);
  H5Dclose(d);
  return dims;
}

template <typename T>
std::vector<T> read_dataset(hid_t file, const char* name, hid_t mem_type, std::size_t count) {
  std::vector<T> out(count);
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  if (d < 0) return {};
  if (count > 0) {
    EXPECT_GE(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), 0) << name;
  }
  H5Dclose(d);
  return out;
}

template <typename T>
std::vector<T> read_attribute(hid_t file, const char* object, const char* name, hid_t mem_type) {
  const hid_t a = H5Aopen_by_name(file, object, name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << object << " " << name;
  if (a < 0) return {};
  const hid_t sp = H5Aget_space(a);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  H5Sclose(sp);
  std::vector<T> out(n);
  EXPECT_GE(H5Aread(a, mem_type, out.data()), 0) << name;
  H5Aclose(a);
  return out;
}

bool attribute_is_scalar(hid_t file, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(file, object, name, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return false;
  const hid_t sp = H5Aget_space(a);
  const bool scalar = H5Sget_simple_extent_type(sp) == H5S_SCALAR;
  H5Sclose(sp);
  H5Aclose(a);
  return scalar;
}

std::string read_string_attribute(hid_t file, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(file, object, name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  if (a < 0) return {};
  const hid_t type = H5Aget_type(a);
  EXPECT_TRUE(H5Tis_variable_str(type) > 0);
  char* value = nullptr;
  EXPECT_GE(H5Aread(a, type, &value), 0);
  std::string out = value != nullptr ? value : "";
  H5free_memory(value);
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SnapshotWriter, RoundTripDatasetsShapesAndValues) {
  TempDir dir;
  const auto s = make_snapshot(5, 0.125);
  const auto path = dir.path() / "snap.hdf5";
  write_snapshot_hdf5(path, s, {"qdstar", "9.9", R"({"noh":{}})"});
  ASSERT_TRUE(fs::exists(path));
  // No temporary file is left behind.
  EXPECT_FALSE(fs::exists(files::temporary_path_for(path)));

  H5File f(path);
  ASSERT_GE(f.id, 0);
  EXPECT_EQ(dataset_shape(f.id, "/PartType0/Coordinates"), (std::vector<hsize_t>{5, 3}));
  EXPECT_EQ(dataset_shape(f.id, "/PartType0/Velocities"), (std::vector<hsize_t>{5, 3}));
  for (const char* name : {"/PartType0/Density", "/PartType0/Pressure", "/PartType0/InternalEnergy",
                           "/PartType0/Masses", "/PartType0/SmoothingLength", "/PartType0/ParticleIDs",
                           "/PartType0/MaterialIDs", "/Xdmf/VertexIndices"}) {
    EXPECT_EQ(dataset_shape(f.id, name), (std::vector<hsize_t>{5})) << name;
  }
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/Coordinates", H5T_NATIVE_DOUBLE, 15), field(s, "Coordinates"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/Velocities", H5T_NATIVE_DOUBLE, 15), field(s, "Velocities"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/Density", H5T_NATIVE_DOUBLE, 5), field(s, "Density"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/Pressure", H5T_NATIVE_DOUBLE, 5), field(s, "Pressure"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/InternalEnergy", H5T_NATIVE_DOUBLE, 5), field(s, "InternalEnergy"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/Masses", H5T_NATIVE_DOUBLE, 5), field(s, "Masses"));
  EXPECT_EQ(read_dataset<double>(f.id, "/PartType0/SmoothingLength", H5T_NATIVE_DOUBLE, 5), field(s, "SmoothingLength"));
  EXPECT_EQ(read_dataset<std::uint64_t>(f.id, "/PartType0/ParticleIDs", H5T_NATIVE_UINT64, 5), field<std::uint64_t>(s, "ParticleIDs"));
  EXPECT_EQ(read_dataset<std::int32_t>(f.id, "/PartType0/MaterialIDs", H5T_NATIVE_INT32, 5), field<std::int32_t>(s, "MaterialIDs"));
  EXPECT_EQ(read_dataset<std::int64_t>(f.id, "/Xdmf/VertexIndices", H5T_NATIVE_INT64, 5),
            (std::vector<std::int64_t>{0, 1, 2, 3, 4}));

  // Stored types: ParticleIDs are unsigned 64-bit, MaterialIDs signed 32-bit, fields double.
  const auto stored = [&](const char* name) {
    const hid_t d = H5Dopen2(f.id, name, H5P_DEFAULT);
    const hid_t t = H5Dget_type(d);
    const auto info = std::make_pair(H5Tget_class(t), std::make_pair(H5Tget_size(t), H5Tget_sign(t)));
    H5Tclose(t);
    H5Dclose(d);
    return info;
  };
  EXPECT_EQ(stored("/PartType0/ParticleIDs"), std::make_pair(H5T_INTEGER, std::make_pair(std::size_t{8}, H5T_SGN_NONE)));
  EXPECT_EQ(stored("/PartType0/MaterialIDs"), std::make_pair(H5T_INTEGER, std::make_pair(std::size_t{4}, H5T_SGN_2)));
  EXPECT_EQ(stored("/PartType0/Density").first, H5T_FLOAT);
  EXPECT_EQ(stored("/PartType0/Density").second.first, std::size_t{8});
}

TEST(SnapshotWriter, GadgetHeaderAndUnits) {
  TempDir dir;
  const auto path = dir.path() / "snap.hdf5";
  write_snapshot_hdf5(path, make_snapshot(4, 0.5), {"qdstar", "1.2.3", "{}"});
  H5File f(path);
  ASSERT_GE(f.id, 0);
  using I = std::vector<std::int32_t>;
  using U = std::vector<std::uint32_t>;
  using D = std::vector<double>;
  EXPECT_EQ(read_attribute<std::int32_t>(f.id, "/Header", "NumPart_ThisFile", H5T_NATIVE_INT32), (I{4, 0, 0, 0, 0, 0}));
  EXPECT_EQ(read_attribute<std::uint32_t>(f.id, "/Header", "NumPart_Total", H5T_NATIVE_UINT32), (U{4, 0, 0, 0, 0, 0}));
  EXPECT_EQ(read_attribute<std::uint32_t>(f.id, "/Header", "NumPart_Total_HighWord", H5T_NATIVE_UINT32), (U(6, 0)));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "MassTable", H5T_NATIVE_DOUBLE), (D(6, 0.0)));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "Time", H5T_NATIVE_DOUBLE), (D{0.5}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "Redshift", H5T_NATIVE_DOUBLE), (D{0.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "BoxSize", H5T_NATIVE_DOUBLE), (D{2.0}));
  EXPECT_TRUE(attribute_is_scalar(f.id, "/Header", "BoxSize"));
  EXPECT_TRUE(attribute_is_scalar(f.id, "/Header", "Time"));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "BoxLengths", H5T_NATIVE_DOUBLE), (D{1.0, 2.0, 0.0}));
  EXPECT_EQ(read_attribute<std::int32_t>(f.id, "/Header", "NumFilesPerSnapshot", H5T_NATIVE_INT32), (I{1}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "Omega0", H5T_NATIVE_DOUBLE), (D{0.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "OmegaLambda", H5T_NATIVE_DOUBLE), (D{0.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Header", "HubbleParam", H5T_NATIVE_DOUBLE), (D{1.0}));
  EXPECT_EQ(read_attribute<std::int32_t>(f.id, "/Header", "Flag_Entropy_ICs", H5T_NATIVE_INT32), (I{0}));
  EXPECT_EQ(read_attribute<std::int32_t>(f.id, "/Header", "Flag_DoublePrecision", H5T_NATIVE_INT32), (I{1}));
  EXPECT_EQ(read_attribute<std::int32_t>(f.id, "/Header", "Dimension", H5T_NATIVE_INT32), (I{2}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Units", "UnitLength_in_cm", H5T_NATIVE_DOUBLE), (D{100.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Units", "UnitMass_in_g", H5T_NATIVE_DOUBLE), (D{1000.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Units", "UnitVelocity_in_cm_per_s", H5T_NATIVE_DOUBLE), (D{100.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Units", "UnitTime_in_s", H5T_NATIVE_DOUBLE), (D{1.0}));
  EXPECT_EQ(read_attribute<double>(f.id, "/Units", "Unit length in cgs (U_L)", H5T_NATIVE_DOUBLE), (D{100.0}));
  EXPECT_EQ(read_string_attribute(f.id, "/Provenance", "version"), "1.2.3");
  EXPECT_EQ(read_string_attribute(f.id, "/Provenance", "scene"), "{}");
}

TEST(SnapshotWriter, OpenBoxUsesParticleExtentAndDefaultIds) {
  TempDir dir;
  auto s = make_snapshot(3, 0.0);
  s.box.clear();
  // Without ParticleIDs and MaterialIDs: the writer adds 0..N-1 and 0.
  std::erase_if(s.fields, [](const sim::SnapshotField& f) { return f.name == "ParticleIDs" || f.name == "MaterialIDs"; });
  const auto path = dir.path() / "open.hdf5";
  write_snapshot_hdf5(path, s, {});
  H5File f(path);
  ASSERT_GE(f.id, 0);
  const auto box = read_attribute<double>(f.id, "/Header", "BoxSize", H5T_NATIVE_DOUBLE);
  ASSERT_EQ(box.size(), 1u);
  EXPECT_DOUBLE_EQ(box[0], 0.4);  // y spans 0 .. 0.4
  EXPECT_EQ(read_dataset<std::uint64_t>(f.id, "/PartType0/ParticleIDs", H5T_NATIVE_UINT64, 3),
            (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(read_dataset<std::int32_t>(f.id, "/PartType0/MaterialIDs", H5T_NATIVE_INT32, 3),
            (std::vector<std::int32_t>{0, 0, 0}));
}

TEST(SnapshotWriter, EmptySnapshotIsAValidFile) {
  TempDir dir;
  const sim::Snapshot s = make_snapshot(0, 0.0);
  const auto path = dir.path() / "empty.hdf5";
  write_snapshot_hdf5(path, s, {});
  H5File f(path);
  ASSERT_GE(f.id, 0);
  EXPECT_EQ(dataset_shape(f.id, "/PartType0/Coordinates"), (std::vector<hsize_t>{0, 3}));
  EXPECT_EQ(dataset_shape(f.id, "/PartType0/Density"), (std::vector<hsize_t>{0}));
}

TEST(SnapshotWriter, MismatchedArraysAreRejectedAndNothingIsWritten) {
  TempDir dir;
  auto s = make_snapshot(3, 0.0);
  field(s, "Density").pop_back();
  const auto path = dir.path() / "bad.hdf5";
  EXPECT_THROW(write_snapshot_hdf5(path, s, {}), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(SnapshotWriter, UnwritableDirectoryThrowsWithReason) {
  TempDir dir;
  const auto path = dir.path() / "missing" / "snap.hdf5";
  try {
    write_snapshot_hdf5(path, make_snapshot(2, 0.0), {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("HDF5"), std::string::npos) << e.what();
  }
}

TEST(SnapshotWriter, NumbersSnapshotsAndWritesTimeSeriesXdmf) {
  TempDir dir;
  SnapshotWriter w(dir.path(), {"qdstar", "0", "{}"});
  EXPECT_EQ(w.write(make_snapshot(3, 0.0)), dir.path() / "snapshot_0000.hdf5");
  EXPECT_EQ(w.write(make_snapshot(3, 0.1)), dir.path() / "snapshot_0001.hdf5");
  ASSERT_EQ(w.files().size(), 2u);
  EXPECT_TRUE(fs::exists(dir.path() / "snapshot_0001.hdf5"));
  EXPECT_EQ(SnapshotWriter::file_name(12), "snapshot_0012.hdf5");

  // Only the finished files are visible: no temporary names remain.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    ++files;
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  }
  EXPECT_EQ(files, 3u);  // two snapshots and snapshots.xdmf

  const std::string x = read_text(w.xdmf_path());
  EXPECT_NE(x.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(x.find("TopologyType=\"Polyvertex\" NumberOfElements=\"3\""), std::string::npos);
  EXPECT_NE(x.find("snapshot_0000.hdf5:/Xdmf/VertexIndices"), std::string::npos);
  EXPECT_NE(x.find("snapshot_0001.hdf5:/PartType0/Coordinates"), std::string::npos);
  EXPECT_NE(x.find("<Time Value=\"0.10000000000000001\"/>"), std::string::npos) << x;
  EXPECT_NE(x.find("Name=\"ParticleIDs\""), std::string::npos);
  EXPECT_NE(x.find("Dimensions=\"3 3\""), std::string::npos);
}

TEST(SnapshotWriter, ContinuedSeriesListsTheEarlierFilesWithTheirFields) {
  TempDir dir;
  {
    SnapshotWriter w(dir.path(), {"qdstar", "0", "{}"});
    w.write(make_snapshot(3, 0.0));
    w.write(make_snapshot(3, 0.1));
  }
  SnapshotWriter resumed(dir.path(), {"qdstar", "0", "{}"}, 2);  // a resumed job
  EXPECT_EQ(resumed.write(make_snapshot(3, 0.2)), dir.path() / "snapshot_0002.hdf5");
  const std::string x = read_text(resumed.xdmf_path());
  for (const char* file : {"snapshot_0000.hdf5", "snapshot_0001.hdf5", "snapshot_0002.hdf5"}) {
    EXPECT_NE(x.find(std::string(file) + ":/PartType0/Velocities"), std::string::npos) << file << "\n" << x;
    EXPECT_NE(x.find(std::string(file) + ":/PartType0/MaterialIDs"), std::string::npos) << file;
  }
}

}  // namespace
}  // namespace qdstar::storage
