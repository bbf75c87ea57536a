// qdstar client: the subcommands, each returning the process exit code (common.hpp). Errors are thrown:
// UsageError (2), IoError (1), RpcError (3).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "rpc.hpp"

namespace qdstar::client {

struct SubmitArgs {
  std::string scene_path;  ///< "-": standard input
  std::string key;
  int priority = 0;
  std::vector<std::string> labels;  ///< "k=v"
  bool watch = false;
};

struct SweepArgs {
  std::string name, file;                     ///< file: a SubmitSweepRequest in JSON, instead of the grid options
  std::vector<std::string> radii;             ///< lengths: "10000" (m), "10km", "500m" (parse_length)
  std::vector<double> speeds, angles;         ///< m/s, degrees
  std::vector<std::string> materials;
  std::vector<std::int64_t> particles;
  std::string impactor_material;
  std::optional<int> max_runs, priority;
  std::string key;
  std::vector<std::string> labels;
  bool watch = false;
};

struct ListArgs {
  std::vector<std::string> states;
  std::string kind, sweep_id, parent_id;
  std::vector<std::string> labels;
  /// At most this many, over as many pages as it takes; 0: no limit (every page, as --all); unset:
  /// one page of the server's default size (or every page with --all).
  std::optional<int> limit;
  bool all = false, sweeps = false;
};

struct CurveArgs {
  std::string material;
  double speed = 0, angle = 0;  ///< m/s, degrees
  std::int64_t particles = 0;
  std::optional<double> tolerance;
  std::string plot;  ///< SVG file to write
};

struct ExportArgs {
  std::string id, name, out;
};

struct RenderArgs {
  std::string snapshot, out;
  std::string axis = "z", projection = "max", colormap = "inferno";
  int width = 800;
  double slab = 0, extent = 0;  ///< m (0: none / the particles' extent)
  std::vector<double> range;    ///< colour range, the projection's unit
};

/// "job-..." -> false, "sweep-..." -> true; throws UsageError otherwise.
bool is_sweep_id(const std::string& id);

int cmd_submit(Connection& c, Format f, const SubmitArgs& a);
int cmd_sweep(Connection& c, Format f, const SweepArgs& a);
int cmd_watch(Connection& c, Format f, const std::string& id);
int cmd_list(Connection& c, Format f, const ListArgs& a);
int cmd_get(Connection& c, Format f, const std::string& id);
int cmd_cancel(Connection& c, Format f, const std::string& id);
int cmd_curve(Connection& c, Format f, const CurveArgs& a);
int cmd_export(Connection& c, Format f, const ExportArgs& a);
int cmd_render(Format f, const RenderArgs& a);

}  // namespace qdstar::client
