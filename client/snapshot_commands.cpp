// qdstar client: the subcommands that write files from snapshots: export (FetchSnapshot's chunks
// to a file, committed atomically) and render (a snapshot file to an image; no server).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "commands.hpp"
#include "files/atomic_file.hpp"
#include "output.hpp"
#include "render.hpp"
#include "watch.hpp"

namespace qdstar::client {
namespace {

namespace fs = std::filesystem;

/// Removes a temporary file unless released.
struct TempFile {
  fs::path path;
  bool keep = false;
  ~TempFile() {
    std::error_code ec;
    if (!keep && !path.empty()) fs::remove(path, ec);
  }
};

std::string mib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", bytes / (1024.0 * 1024.0));
  return buf;
}

}  // namespace

int cmd_export(Connection& c, Format f, const ExportArgs& a) {
  if (is_sweep_id(a.id)) throw UsageError("export takes a job id, not a sweep id");
  v1::FetchSnapshotRequest req;
  req.set_job_id(a.id);
  req.set_name(a.name);
  grpc::ClientContext ctx;  // no deadline: snapshots can be large
  c.prepare(ctx, false);
  auto reader = c.stub().FetchSnapshot(&ctx, req);
  const Terminal term = terminal_of(stderr);
  std::optional<LiveBlock> block;
  if (term.tty) block.emplace(stderr);
  const auto start = std::chrono::steady_clock::now();

  v1::SnapshotChunk chunk;
  fs::path path;
  TempFile tmp;
  std::ofstream out;
  std::string name;
  std::int64_t total = -1, written = 0;
  while (reader->Read(&chunk)) {
    if (total < 0) {  // first chunk: where to write
      name = chunk.name();
      total = chunk.total_size();
      const std::string base = fs::path(name).filename().empty() ? "snapshot.hdf5" : fs::path(name).filename().string();
      path = a.out.empty() ? fs::path(base) : fs::path(a.out);
      if (fs::is_directory(path)) path /= base;
      tmp.path = files::temporary_path_for(path);
      out.open(tmp.path, std::ios::binary | std::ios::trunc);
      if (!out) throw IoError("cannot write " + tmp.path.string());
    }
    if (chunk.offset() != written) {
      ctx.TryCancel();
      throw RpcError(
          grpc::Status(grpc::StatusCode::DATA_LOSS, "snapshot chunk at offset " + std::to_string(chunk.offset()) +
                                                        ", expected " + std::to_string(written)),
          c.address());
    }
    out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    if (!out) {
      ctx.TryCancel();
      throw IoError("cannot write " + tmp.path.string());
    }
    written += static_cast<std::int64_t>(chunk.data().size());
    if (block) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::string tail(" ");
      tail += mib(static_cast<double>(written)) + "/" + mib(static_cast<double>(total)) + " MiB " +
              mib(seconds > 0 ? static_cast<double>(written) / seconds : 0.0) + " MiB/s";
      block->draw({bar_line(path.filename().string(),
                            total > 0 ? static_cast<double>(written) / static_cast<double>(total) : 1.0, tail,
                            term.columns, term.color)});
    }
  }
  const grpc::Status status = reader->Finish();
  if (block) block->end();
  c.check(status);
  if (total < 0) throw RpcError(grpc::Status(grpc::StatusCode::DATA_LOSS, "no snapshot data received"), c.address());
  if (written != total) {
    throw RpcError(grpc::Status(grpc::StatusCode::DATA_LOSS, "incomplete snapshot: " + std::to_string(written) +
                                                                 " of " + std::to_string(total) + " bytes"),
                   c.address());
  }
  out.close();
  if (!out) throw IoError("cannot write " + tmp.path.string());
  tmp.keep = true;                 // commit_file removes it on failure
  files::commit_file(tmp.path, path);  // fsync, rename, fsync of the directory
  if (f == Format::kJson) {
    print_line(Json{{"job_id", a.id}, {"name", name}, {"path", path.string()}, {"bytes", written}});
  } else {
    print_text(path.string() + "\n");
    std::fprintf(stderr, "qdstar: wrote %s (%s MiB)\n", path.c_str(), mib(static_cast<double>(written)).c_str());
  }
  return kExitOk;
}

int cmd_render(Format f, const RenderArgs& a) {
  const std::string ext = fs::path(a.out).extension().string();
  if (ext != ".png" && ext != ".ppm") throw UsageError("--out " + a.out + ": expected a .png or .ppm file name");
  if (a.range.size() != 0 && (a.range.size() != 2 || !(a.range[0] > 0) || !(a.range[1] > a.range[0]))) {
    throw UsageError("--range expects LO,HI with 0 < LO < HI");
  }
  const Particles p = read_snapshot(a.snapshot);
  const int axis = a.axis == "x" ? 0 : a.axis == "y" ? 1 : 2;
  const View view = fit_view(p, axis, a.width, a.extent);
  RenderStyle style;
  style.projection = a.projection == "column" ? Projection::kColumn : Projection::kMax;
  style.colormap = a.colormap == "viridis" ? Colormap::kViridis : Colormap::kInferno;
  if (a.range.size() == 2) style.range = std::array<double, 2>{a.range[0], a.range[1]};
  style.time = p.time;
  const Grid grid = project(p, view, style.projection, a.slab);
  const Image image = compose_image(grid, view, style);
  write_image(a.out, image);
  if (f == Format::kJson) {
    print_line(Json{{"path", a.out},
                    {"width", image.width},
                    {"height", image.height},
                    {"particles", p.position.size()},
                    {"time", p.time},
                    {"pixel_size", view.pixel}});
  } else {
    print_text(a.out + "\n");
    std::fprintf(stderr, "qdstar: wrote %s (%dx%d pixels, %zu particles, %.3g m a pixel)\n", a.out.c_str(), image.width,
                 image.height, p.position.size(), view.pixel);
  }
  return kExitOk;
}

}  // namespace qdstar::client
