// Tests for server/storage: checkpoint files (bitwise round trip, errors, atomic replacement under
// SIGKILL), the on-disk body cache and SHA-256 (FIPS 180-2 vectors).
#include "storage/checkpoint_io.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "storage/disk_body_cache.hpp"
#include "storage/sha256.hpp"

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

double bits(std::uint64_t b) { return std::bit_cast<double>(b); }

/// Doubles that a careless writer would change: signed zero, denormals, NaN payloads, infinities.
std::vector<double> awkward_doubles() {
  using L = std::numeric_limits<double>;
  return {0.0,
          -0.0,
          L::denorm_min(),
          -L::denorm_min(),
          bits(0x000fffffffffffffULL),  // largest denormal
          L::min(),
          L::max(),
          L::lowest(),
          L::infinity(),
          -L::infinity(),
          L::quiet_NaN(),
          bits(0x7ff8000000000123ULL),  // quiet NaN with a payload
          bits(0xfff8000000000000ULL),  // negative quiet NaN
          bits(0x7ff0000000000001ULL),  // signalling NaN
          1.0 / 3.0,
          -6.02214076e23};
}

::testing::AssertionResult same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  if (!a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) != 0) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i]))
        return ::testing::AssertionFailure() << "element " << i << " differs in its bits";
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_bits(const std::map<std::string, double>& a, const std::map<std::string, double>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end()) return ::testing::AssertionFailure() << "key \"" << k << "\" missing";
    if (std::memcmp(&v, &it->second, sizeof v) != 0) return ::testing::AssertionFailure() << "key \"" << k << "\" differs";
  }
  return ::testing::AssertionSuccess();
}

/// Every field of two checkpoints, doubles compared bit for bit.
void expect_same(const sim::Checkpoint& a, const sim::Checkpoint& b) {
  EXPECT_EQ(a.driver, b.driver);
  ASSERT_EQ(a.arrays.size(), b.arrays.size());
  for (const auto& [k, v] : a.arrays) {
    ASSERT_TRUE(b.arrays.count(k)) << "array \"" << k << "\" missing";
    EXPECT_TRUE(same_bits(v, b.arrays.at(k))) << "array \"" << k << "\"";
  }
  EXPECT_EQ(a.ints, b.ints);
  EXPECT_TRUE(same_bits(a.scalars, b.scalars));
  EXPECT_EQ(a.strings, b.strings);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i) EXPECT_TRUE(same_bits(a.history[i], b.history[i])) << "sample " << i;
  EXPECT_EQ(a.physics, b.physics);
}

sim::Checkpoint full_checkpoint() {
  sim::Checkpoint cp;
  cp.driver = "collision/hydro";
  const auto odd = awkward_doubles();
  cp.arrays["x0"] = odd;
  cp.arrays["sim.rho"] = {1.0, 2.0, 3.0};
  cp.arrays["clumps.m"] = {};
  cp.arrays["a/b|c"] = {4.0};
  cp.arrays["%25"] = {5.0};
  cp.arrays[""] = {6.0};
  cp.arrays[".hidden"] = {7.0};
  cp.arrays["ünï\tcode"] = {8.0};
  cp.ints["id"] = {0, -1, std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min()};
  cp.ints["empty"] = {};
  for (std::size_t i = 0; i < odd.size(); ++i) cp.scalars["s" + std::to_string(i)] = odd[i];
  cp.scalars["t"] = 12.5;
  cp.scalars["with/slash"] = -0.0;
  cp.strings["physics_so_far"] = "line one\nline two";
  cp.strings["empty"] = "";
  cp.strings["utf8"] = "Ω ≈ 1";
  cp.history = {{{"t", 0.0}, {"E", -0.0}},
                {},
                {{"t", 1.0}, {"E", bits(0x7ff8000000000123ULL)}, {"only_here", 120.0}},
                {{"t", std::numeric_limits<double>::quiet_NaN()}}};
  cp.physics = {"gravity: tree", "", "eos: Tillotson"};
  return cp;
}

