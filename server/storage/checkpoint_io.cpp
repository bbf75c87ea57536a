// qdstar storage: checkpoint files (HDF5 C API), written atomically and read back bit for bit.
// Layout: see checkpoint_io.hpp.
#include "storage/checkpoint_io.hpp"

#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "files/atomic_file.hpp"
#include "hdf5/handle.hpp"

namespace qdstar::storage {
namespace {

constexpr const char* kFormat = "qdstar-checkpoint";
constexpr std::int32_t kLayout = 1;

// ---- HDF5 plumbing: common/hdf5/handle.hpp -------------------------------------------------------

using hdf5::check;
using hdf5::Handle;

Handle string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), "set string size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "set string charset");
  return t;
}

/// Free the strings HDF5 allocated when reading variable-length data.
void reclaim(hid_t type, hid_t space, void* buf) {
#if H5_VERSION_GE(1, 12, 0)
  H5Treclaim(type, space, H5P_DEFAULT, buf);
#else
  H5Dvlen_reclaim(type, space, H5P_DEFAULT, buf);
#endif
}

// ---- key names -----------------------------------------------------------------------------------

std::string escape_key(std::string_view key) {
  if (key.empty()) return "%";
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  out.reserve(key.size());
  for (std::size_t i = 0; i < key.size(); ++i) {
    const auto b = static_cast<unsigned char>(key[i]);
    if (b == '%' || b == '/' || b < 0x20 || b >= 0x7f || (i == 0 && b == '.')) {
      out += '%';
      out += kHex[b >> 4];
      out += kHex[b & 0xf];
    } else {
      out += static_cast<char>(b);
    }
  }
  return out;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

std::string unescape_key(std::string_view name) {
  if (name == "%") return {};
  std::string out;
  out.reserve(name.size());
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '%') {
      out += name[i];
      continue;
    }
    const int hi = i + 2 < name.size() ? hex_value(name[i + 1]) : -1;
    const int lo = i + 2 < name.size() ? hex_value(name[i + 2]) : -1;
    if (hi < 0 || lo < 0) throw std::runtime_error("malformed entry name \"" + std::string(name) + "\"");
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return out;
}

// ---- writing -------------------------------------------------------------------------------------

Handle create_group(hid_t parent, const std::string& name) {
  return {H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group " + name};
}

Handle simple_space(const std::vector<hsize_t>& dims) {
  return {H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "create dataspace"};
}

void write_attribute(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* data) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create scalar dataspace");
  Handle attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              std::string("create attribute ") + name);
  check(H5Awrite(attr.get(), mem_type, data), std::string("write attribute ") + name);
  attr.close(std::string("close attribute ") + name);
}

void string_attribute(hid_t obj, const char* name, const std::string& v) {
  if (v.find('\0') != std::string::npos)
    throw std::invalid_argument(std::string("checkpoint attribute ") + name + " contains a NUL byte");
  Handle type = string_type();
  const char* p = v.c_str();
  write_attribute(obj, name, type.get(), type.get(), &p);
}

/// Elements per chunk of a checksummed dataset at most (8 MiB of doubles): each chunk carries its own
/// Fletcher32 checksum.
constexpr hsize_t kChunkElements = hsize_t{1} << 20;

/// A dataset of `dims`; `data` holds the product of dims elements of `mem_type`. Datasets of numbers
/// (not the variable-length strings, whose contents live in the heap) are chunked with HDF5's
/// Fletcher32 filter: a flipped bit fails the read (H5Dread) instead of resuming a different run.
void write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                   const std::vector<hsize_t>& dims) {
  Handle space = simple_space(dims);
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "dataset creation properties of " + name);
  if (count > 0 && H5Tis_variable_str(file_type) <= 0) {
    std::vector<hsize_t> chunk = dims;
    hsize_t rest = 1;  // elements of one row (the dimensions after the first)
    for (std::size_t i = 1; i < chunk.size(); ++i) rest *= chunk[i];
    chunk[0] = std::max<hsize_t>(1, std::min(chunk[0], kChunkElements / std::max<hsize_t>(1, rest)));
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "chunk dataset " + name);
    check(H5Pset_fletcher32(dcpl.get()), "checksum dataset " + name);
  }
  Handle set(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
             H5Dclose, "create dataset " + name);
  if (count > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset " + name);
  set.close("close dataset " + name);
}

