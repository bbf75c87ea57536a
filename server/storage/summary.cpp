// qdstar storage: summary.json (nlohmann_json), written atomically.
#include "storage/summary.hpp"

#include "files/atomic_file.hpp"
#include "results/results_json.hpp"

namespace qdstar::storage {

nlohmann::json make_summary(const sim::Result& r, const std::string& final_snapshot, const nlohmann::json& scene,
                            const std::string& version) {
  nlohmann::json j = r;  // the one mapping: results/results_json.hpp
  j["final_snapshot"] = final_snapshot.empty() ? nlohmann::json(nullptr) : nlohmann::json(final_snapshot);
  j["scene"] = scene;
  j["version"] = version;
  return j;
}

void write_summary(const std::filesystem::path& path, const nlohmann::json& summary) {
  // error_handler::replace: a stray invalid UTF-8 byte in an error message must not lose the file.
  files::write_file_atomic(path, summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

}  // namespace qdstar::storage