TEST(CheckpointIo, RoundTripIsBitwise) {
  TempDir d;
  const auto file = d.path() / "checkpoint.h5";
  const sim::Checkpoint cp = full_checkpoint();
  write_checkpoint_hdf5(file, cp, Provenance{"qdstar", "0.1.0", "{\"kind\":\"collision\"}"});
  const sim::Checkpoint back = read_checkpoint_hdf5(file);
  expect_same(cp, back);
  // The awkward values really are there, e.g. -0.0 keeps its sign bit and the NaN its payload.
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back.arrays.at("x0")[1]), 0x8000000000000000ULL);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back.arrays.at("x0")[11]), 0x7ff8000000000123ULL);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back.arrays.at("x0")[13]), 0x7ff0000000000001ULL);
  // No temporary left beside it.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(CheckpointIo, EmptyCheckpointRoundTrips) {
  TempDir d;
  const auto file = d.path() / "empty.h5";
  const sim::Checkpoint cp;
  write_checkpoint_hdf5(file, cp, Provenance{});
  expect_same(cp, read_checkpoint_hdf5(file));
  sim::Checkpoint samples_without_keys;
  samples_without_keys.driver = "hydro/3";
  samples_without_keys.history.resize(3);
  write_checkpoint_hdf5(file, samples_without_keys, Provenance{});
  const auto back = read_checkpoint_hdf5(file);
  expect_same(samples_without_keys, back);
  EXPECT_EQ(back.history.size(), 3u);
}

TEST(CheckpointIo, LayoutIsReadableWithPlainHdf5) {
  TempDir d;
  const auto file = d.path() / "checkpoint.h5";
  write_checkpoint_hdf5(file, full_checkpoint(), Provenance{"qdstar", "9.9", "{}"});
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_GT(H5Aexists(f, "driver"), 0);
  EXPECT_GT(H5Aexists(f, "format"), 0);
  EXPECT_GT(H5Lexists(f, "/arrays/sim.rho", H5P_DEFAULT), 0);  // plain keys are not escaped
  EXPECT_GT(H5Lexists(f, "/arrays/clumps.m", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/arrays/a%2Fb|c", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/ints/id", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/history/values", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/physics", H5P_DEFAULT), 0);
  const hid_t prov = H5Gopen2(f, "Provenance", H5P_DEFAULT);
  ASSERT_GE(prov, 0);
  EXPECT_GT(H5Aexists(prov, "version"), 0);
  EXPECT_GT(H5Aexists(prov, "scene"), 0);
  H5Gclose(prov);
  // /arrays/sim.rho: float64 little-endian, 3 values.
  const hid_t set = H5Dopen2(f, "/arrays/sim.rho", H5P_DEFAULT);
  ASSERT_GE(set, 0);
  const hid_t type = H5Dget_type(set);
  EXPECT_GT(H5Tequal(type, H5T_IEEE_F64LE), 0);
  H5Tclose(type);
  const hid_t space = H5Dget_space(set);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  EXPECT_EQ(n, 3u);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(f);
}

TEST(CheckpointIo, ReplacesAnOldFile) {
  TempDir d;
  const auto file = d.path() / "c.h5";
  sim::Checkpoint a;
  a.driver = "a";
  a.arrays["x"] = {1, 2, 3};
  write_checkpoint_hdf5(file, a, Provenance{});
  sim::Checkpoint b;
  b.driver = "b";
  b.scalars["t"] = 2;
  write_checkpoint_hdf5(file, b, Provenance{});
  expect_same(b, read_checkpoint_hdf5(file));
}

TEST(CheckpointIo, NulInAStringIsRefusedAndTheOldFileKept) {
  TempDir d;
  const auto file = d.path() / "c.h5";
  sim::Checkpoint good;
  good.driver = "good";
  write_checkpoint_hdf5(file, good, Provenance{});
  sim::Checkpoint bad = full_checkpoint();
  bad.strings["broken"] = std::string("a\0b", 3);
  try {
    write_checkpoint_hdf5(file, bad, Provenance{});
    FAIL() << "a NUL byte was written";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("broken"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_checkpoint_hdf5(file).driver, "good");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d.path())) ++files;
  EXPECT_EQ(files, 1);  // the temporary was removed
  // A key with a NUL byte is fine (keys are escaped).
  sim::Checkpoint nul_key;
  nul_key.scalars[std::string("a\0b", 3)] = 1;
  nul_key.arrays[std::string("\0", 1)] = {2};
  write_checkpoint_hdf5(file, nul_key, Provenance{});
  expect_same(nul_key, read_checkpoint_hdf5(file));
}