void write_doubles(hid_t parent, const std::string& name, const std::vector<double>& v,
                   std::vector<hsize_t> dims = {}) {
  if (dims.empty()) dims = {v.size()};
  write_dataset(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), dims);
}

/// `what` names the entry for the NUL-byte error.
void write_strings(hid_t parent, const std::string& name, const std::vector<std::string>& v,
                   const std::string& what) {
  std::vector<const char*> ptrs;
  ptrs.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].find('\0') != std::string::npos)
      throw std::invalid_argument("checkpoint " + what + " entry " + std::to_string(i) + " contains a NUL byte");
    ptrs.push_back(v[i].c_str());
  }
  Handle type = string_type();
  write_dataset(parent, name, type.get(), type.get(), ptrs.data(), {v.size()});
}

void write_contents(hid_t file, const sim::Checkpoint& cp, const Provenance& prov) {
  string_attribute(file, "format", kFormat);
  write_attribute(file, "layout", H5T_STD_I32LE, H5T_NATIVE_INT32, &kLayout);
  string_attribute(file, "driver", cp.driver);
  {
    Handle g = create_group(file, "arrays");
    for (const auto& [k, v] : cp.arrays) write_doubles(g.get(), escape_key(k), v);
    g.close("close /arrays");
  }
  {
    Handle g = create_group(file, "ints");
    for (const auto& [k, v] : cp.ints) {
      write_dataset(g.get(), escape_key(k), H5T_STD_I64LE, H5T_NATIVE_INT64, v.data(), {v.size()});
    }
    g.close("close /ints");
  }
  {
    Handle g = create_group(file, "scalars");
    std::vector<std::string> names;
    std::vector<double> values;
    for (const auto& [k, v] : cp.scalars) {
      names.push_back(escape_key(k));
      values.push_back(v);
    }
    write_strings(g.get(), "names", names, "scalar name");
    write_doubles(g.get(), "values", values);
    g.close("close /scalars");
  }
  {
    Handle g = create_group(file, "strings");
    std::vector<std::string> names, values;
    for (const auto& [k, v] : cp.strings) {
      if (v.find('\0') != std::string::npos)
        throw std::invalid_argument("checkpoint string " + k + " contains a NUL byte");
      names.push_back(escape_key(k));
      values.push_back(v);
    }
    write_strings(g.get(), "names", names, "string name");
    write_strings(g.get(), "values", values, "string");
    g.close("close /strings");
  }
  {
    Handle g = create_group(file, "history");
    std::set<std::string> keys;
    for (const auto& sample : cp.history) {
      for (const auto& kv : sample) keys.insert(kv.first);
    }
    const std::vector<std::string> columns(keys.begin(), keys.end());
    const std::size_t n = cp.history.size(), k = columns.size();
    std::vector<double> values(n * k, std::numeric_limits<double>::quiet_NaN());
    std::vector<std::uint8_t> present(n * k, 0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < k; ++j) {
        const auto it = cp.history[i].find(columns[j]);
        if (it == cp.history[i].end()) continue;
        values[i * k + j] = it->second;
        present[i * k + j] = 1;
      }
    }
    std::vector<std::string> names;
    for (const auto& c : columns) names.push_back(escape_key(c));
    write_strings(g.get(), "columns", names, "history column");
    write_doubles(g.get(), "values", values, {n, k});
    write_dataset(g.get(), "present", H5T_STD_U8LE, H5T_NATIVE_UINT8, present.data(), {n, k});
    g.close("close /history");
  }
  write_strings(file, "physics", cp.physics, "physics");
  {
    Handle g = create_group(file, "Provenance");
    string_attribute(g.get(), "code", prov.code);
    string_attribute(g.get(), "version", prov.version);
    string_attribute(g.get(), "scene", prov.scene_json);
    g.close("close /Provenance");
  }
}

// ---- reading -------------------------------------------------------------------------------------

Handle open_group(hid_t parent, const std::string& name) {
  return {H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "open group " + name};
}

/// Names of the links in `group`, by name.
std::vector<std::string> link_names(hid_t group, const std::string& what) {
  H5G_info_t info;
  check(H5Gget_info(group, &info), "list " + what);
  std::vector<std::string> out;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) hdf5::fail("list " + what);
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) < 0)
      hdf5::fail("list " + what);
    name.resize(static_cast<std::size_t>(len));
    out.push_back(std::move(name));
  }
  return out;
}

