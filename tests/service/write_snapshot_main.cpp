// Test helper: writes two small known snapshots with storage::SnapshotWriter into DIR, for the
// h5py reader test (h5py_read_snapshot.py).
#include <cstdio>
#include <filesystem>

#include "storage/snapshot_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  qdstar::storage::SnapshotWriter w(dir, {"qdstar", "test", R"({"sedov":{}})"});
  for (int k = 0; k < 2; ++k) {
    qdstar::sim::Snapshot s;
    s.time = 0.5 * k;
    s.dimension = 3;
    s.box = {1, 1, 1};
    const std::size_t n = 10;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(i) / static_cast<double>(n);
      s.x.insert(s.x.end(), {x, 0.5, 0.25});
      s.v.insert(s.v.end(), {1.0, 0.0, -1.0});
      s.m.push_back(0.1);
      s.rho.push_back(1.0 + x);
      s.p.push_back(2.0 + x);
      s.u.push_back(3.0 + x);
      s.h.push_back(0.2);
      s.id.push_back(100 + i);
      s.material.push_back(1);
    }
    w.write(s);
  }
  return 0;
}