TEST(CheckpointIo, ReadErrorsNameTheFile) {
  TempDir d;
  auto message = [](const fs::path& p) {
    try {
      read_checkpoint_hdf5(p);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto missing = d.path() / "missing.h5";
  std::string m = message(missing);
  EXPECT_NE(m.find(missing.string()), std::string::npos) << m;
  EXPECT_NE(m.find("no such file"), std::string::npos) << m;

  const auto junk = d.path() / "junk.h5";
  std::ofstream(junk) << "not HDF5 at all";
  m = message(junk);
  EXPECT_NE(m.find(junk.string()), std::string::npos) << m;
  EXPECT_NE(m.find("not an HDF5 file"), std::string::npos) << m;

  // An HDF5 file that is not a checkpoint: a snapshot.
  const auto snap = d.path() / "snapshot.hdf5";
  sim::Snapshot s;
  write_snapshot_hdf5(snap, s, Provenance{});
  m = message(snap);
  EXPECT_NE(m.find(snap.string()), std::string::npos) << m;
  EXPECT_NE(m.find("format"), std::string::npos) << m;

  // A truncated checkpoint.
  const auto cut = d.path() / "cut.h5";
  write_checkpoint_hdf5(cut, full_checkpoint(), Provenance{});
  fs::resize_file(cut, fs::file_size(cut) / 2);
  m = message(cut);
  EXPECT_NE(m.find(cut.string()), std::string::npos) << m;

  m = message(d.path());
  EXPECT_NE(m.find("not a regular file"), std::string::npos) << m;
}

// F4: one bit flipped in an array's data (a failing disk, a stray write) must fail the read, not
// resume a different run. The array is found in the file by its distinctive bit pattern.
TEST(CheckpointIo, FlippedBitInAnArrayFailsTheRead) {
  TempDir d;
  for (const std::size_t n : {std::size_t{3}, std::size_t{3000}, std::size_t{1} << 21}) {  // one chunk, many
    sim::Checkpoint cp = full_checkpoint();
    const std::uint64_t pattern = 0x5a17c0de5a17c0deULL;
    cp.arrays["sim.u"] = std::vector<double>(n, bits(pattern));
    const auto path = d.path() / ("flip" + std::to_string(n) + ".h5");
    write_checkpoint_hdf5(path, cp, Provenance{});
    expect_same(read_checkpoint_hdf5(path), cp);
    std::string bytes(static_cast<std::size_t>(fs::file_size(path)), '\0');
    {
      std::ifstream in(path, std::ios::binary);
      in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      ASSERT_TRUE(in) << path;
    }
    char pat[8];
    std::memcpy(pat, &pattern, 8);
    const auto at = bytes.find(std::string(pat, 8));
    ASSERT_NE(at, std::string::npos);
    {
      std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
      const std::size_t pos = at + 8 * (std::min<std::size_t>(n, std::size_t{1} << 20) / 2) + 3;  // mid first chunk
      f.seekp(static_cast<std::streamoff>(pos));
      f.put(static_cast<char>(bytes[pos] ^ 0x10));
    }
    try {
      (void)read_checkpoint_hdf5(path);
      ADD_FAILURE() << n << " values: the damaged checkpoint was read (before checksums: silently, with another value)";
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path.string()), std::string::npos) << m;
      EXPECT_NE(m.find("/arrays/sim.u"), std::string::npos) << m;
    }
  }
}

constexpr const char* kLoopEnv = "QDSTAR_CHECKPOINT_LOOP_FILE";
constexpr std::size_t kLoopValues = 200000;

sim::Checkpoint version_checkpoint(int version) {
  sim::Checkpoint cp;
  cp.driver = "loop";
  cp.arrays["v"].assign(kLoopValues, static_cast<double>(version));
  cp.arrays["w"].assign(kLoopValues / 2, -static_cast<double>(version));
  cp.scalars["version"] = version;
  cp.strings["tag"] = "v" + std::to_string(version);
  return cp;
}

// Before main(): the child process of SurvivesSigkillMidWrite (this binary again) rewrites the
// file, version after version, until it is killed.
[[maybe_unused]] const bool kIsRewriteChild = [] {
  if (const char* file = std::getenv(kLoopEnv)) {
    try {
      for (int v = 1;; ++v) write_checkpoint_hdf5(file, version_checkpoint(v), Provenance{});
    } catch (...) {
      ::_exit(3);
    }
  }
  return false;
}();

