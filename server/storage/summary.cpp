// qdstar storage: summary.json (nlohmann_json), written atomically.
#include "storage/summary.hpp"

#include <cmath>

#include "files/atomic_file.hpp"

namespace qdstar::storage {
namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// An array of objects of numbers (non-finite values as null).
nlohmann::json records(const std::vector<std::map<std::string, double>>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& row : rows) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [key, value] : row) o[key] = number(value);
    a.push_back(o);
  }
  return a;
}

}  // namespace

nlohmann::json make_summary(const sim::Result& r, const std::string& final_snapshot, const nlohmann::json& scene,
                            const std::string& version) {
  nlohmann::json j;
  j["ok"] = r.ok;
  if (!r.ok || !r.error.empty()) j["error"] = r.error;
  j["steps"] = r.steps;
  j["wall_seconds"] = number(r.wall_seconds);
  j["particles"] = r.particles;
  j["t_end"] = number(r.t_end);
  j["energy_relative_error"] = number(r.energy_relative_error);
  j["final_snapshot"] = final_snapshot.empty() ? nlohmann::json(nullptr) : nlohmann::json(final_snapshot);
  if (r.has_l1) {
    j["l1"] = {{"density", number(r.l1.density)}, {"velocity", number(r.l1.velocity)},
               {"pressure", number(r.l1.pressure)}};
  }
  j["metrics"] = nlohmann::json::object();
  for (const auto& [key, value] : r.metrics) j["metrics"][key] = number(value);
  j["physics"] = r.physics;
  for (const auto& [key, value] : r.fields) j[key] = number(value);
  if (!r.runs.empty()) j["runs"] = records(r.runs);
  if (!r.history.empty()) j["history"] = records(r.history);
  j["scene"] = scene;
  j["version"] = version;
  return j;
}

void write_summary(const std::filesystem::path& path, const nlohmann::json& summary) {
  // error_handler::replace: a stray invalid UTF-8 byte in an error message must not lose the file.
  files::write_file_atomic(path, summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

}  // namespace qdstar::storage
