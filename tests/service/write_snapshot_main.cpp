// Test helper: writes two small known snapshots with storage::SnapshotWriter into DIR, for the
// h5py reader test (h5py_read_snapshot.py).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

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
    std::vector<double> x, v, m, rho, p, u, h;
    std::vector<std::uint64_t> id;
    for (std::size_t i = 0; i < n; ++i) {
      const double xi = static_cast<double>(i) / static_cast<double>(n);
      x.insert(x.end(), {xi, 0.5, 0.25});
      v.insert(v.end(), {1.0, 0.0, -1.0});
      m.push_back(0.1);
      rho.push_back(1.0 + xi);
      p.push_back(2.0 + xi);
      u.push_back(3.0 + xi);
      h.push_back(0.2);
      id.push_back(100 + i);
    }
    s.add<double>("Coordinates", "m", 3) = x;
    s.add<double>("Velocities", "m/s", 3) = v;
    s.add<double>("Density", "kg/m^3", 1) = rho;
    s.add<double>("Pressure", "Pa", 1) = p;
    s.add<double>("InternalEnergy", "J/kg", 1) = u;
    s.add<double>("Masses", "kg", 1) = m;
    s.add<double>("SmoothingLength", "m", 1) = h;
    s.add<std::uint64_t>("ParticleIDs", "1", 1) = id;
    s.add<std::int32_t>("MaterialIDs", "1", 1).assign(n, 1);
    w.write(s);
  }
  return 0;
}