TEST(CheckpointIo, SurvivesSigkillMidWrite) {
  TempDir d;
  const auto file = d.path() / "checkpoint.h5";
  write_checkpoint_hdf5(file, version_checkpoint(0), Provenance{});
  int seen_newer = 0;
  for (int round = 0; round < 4; ++round) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::setenv(kLoopEnv, file.c_str(), 1);
      ::execl("/proc/self/exe", "/proc/self/exe", nullptr);
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150 + 70 * round));
    ::kill(pid, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer stopped by itself: " << WEXITSTATUS(status);
    ASSERT_EQ(WTERMSIG(status), SIGKILL);
    // Whatever moment it died at, the file is whole: one version throughout.
    const sim::Checkpoint cp = read_checkpoint_hdf5(file);
    const double v = cp.scalars.at("version");
    EXPECT_EQ(cp.strings.at("tag"), "v" + std::to_string(static_cast<int>(v)));
    ASSERT_EQ(cp.arrays.at("v").size(), kLoopValues);
    ASSERT_EQ(cp.arrays.at("w").size(), kLoopValues / 2);
    for (double x : cp.arrays.at("v")) ASSERT_EQ(x, v);
    for (double x : cp.arrays.at("w")) ASSERT_EQ(x, -v);
    if (v > 0) ++seen_newer;
  }
  EXPECT_GT(seen_newer, 0) << "the writer never finished a file";
}

// ---- SHA-256 -------------------------------------------------------------------------------------