/// Open dataset `name` of `parent`, check its type class and rank; returns it with its dims.
struct OpenSet {
  Handle set;
  std::vector<hsize_t> dims;
  std::size_t count = 0;
};

OpenSet open_dataset(hid_t parent, const std::string& name, const std::string& what, H5T_class_t cls, int rank) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + what);
  Handle type(H5Dget_type(set.get()), H5Tclose, "type of " + what);
  if (H5Tget_class(type.get()) != cls) throw std::runtime_error("dataset " + what + " has the wrong type");
  Handle space(H5Dget_space(set.get()), H5Sclose, "dataspace of " + what);
  const int r = H5Sget_simple_extent_ndims(space.get());
  if (r != rank) {
    throw std::runtime_error("dataset " + what + " has rank " + std::to_string(r) + ", expected " +
                             std::to_string(rank));
  }
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "dims of " + what);
  std::size_t count = 1;
  for (hsize_t d : dims) count *= static_cast<std::size_t>(d);
  return {std::move(set), std::move(dims), count};
}

template <typename T>
std::vector<T> read_numbers(hid_t parent, const std::string& name, const std::string& what, H5T_class_t cls,
                            hid_t mem_type, int rank, std::vector<hsize_t>* dims_out = nullptr) {
  OpenSet s = open_dataset(parent, name, what, cls, rank);
  std::vector<T> v(s.count);
  if (s.count > 0) check(H5Dread(s.set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + what);
  if (dims_out != nullptr) *dims_out = s.dims;
  return v;
}

std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& what, int rank = 1,
                                 std::vector<hsize_t>* dims = nullptr) {
  return read_numbers<double>(parent, name, what, H5T_FLOAT, H5T_NATIVE_DOUBLE, rank, dims);
}

std::vector<std::string> read_strings(hid_t parent, const std::string& name, const std::string& what) {
  OpenSet s = open_dataset(parent, name, what, H5T_STRING, 1);
  {
    Handle ftype(H5Dget_type(s.set.get()), H5Tclose, "type of " + what);
    if (H5Tis_variable_str(ftype.get()) <= 0)
      throw std::runtime_error("dataset " + what + " is not of variable-length strings");
  }
  std::vector<std::string> out;
  if (s.count == 0) return out;
  Handle type = string_type();
  Handle space(H5Dget_space(s.set.get()), H5Sclose, "dataspace of " + what);
  std::vector<char*> ptrs(s.count, nullptr);
  check(H5Dread(s.set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "read " + what);
  out.reserve(s.count);
  for (char* p : ptrs) out.emplace_back(p != nullptr ? p : "");
  reclaim(type.get(), space.get(), ptrs.data());
  return out;
}

std::string read_string_attribute(hid_t obj, const char* name, const std::string& what) {
  if (H5Aexists(obj, name) <= 0) throw std::runtime_error("no attribute " + what);
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, "open attribute " + what);
  Handle ftype(H5Aget_type(attr.get()), H5Tclose, "type of " + what);
  if (H5Tget_class(ftype.get()) != H5T_STRING || H5Tis_variable_str(ftype.get()) <= 0)
    throw std::runtime_error("attribute " + what + " is not a variable-length string");
  Handle type = string_type();
  Handle space(H5Aget_space(attr.get()), H5Sclose, "dataspace of " + what);
  char* p = nullptr;
  check(H5Aread(attr.get(), type.get(), &p), "read attribute " + what);
  std::string out = p != nullptr ? p : "";
  reclaim(type.get(), space.get(), &p);
  return out;
}

std::int32_t read_int_attribute(hid_t obj, const char* name, const std::string& what) {
  if (H5Aexists(obj, name) <= 0) throw std::runtime_error("no attribute " + what);
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, "open attribute " + what);
  Handle ftype(H5Aget_type(attr.get()), H5Tclose, "type of " + what);
  if (H5Tget_class(ftype.get()) != H5T_INTEGER) throw std::runtime_error("attribute " + what + " is not an integer");
  std::int32_t v = 0;
  check(H5Aread(attr.get(), H5T_NATIVE_INT32, &v), "read attribute " + what);
  return v;
}

/// names + values of one group, checked to have equal lengths.
void check_same_length(std::size_t a, std::size_t b, const std::string& what) {
  if (a != b) {
    throw std::runtime_error(what + ": " + std::to_string(a) + " names but " + std::to_string(b) + " values");
  }
}

