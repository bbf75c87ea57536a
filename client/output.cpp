// qdstar client: JSON output and tables (JSON input is in input.cpp).
#include "output.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common.hpp"
#include "results/results_json.hpp"
#include "term/duration.hpp"

namespace qdstar::client {
namespace {

namespace pb = google::protobuf;

/// int64 values: the proto3 JSON mapping writes strings; numbers are what people (and jq) expect.
void int64_to_numbers(Json& j, const pb::Descriptor* d);

void int64_value_to_number(Json& v, const pb::FieldDescriptor* f) {
  const auto type = f->cpp_type();
  if (type == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
    int64_to_numbers(v, f->message_type());
  } else if ((type == pb::FieldDescriptor::CPPTYPE_INT64 || type == pb::FieldDescriptor::CPPTYPE_UINT64) &&
             v.is_string()) {
    const std::string& s = v.get_ref<const std::string&>();
    long long x = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    constexpr long long kExact = 1LL << 53;
    if (ec == std::errc() && end == s.data() + s.size() && x <= kExact && x >= -kExact) v = x;
  }
}

void int64_to_numbers(Json& j, const pb::Descriptor* d) {
  if (!j.is_object() || d->well_known_type() != pb::Descriptor::WELLKNOWNTYPE_UNSPECIFIED) return;
  for (auto& [key, value] : j.items()) {
    const pb::FieldDescriptor* f = d->FindFieldByName(key);
    if (f == nullptr) continue;
    if (f->is_map()) {
      const pb::FieldDescriptor* v = f->message_type()->map_value();
      for (auto& [k, item] : value.items()) int64_value_to_number(item, v);
    } else if (f->is_repeated()) {
      for (auto& item : value) int64_value_to_number(item, f);
    } else {
      int64_value_to_number(value, f);
    }
  }
}

std::string printf_string(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string value_text(const pb::Value& v) {
  switch (v.kind_case()) {
    case pb::Value::kNumberValue:
      return format_number(v.number_value(), "%.6g");
    case pb::Value::kStringValue:
      return v.string_value();
    case pb::Value::kBoolValue:
      return v.bool_value() ? "true" : "false";
    case pb::Value::kNullValue:
      return "null";
    default:
      return json_line(message_json(v));
  }
}

std::string labels_text(const pb::Map<std::string, std::string>& labels) {
  std::map<std::string, std::string> sorted(labels.begin(), labels.end());
  std::string out;
  for (const auto& [k, v] : sorted) out += (out.empty() ? "" : ",") + k + "=" + v;
  return out;
}

/// "key  value" lines with the keys padded to one width.
struct KeyValues {
  std::vector<std::pair<std::string, std::string>> rows;
  void add(std::string key, std::string value) {
    if (!value.empty()) rows.emplace_back(std::move(key), std::move(value));
  }
  std::string str() const {
    std::size_t width = 0;
    for (const auto& r : rows) width = std::max(width, r.first.size());
    std::string out;
    for (const auto& [k, v] : rows) out += k + std::string(width - k.size() + 2, ' ') + v + "\n";
    return out;
  }
};

/// Summary records ("runs": an array of objects of numbers) as a table, columns in first-seen order.
std::string records_table(const pb::ListValue& list) {
  std::vector<Column> columns;
  std::vector<std::string> keys;
  for (const auto& item : list.values()) {
    if (!item.has_struct_value()) continue;
    std::map<std::string, pb::Value> sorted(item.struct_value().fields().begin(), item.struct_value().fields().end());
    for (const auto& [k, v] : sorted) {
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) {
        keys.push_back(k);
        columns.push_back({k, true});
      }
    }
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& item : list.values()) {
    if (!item.has_struct_value()) continue;
    const auto& fields = item.struct_value().fields();
    std::vector<std::string> row;
    for (const auto& k : keys) {
      const auto it = fields.find(k);
      row.push_back(it == fields.end() ? "-" : value_text(it->second));
    }
    rows.push_back(std::move(row));
  }
  return format_table(columns, rows);
}

std::string indent(const std::string& text, const std::string& prefix) {
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out += prefix + line + "\n";
  return out;
}

}  // namespace

// ---- JSON output ------------------------------------------------------------------------------
Json message_json(const pb::Message& msg) {
  pb::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  std::string text;
  if (const auto status = pb::util::MessageToJsonString(msg, &text, options); !status.ok()) {
    // Only for values JSON cannot hold (a NaN in a Struct, a timestamp out of range): exit code 1.
    throw std::runtime_error("cannot write " + msg.GetDescriptor()->name() +
                             " as JSON: " + std::string(status.message()));
  }
  Json j = Json::parse(text, nullptr, false);
  int64_to_numbers(j, msg.GetDescriptor());
  return j;
}

Json job_json(const v1::Job& job) {
  Json j = message_json(job);
  j["id"] = job.id();
  j["state"] = v1::State_Name(job.state());
  if (job.has_summary() && j.contains("summary") && j["summary"].is_object()) {
    const Json summary = j["summary"];  // a copy: inserting into j may move its members
    for (const auto& [key, value] : summary.items()) {
      if (key == "id" || key == "state") continue;
      // A job that failed after its summary was written (its end could not be stored, say) keeps the
      // Job's reason: an empty `error` in the summary does not hide it.
      if (key == "error" && value.is_string() && value.get<std::string>().empty() && !job.error().empty()) continue;
      j[key] = value;  // the summary's value, as in summary.json
    }
  }
  return j;
}

std::string json_line(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

// ---- text -------------------------------------------------------------------------------------
std::string format_number(double v, const char* fmt) { return std::isfinite(v) ? printf_string(fmt, v) : "-"; }

std::string format_time(const pb::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  const auto seconds = static_cast<std::time_t>(t.seconds());
  std::tm tm{};
  if (localtime_r(&seconds, &tm) == nullptr) return "-";
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

std::string progress_text(const v1::Progress& p) {
  // Most telling first: a narrow terminal cuts the end of the line.
  const double f = std::clamp(p.fraction(), 0.0, 1.0);
  std::string s = printf_string("%.1f%%", 100.0 * f);
  if (!p.phase().empty()) s += " " + p.phase();
  if (p.stalled()) s += " STALLED";
  s += " ETA " + (f < 1 && !(p.eta_seconds() > 0) ? std::string("?") : term::format_duration(p.eta_seconds()));
  if (p.trials_done() > 0 || p.phase() == "search") s += " trials " + std::to_string(p.trials_done());
  if (p.has_largest_remnant_mass_fraction()) {
    s += " M_lr/M_t=" + printf_string("%.3f", p.largest_remnant_mass_fraction());
  }
  if (p.step() > 0) {
    s += " step " + std::to_string(p.step());
    s += " t=" + printf_string("%.3g", p.time()) + "/" + printf_string("%.3g", p.t_end()) + " s";
    s += " dt=" + printf_string("%.2e", p.dt()) + " s";
    s += " dE=" + printf_string("%.1e", p.energy_relative_error());
  }
  if (p.has_particle_updates() && p.global_updates() > 0)
    s += " updates " + printf_string("%.2f", static_cast<double>(p.particle_updates()) /
                                                 static_cast<double>(p.global_updates())) + " of N x steps";
  return s;
}

results::Result summary_result(const v1::Job& job) {
  if (!job.has_summary()) return {};
  std::string text;
  if (!pb::util::MessageToJsonString(job.summary(), &text).ok()) return {};
  return nlohmann::json::parse(text, nullptr, false).get<results::Result>();  // a parse error: discarded, {}
}

std::string result_text(const v1::Job& job) {
  const results::Result r = summary_result(job);
  if (const auto* s = r.get<results::SearchResult>(); s && s->estimate && std::isfinite(s->estimate->qdstar))
    return "Q_D*=" + printf_string("%.3g", s->estimate->qdstar) + " J/kg";
  if (const auto* c = r.get<results::CollisionResult>();
      c && c->outcome && std::isfinite(c->outcome->largest_remnant_mass_fraction))
    return "M_lr/M_t=" + printf_string("%.3f", c->outcome->largest_remnant_mass_fraction);
  if (job.state() == v1::FAILED || job.state() == v1::CANCELLED) {
    std::string e = job.error();
    if (e.size() > 48) e = e.substr(0, 45) + "...";
    return e;
  }
  if (job.progress().has_largest_remnant_mass_fraction()) {
    return "M_lr/M_t~" + printf_string("%.3f", job.progress().largest_remnant_mass_fraction());
  }
  return "";
}

std::string format_table(const std::vector<Column>& columns, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(columns.size());
  for (std::size_t c = 0; c < columns.size(); ++c) width[c] = columns[c].header.size();
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < columns.size() && c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  const auto line = [&](const auto& cell_of) {
    std::string out;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string cell = cell_of(c);
      const std::string pad(width[c] - cell.size(), ' ');
      if (c > 0) out += "  ";
      out += columns[c].right ? pad + cell : cell + pad;
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out + "\n";
  };
  std::string out = line([&](std::size_t c) { return columns[c].header; });
  for (const auto& row : rows) out += line([&](std::size_t c) { return c < row.size() ? row[c] : std::string(); });
  return out;
}

std::string runs_on(const v1::Job& job) {
  if (job.executor().empty()) return "-";
  if (job.executor() != "slurm" || job.slurm_job_id().empty()) return job.executor();
  return "slurm " + job.slurm_job_id();
}

std::string jobs_table(const std::vector<v1::Job>& jobs) {
  const std::vector<Column> columns{{"ID"},      {"STATE"},          {"KIND"}, {"PRIORITY", true}, {"PARTICLES", true},
                                    {"CREATED"}, {"PROGRESS", true}, {"RUNS"}, {"RESULT"}};
  std::vector<std::vector<std::string>> rows;
  for (const auto& j : jobs) {
    rows.push_back({j.id(), v1::State_Name(j.state()), j.kind(), std::to_string(j.priority()),
                    std::to_string(j.particles()), format_time(j.created_at()),
                    printf_string("%.1f%%", 100.0 * std::clamp(j.progress().fraction(), 0.0, 1.0)), runs_on(j), result_text(j)});
  }
  return format_table(columns, rows);
}

std::string sweeps_table(const std::vector<v1::Sweep>& sweeps) {
  const std::vector<Column> columns{{"ID"},
                                    {"NAME"},
                                    {"STATE"},
                                    {"POINTS", true},
                                    {"COMPLETED", true},
                                    {"FAILED", true},
                                    {"CANCELLED", true},
                                    {"PROGRESS", true},
                                    {"CREATED"}};
  std::vector<std::vector<std::string>> rows;
  for (const auto& s : sweeps) {
    rows.push_back({s.id(), s.name(), v1::State_Name(s.state()), std::to_string(s.points()),
                    std::to_string(s.completed()), std::to_string(s.failed()), std::to_string(s.cancelled()),
                    printf_string("%.1f%%", 100.0 * std::clamp(s.fraction(), 0.0, 1.0)), format_time(s.created_at())});
  }
  return format_table(columns, rows);
}

std::string job_details(const v1::Job& job) {
  KeyValues kv;
  kv.add("id", job.id());
  kv.add("state", v1::State_Name(job.state()));
  kv.add("kind", job.kind());
  kv.add("name", job.scene().name());
  kv.add("scene_hash", job.scene_hash());
  kv.add("idempotency_key", job.idempotency_key());
  kv.add("priority", std::to_string(job.priority()));
  kv.add("labels", labels_text(job.labels()));
  kv.add("parent_id", job.parent_id());
  kv.add("sweep_id", job.sweep_id());
  kv.add("particles", job.particles() > 0 ? std::to_string(job.particles()) : "");
  kv.add("created", format_time(job.created_at()));
  if (job.has_started_at()) kv.add("started", format_time(job.started_at()));
  if (job.has_finished_at()) kv.add("finished", format_time(job.finished_at()));
  kv.add("attempts", job.attempts() > 0 ? std::to_string(job.attempts()) : "");
  if (!job.executor().empty())
    kv.add("runs on", job.executor() == "slurm" ? "slurm, batch job " + job.slurm_job_id() + " (" +
                                                       std::to_string(job.slurm_submissions()) + " submission" +
                                                       (job.slurm_submissions() == 1 ? ")" : "s)")
                                                 : job.executor());
  if (job.has_progress()) kv.add("progress", progress_text(job.progress()));
  kv.add("error", job.error());
  std::string snapshots;
  for (const auto& s : job.snapshots()) snapshots += (snapshots.empty() ? "" : " ") + s;
  kv.add("snapshots", snapshots);
  std::string children;
  for (const auto& c : job.children()) children += (children.empty() ? "" : " ") + c;
  kv.add("children", children);
  std::string out = kv.str();

  if (job.has_summary()) {
    KeyValues summary;
    std::string tables;
    const std::map<std::string, pb::Value> fields(job.summary().fields().begin(), job.summary().fields().end());
    for (const auto& [key, value] : fields) {
      if (key == "scene" || key == "history") continue;  // long; in -o json
      if (value.has_struct_value()) {
        const std::map<std::string, pb::Value> sub(value.struct_value().fields().begin(),
                                                   value.struct_value().fields().end());
        for (const auto& [k, v] : sub) summary.add(key + "." + k, value_text(v));
      } else if (value.has_list_value() && !value.list_value().values().empty() &&
                 value.list_value().values(0).has_struct_value()) {
        tables += "  " + key + ":\n" + indent(records_table(value.list_value()), "    ");
      } else if (value.has_list_value()) {
        std::string items;
        for (const auto& v : value.list_value().values()) items += (items.empty() ? "" : ", ") + value_text(v);
        summary.add(key, items);
      } else {
        summary.add(key, value_text(value));
      }
    }
    out += "\nsummary:\n" + indent(summary.str(), "  ") + tables;
  }
  if (!job.events().empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& e : job.events()) rows.push_back({format_time(e.time()), e.kind(), e.message()});
    out += "\nevents:\n" + indent(format_table({{"TIME"}, {"KIND"}, {"MESSAGE"}}, rows), "  ");
  }
  return out;
}

std::string sweep_details(const v1::Sweep& s) {
  KeyValues kv;
  kv.add("id", s.id());
  kv.add("name", s.name());
  kv.add("state", v1::State_Name(s.state()));
  kv.add("points", std::to_string(s.points()));
  kv.add("completed", std::to_string(s.completed()));
  kv.add("failed", std::to_string(s.failed()));
  kv.add("cancelled", std::to_string(s.cancelled()));
  kv.add("progress", printf_string("%.1f%%", 100.0 * std::clamp(s.fraction(), 0.0, 1.0)));
  kv.add("priority", std::to_string(s.priority()));
  kv.add("idempotency_key", s.idempotency_key());
  kv.add("labels", labels_text(s.labels()));
  kv.add("created", format_time(s.created_at()));
  if (s.has_finished_at()) kv.add("finished", format_time(s.finished_at()));
  std::string ids;
  for (const auto& id : s.job_ids()) ids += (ids.empty() ? "" : " ") + id;
  kv.add("jobs", ids);
  return kv.str();
}

namespace {
/// "-35.1% (5000)": the change of Q_D* from the next-lower stored resolution and its particle count.
std::string resolution_change(const v1::CurvePoint& p) {
  if (!p.has_resolution_change()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.1f%% (%lld)", 100 * p.resolution_change(), static_cast<long long>(p.lower_particles()));
  return buf;
}
}  // namespace

std::string curve_table(const v1::QdstarCurve& curve) {
  const std::vector<Column> columns{{"RADIUS [km]", true},  // as the plot; the JSON keeps m
                                    {"Q_D* [J/kg]", true},
                                    {"+-1sigma", true},
                                    {"Q*_RD [J/kg]", true},
                                    {"+-1sigma", true},
                                    {"PARTICLES", true},
                                    {"STATUS"},
                                    {"RUNS", true},
                                    {"VS LOWER N", true},  // Q_D* change from the next-lower stored resolution
                                    {"JOB"}};
  std::vector<std::vector<std::string>> rows;
  for (const auto& p : curve.points()) {
    rows.push_back({format_number(p.target_radius() / 1e3), format_number(p.qdstar()),
                    format_number(p.qdstar_uncertainty(), "%.2g"), format_number(p.q_rd_star()),
                    format_number(p.q_rd_star_uncertainty(), "%.2g"), std::to_string(p.particles()), p.status(),
                    std::to_string(p.runs()), resolution_change(p), p.job_id()});
  }
  std::string out = rows.empty() ? "" : format_table(columns, rows);
  const auto& f = curve.fit();
  if (f.terms().empty()) {
    out += "Benz-Asphaug fit: none\n";
  } else {
    out += "Benz-Asphaug fit (" + f.terms() + "): Q_D* = " + (f.terms() == "gravity" ? "" : "q0 (R/1 cm)^a + ") +
           "B rho0 (R/1 cm)^b\n";
    out += "  ";
    if (f.terms() != "gravity") out += "q0=" + format_number(f.q0()) + " J/kg  a=" + format_number(f.a()) + "  ";
    out += "B=" + format_number(f.b_coefficient()) + " J m^3/kg^2  rho0=" + format_number(f.rho0()) +
           " kg/m^3  b=" + format_number(f.b()) + " +- " + format_number(f.b_uncertainty(), "%.2g") +
           "  rms ln residual " + format_number(f.rms_log_residual(), "%.3g") + "\n";
  }
  return out;
}

}  // namespace qdstar::client
