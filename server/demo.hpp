// qdstar server: the scenes `qdstard demo` runs (the first is docs/examples/sod.json).
#pragma once
#include <array>
#include <string_view>

namespace qdstar::server {

struct DemoCase {
  std::string_view name;   ///< output subdirectory and progress label
  std::string_view json;   ///< scene in proto3 JSON
};

inline constexpr std::array<DemoCase, 2> kDemoCases{{
    {"sod",
     R"({"dimension": 1, "t_end": 0.2, "solver": {"scheme": "GSPH", "order": 2}, )"
     R"("shock_tube": {"left": {"density": 1, "velocity": 0, "pressure": 1}, )"
     R"("right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, )"
     R"("gamma": 1.4, "interface": 0.5, "length": 1.0, "particles": 800}})"},
    // Shock radius R = 1.15167 (E t^2 / rho)^(1/5) = 0.347 at t = 0.05: well inside the unit box.
    {"sedov_3d",
     R"({"name": "sedov_3d", "dimension": 3, "t_end": 0.05, "solver": {"scheme": "GSPH", "order": 2}, )"
     R"("sedov": {"particles": 24, "gamma": 1.6666666666666667, "energy": 1.0}})"},
}};

}  // namespace qdstar::server