sim::Checkpoint read_contents(hid_t file) {
  const std::string format = read_string_attribute(file, "format", "/format");
  if (format != kFormat) throw std::runtime_error("not a qdstar checkpoint (format \"" + format + "\")");
  const std::int32_t layout = read_int_attribute(file, "layout", "/layout");
  if (layout != kLayout) {
    throw std::runtime_error("checkpoint layout " + std::to_string(layout) + ", this build reads layout " +
                             std::to_string(kLayout));
  }
  sim::Checkpoint cp;
  cp.driver = read_string_attribute(file, "driver", "/driver");
  {
    Handle g = open_group(file, "arrays");
    for (const auto& name : link_names(g.get(), "/arrays")) {
      cp.arrays[unescape_key(name)] = read_doubles(g.get(), name, "/arrays/" + name);
    }
  }
  {
    Handle g = open_group(file, "ints");
    for (const auto& name : link_names(g.get(), "/ints")) {
      cp.ints[unescape_key(name)] =
          read_numbers<std::int64_t>(g.get(), name, "/ints/" + name, H5T_INTEGER, H5T_NATIVE_INT64, 1);
    }
  }
  {
    Handle g = open_group(file, "scalars");
    const auto names = read_strings(g.get(), "names", "/scalars/names");
    const auto values = read_doubles(g.get(), "values", "/scalars/values");
    check_same_length(names.size(), values.size(), "/scalars");
    for (std::size_t i = 0; i < names.size(); ++i) cp.scalars[unescape_key(names[i])] = values[i];
  }
  {
    Handle g = open_group(file, "strings");
    const auto names = read_strings(g.get(), "names", "/strings/names");
    const auto values = read_strings(g.get(), "values", "/strings/values");
    check_same_length(names.size(), values.size(), "/strings");
    for (std::size_t i = 0; i < names.size(); ++i) cp.strings[unescape_key(names[i])] = values[i];
  }
  {
    Handle g = open_group(file, "history");
    const auto columns = read_strings(g.get(), "columns", "/history/columns");
    std::vector<hsize_t> vdims, pdims;
    const auto values = read_doubles(g.get(), "values", "/history/values", 2, &vdims);
    const auto present =
        read_numbers<std::uint8_t>(g.get(), "present", "/history/present", H5T_INTEGER, H5T_NATIVE_UINT8, 2, &pdims);
    if (vdims[1] != columns.size() || pdims != vdims) {
      throw std::runtime_error("/history: values, present and columns disagree in shape");
    }
    std::vector<std::string> keys;
    for (const auto& c : columns) keys.push_back(unescape_key(c));
    const std::size_t n = static_cast<std::size_t>(vdims[0]), k = keys.size();
    cp.history.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < k; ++j) {
        if (present[i * k + j] != 0) cp.history[i][keys[j]] = values[i * k + j];
      }
    }
  }
  cp.physics = read_strings(file, "physics", "/physics");
  return cp;
}

}  // namespace

void write_checkpoint_hdf5(const std::filesystem::path& path, const sim::Checkpoint& cp, const Provenance& prov) {
  // The PID-based temporary name, made unique per call: two threads of one process may write the
  // same path (two jobs settling the same body).
  static std::atomic<std::uint64_t> counter{0};
  auto tmp = files::temporary_path_for(path);
  std::string suffix = "-";  // built by appending: GCC 12 warns (-Wrestrict) on "-" + std::string&&
  suffix += std::to_string(counter.fetch_add(1));
  tmp += suffix;
  hdf5::QuietErrors quiet;
  try {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create " + tmp.string());
    write_contents(file.get(), cp, prov);
    check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush " + tmp.string());
    file.close("close " + tmp.string());
  } catch (const std::invalid_argument&) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("write checkpoint " + path.string() + ": " + e.what());
  }
  files::commit_file(tmp, path);  // fsync, rename, fsync of the directory; names the file on failure
}

sim::Checkpoint read_checkpoint_hdf5(const std::filesystem::path& path) {
  const std::string where = "read checkpoint " + path.string() + ": ";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(where + (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  }
  hdf5::QuietErrors quiet;
  try {
    if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error("not an HDF5 file");
    Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open");
    return read_contents(file.get());
  } catch (const std::exception& e) {
    throw std::runtime_error(where + e.what());
  }
}

}  // namespace qdstar::storage
