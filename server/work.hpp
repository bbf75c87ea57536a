// qdstar server: `qdstard work --data DIR --job ID`, one attempt at a job away from the store (a
// cluster node, issue 15). The server that hands the job out writes DIR/jobs/ID/work.json; this
// runs it with a JournalSink (sink.hpp: journal.jsonl, progress.json) and writes the outcome to
// DIR/jobs/ID/end.json. It never opens the store.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

#include "attempt.hpp"

namespace qdstar::server {

/// work.json: what `qdstard work` needs of a job (AttemptInput without the data directory, which the
/// node names: the server's path to it may differ). Throws std::runtime_error naming the file.
void write_work_file(const std::filesystem::path& job_dir, const AttemptInput& in);
AttemptInput read_work_file(const std::filesystem::path& data, const std::string& id);

/// end.json: how an attempt ended. "state" is COMPLETED, FAILED or STOPPED (a signal stopped it
/// before its end, after a checkpoint where it could: run it again to resume).
void write_end_file(const std::filesystem::path& job_dir, const AttemptOutcome& out);
/// The outcome in DIR/jobs/ID/end.json, or nullopt while there is none (or it is not whole).
std::optional<AttemptOutcome> read_end_file(const std::filesystem::path& job_dir);

/// The command. Exit: 0 the job ended (end.json says how), 130 stopped by SIGINT/SIGTERM, 1 it could
/// not start (end.json says why where the folder can be written), 2 a bad job id.
int cmd_work(const std::filesystem::path& data, const std::string& id);

}  // namespace qdstar::server