TEST(Sha256, Fips180Vectors) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_EQ(sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrs"
                       "mnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

TEST(Sha256, PaddingBoundaries) {
  // Lengths around the 56-byte padding limit and the 64-byte block (values from Python's hashlib).
  const std::vector<std::pair<std::size_t, const char*>> v = {
      {55, "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"},
      {56, "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"},
      {63, "7d3e74a05d7db15bce4ad9ec0658ea98e3f06eeecf16b4c6fff2da457ddc2f34"},
      {64, "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb"},
      {65, "635361c48bb9eab14198e76ea8ab7f1a41685d6ad62aa9146d301d4f17eb0ae0"},
      {119, "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb"},
      {120, "2f3d335432c70b580af0e8e1b3674a7c020d683aa5f73aaaedfdc55af904c21c"}};
  for (const auto& [n, hex] : v) EXPECT_EQ(sha256_hex(std::string(n, 'a')), hex) << n;
}

TEST(Sha256, IncrementalEqualsOneShot) {
  std::string msg;
  for (int i = 0; i < 300; ++i) msg += static_cast<char>((i * 37 + 11) & 0xff);
  for (std::size_t chunk : {1u, 3u, 63u, 64u, 65u, 200u}) {
    Sha256 h;
    for (std::size_t i = 0; i < msg.size(); i += chunk) h.update(std::string_view(msg).substr(i, chunk));
    const auto digest = h.digest();
    static constexpr char kHex[] = "0123456789abcdef";
    std::string hex;
    for (auto b : digest) {
      hex += kHex[b >> 4];
      hex += kHex[b & 0xf];
    }
    EXPECT_EQ(hex, sha256_hex(msg)) << chunk;
  }
}

// ---- DiskBodyCache -------------------------------------------------------------------------------

std::shared_ptr<const sim::SettledBody> make_body(std::size_t n, double seed) {
  auto b = std::make_shared<sim::SettledBody>();
  b->particles.resize(n);
  auto& p = b->particles;
  for (std::size_t i = 0; i < n; ++i) {
    const double k = seed + static_cast<double>(i);
    for (int d = 0; d < 3; ++d) {
      p.x[d][i] = k * 0.1 + d;
      p.v[d][i] = -k;
      p.grad_rho[d][i] = k * 1e-300;  // denormal-ish products survive too
      for (int e = 0; e < 3; ++e) p.grad_v[d][e][i] = k * d - e;
    }
    p.m[i] = 1.0 / (k + 1);
    p.rho[i] = 2700 + k;
    p.u[i] = 1e6 * k;
    p.h[i] = 0.3;
    p.gamma[i] = i == 0 ? -0.0 : 1.4;
    p.id[i] = 1000 + i;
    p.mat[i] = static_cast<std::uint16_t>(i % 3);
    p.fixed[i] = static_cast<std::uint8_t>(i % 2);
  }
  b->mass = 42;
  b->radius = 1000;
  b->particle_mass = 0.5;
  b->spacing = 3.25;
  b->central_pressure = 1e9;
  b->settle_time = 12;
  b->settle_wall = 0.75;
  b->settle_steps = 1234;
  return b;
}

TEST(DiskBodyCache, StoresOnDiskAndFindsAfterARestart) {
  TempDir d;
  const auto dir = d.path() / "bodies" / "nested";  // created by the cache
  const std::string key = "basalt|R=1000|n=20|m=0.5|eta=1.2|scheme=0";
  const auto body = make_body(20, 1);
  {
    DiskBodyCache cache(dir, Provenance{"qdstar", "0.1.0", ""});
    EXPECT_EQ(cache.find(key), nullptr);
    EXPECT_EQ(cache.last_error(), "");  // a plain miss is no error
    cache.store(key, body);
    EXPECT_EQ(cache.last_error(), "");
    EXPECT_EQ(cache.find(key), body);  // from memory: the same object
    EXPECT_EQ(cache.file_for(key), dir / (sha256_hex(key) + ".h5"));
    EXPECT_TRUE(fs::exists(cache.file_for(key)));
  }
  DiskBodyCache cache(dir);
  EXPECT_EQ(cache.size(), 0u);
  const auto found = cache.find(key);
  ASSERT_NE(found, nullptr);
  EXPECT_EQ(cache.size(), 1u);              // kept in memory once read
  EXPECT_EQ(cache.find(key), found);
  sim::Checkpoint want = sim::to_checkpoint(*body);
  sim::Checkpoint got = sim::to_checkpoint(*found);
  expect_same(want, got);
  EXPECT_EQ(found->settle_steps, 1234);
  EXPECT_EQ(found->particles.mat, body->particles.mat);
  EXPECT_EQ(found->particles.fixed, body->particles.fixed);
  EXPECT_EQ(found->particles.id, body->particles.id);
  EXPECT_EQ(cache.find(key + "|other"), nullptr);
}

TEST(DiskBodyCache, BadFilesAreMisses) {
  TempDir d;
  DiskBodyCache writer(d.path());
  const std::string a = "body-a", b = "body-b", c = "body-c";
  writer.store(a, make_body(5, 0));

  DiskBodyCache cache(d.path());
  // A file holding another key (copied under b's name): a miss.
  fs::copy_file(cache.file_for(a), cache.file_for(b));
  EXPECT_EQ(cache.find(b), nullptr);
  EXPECT_NE(cache.last_error().find("another key"), std::string::npos) << cache.last_error();
  // A damaged file: a miss naming the file.
  std::ofstream(cache.file_for(c)) << "garbage";
  EXPECT_EQ(cache.find(c), nullptr);
  EXPECT_NE(cache.last_error().find(cache.file_for(c).string()), std::string::npos) << cache.last_error();
  // A checkpoint of another kind: a miss.
  sim::Checkpoint other;
  other.driver = "hydro/3";
  other.strings["key"] = "body-d";
  write_checkpoint_hdf5(cache.file_for("body-d"), other, Provenance{});
  EXPECT_EQ(cache.find("body-d"), nullptr);
  EXPECT_NE(cache.last_error().find("not a settled body"), std::string::npos) << cache.last_error();
  // The good one still loads.
  EXPECT_NE(cache.find(a), nullptr);
}

TEST(DiskBodyCache, WriteFailureKeepsTheBodyInMemory) {
  TempDir d;
  const auto dir = d.path() / "cache";
  DiskBodyCache cache(dir);
  fs::remove_all(dir);
  std::ofstream(dir) << "a file where the directory was";
  const auto body = make_body(3, 0);
  cache.store("k", body);  // does not throw
  EXPECT_EQ(cache.find("k"), body);
  EXPECT_NE(cache.last_error(), "");
  EXPECT_NE(cache.last_error().find(dir.string()), std::string::npos) << cache.last_error();
  // A directory that cannot be made: the constructor says so.
  try {
    DiskBodyCache bad(dir / "sub");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "sub").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qdstar::storage
