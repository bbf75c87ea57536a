// qdstar client: reading JSON input (scenes, sweep requests) and writing results, as tables for
// people or as JSON (one object per line).
//
// JSON output is the proto3 JSON mapping with the proto field names (scene_hash, parent_id), enums as
// names (QUEUED), timestamps as RFC 3339 (UTC) and int64 values as JSON numbers (the mapping's
// strings, turned back into numbers while they are exact, |x| <= 2^53). A job also carries every field
// of its summary (summary.json) at the top level, with the summary's value where the Job has a field of
// the same name (particles, scene, error), so that the numbers read as in summary.json; id and state
// are always the Job's, and so is error where the summary's is empty.
#pragma once
#include <google/protobuf/message.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "qdstar/v1/service.pb.h"
#include "results/results.hpp"

namespace qdstar::client {

using Json = nlohmann::ordered_json;

// ---- input ------------------------------------------------------------------------------------
/// The contents of `path` ("-": standard input). Throws UsageError("cannot read PATH").
std::string read_input_file(const std::string& path);
/// Parse proto3 JSON into `msg` (unknown fields rejected). Throws UsageError naming the problem,
/// e.g. "invalid scene s.json: solver.shceme: unknown field (qdstar.v1.Solver has scheme, order, ...)".
void parse_json_message(std::string_view text, google::protobuf::Message& msg, const std::string& what);
/// "k=v" strings -> map. Throws UsageError for an entry without '=' or with an empty key.
std::map<std::string, std::string> parse_labels(const std::vector<std::string>& labels);
/// A length in m: a number ("10000", "1e4": m) or a number with a unit suffix "m" or "km" ("10km",
/// "500 m"). Throws UsageError naming `option` for anything else, or a length not > 0 and finite.
double parse_length(std::string_view text, const std::string& option);
/// "queued", "RUNNING", ... -> State. Throws UsageError for anything else.
v1::State parse_state(std::string_view name);

// ---- JSON output ------------------------------------------------------------------------------
Json message_json(const google::protobuf::Message& msg);
/// The Job, with `id`, `state` always present and the summary's fields copied to the top level.
Json job_json(const v1::Job& job);
/// One line of JSON (no newline); invalid UTF-8 replaced.
std::string json_line(const Json& j);
/// `j` as one line on stdout, flushed (a script reading a pipe sees each line as it comes).
inline void print_line(const Json& j) {
  std::fputs((json_line(j) + "\n").c_str(), stdout);
  std::fflush(stdout);
}
/// `text` on stdout as it is, flushed.
inline void print_text(const std::string& text) {
  std::fputs(text.c_str(), stdout);
  std::fflush(stdout);
}

// ---- text -------------------------------------------------------------------------------------
/// printf-style number; "-" when not finite.
std::string format_number(double v, const char* fmt = "%.4g");
/// Local time "YYYY-MM-DD HH:MM:SS"; "-" when unset.
std::string format_time(const google::protobuf::Timestamp& t);
/// One line: "42.0% hydro ETA 3m05s M_lr/M_t=0.620 step 120 t=840/2e+03 s dt=1.20e-01 s dE=1.0e-04"
/// (ETA "?" while unknown).
std::string progress_text(const v1::Progress& p);
/// The job's summary read back into the engine's typed result by the one mapping (common/results);
/// an empty Result when the job has none yet.
results::Result summary_result(const v1::Job& job);
/// The short result of a job for tables: "Q_D*=1.23e+04 J/kg", "M_lr/M_t=0.523", the error, or "".
std::string result_text(const v1::Job& job);

struct Column {
  std::string header;
  bool right = false;  ///< right-aligned (numbers)
};
/// Aligned columns (two spaces apart) under a header line; no trailing spaces; ends with a newline.
std::string format_table(const std::vector<Column>& columns, const std::vector<std::vector<std::string>>& rows);

/// Where a job's latest attempt ran, for tables: "local", "slurm 1234" (its batch job), "-" not yet.
std::string runs_on(const v1::Job& job);
std::string jobs_table(const std::vector<v1::Job>& jobs);
std::string sweeps_table(const std::vector<v1::Sweep>& sweeps);
/// "key  value" lines of one job, its summary, runs and events.
std::string job_details(const v1::Job& job);
std::string sweep_details(const v1::Sweep& sweep);
/// Points of a Q_D* curve and its Benz-Asphaug fit.
std::string curve_table(const v1::QdstarCurve& curve);

}  // namespace qdstar::client
