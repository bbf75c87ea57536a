// qdstar server: a running job's reports, to the store and hub or to files (see sink.hpp).
#include "sink.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "files/atomic_file.hpp"
#include "jobs.hpp"
#include "records.hpp"
#include "storage/store.hpp"

namespace qdstar::server {

// ---- the store and the hub ----------------------------------------------------------------------

void StoreSink::progress(const v1::Progress& p, bool store_it) {
  hub_.publish(id_, &p);
  if (!parent_id_.empty()) {
    v1::Progress sp = p;
    sp.set_phase("search: trial " + std::to_string(trials_done_ + 1));
    sp.set_trials_done(trials_done_);
    sp.set_fraction(std::min(0.95, (trials_done_ + p.fraction()) / std::max(4.0, trials_done_ + 1.0)));
    sp.set_eta_seconds(-1);
    hub_.publish(parent_id_, &sp);
  }
  if (store_it) {
    try {
      store_.set_progress(id_, progress_to_json(p));
    } catch (const std::exception&) {
      // the store is full or busy: the next one will do
    }
  }
}

void StoreSink::snapshot(const std::string& path, std::int64_t size, const std::string& sha256) {
  store_.add_snapshot(id_, path, size, sha256);
}

void StoreSink::event(const std::string& message) {
  try {
    store_.add_event(id_, "message", message);
  } catch (const std::exception&) {
    // as for progress
  }
}

void StoreSink::checkpoint(const std::string& path) { store_.set_checkpoint(id_, path); }

// ---- files ----------------------------------------------------------------------------------------

namespace {

std::string line_of(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n"; }

}  // namespace

void JournalSink::append(const std::string& line) {
  const auto path = dir_ / "journal.jsonl";
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open " + path.string() + ": " + std::strerror(errno));
  // One write() of the whole line on an O_APPEND file: a reader sees it whole or not at all (a
  // short write, a full disk, leaves a partial line without its newline, which readers skip).
  std::size_t done = 0;
  int err = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) { err = n < 0 ? errno : ENOSPC; break; }
    done += static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  ::close(fd);
  if (err != 0) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
}

void JournalSink::progress(const v1::Progress& p, bool) {
  const auto path = dir_ / "progress.json";
  const auto tmp = dir_ / ".progress.json.tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << progress_to_json(p);
    if (!out) return;  // progress is not worth failing a run for
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
}

void JournalSink::snapshot(const std::string& path, std::int64_t size, const std::string& sha256) {
  append(line_of({{"kind", "snapshot"}, {"path", path}, {"size", size}, {"sha256", sha256}}));
}

void JournalSink::event(const std::string& message) {
  try {
    append(line_of({{"kind", "event"}, {"message", message}}));
  } catch (const std::exception&) {
    // as StoreSink: an event is not worth failing a run for
  }
}

void JournalSink::checkpoint(const std::string& path) { append(line_of({{"kind", "checkpoint"}, {"path", path}})); }

int JournalReader::apply_new(JobSink& to) {
  int applied = 0;
  std::ifstream in(dir_ / "journal.jsonl", std::ios::binary);
  if (in) {
    in.seekg(offset_);
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // no newline yet: a line still being written, read at the next call
      // The offset moves past a record once it is applied: a record the store refused (a full
      // disk) is applied again at the next call.
      const std::int64_t next = offset_ + static_cast<std::int64_t>(line.size()) + 1;
      const auto j = nlohmann::json::parse(line, nullptr, false);
      const std::string kind = j.is_object() && j.contains("kind") && j["kind"].is_string() ? j["kind"].get<std::string>() : "";
      auto str = [&](const char* k) { return j.contains(k) && j[k].is_string() ? j[k].get<std::string>() : std::string(); };
      if (kind == "snapshot" && j.contains("size") && j["size"].is_number_integer() && !str("path").empty()) {
        to.snapshot(str("path"), j["size"].get<std::int64_t>(), str("sha256"));
      } else if (kind == "checkpoint" && !str("path").empty()) {
        to.checkpoint(str("path"));
      } else if (kind == "event") {
        to.event(str("message"));
      } else {
        ++damaged_;
        offset_ = next;
        continue;
      }
      offset_ = next;
      ++applied;
    }
  }
  if (const auto text = files::read_file(dir_ / "progress.json")) {
    if (!text->empty() && *text != progress_seen_) {
      progress_seen_ = *text;
      // Watchers get each change; the store one every 5 s, as from a job on a worker thread.
      const auto now = std::chrono::steady_clock::now();
      const bool store_it = now - stored_at_ > std::chrono::seconds(5);
      if (store_it) stored_at_ = now;
      to.progress(progress_from_json(progress_seen_), store_it);
    }
  }
  return applied;
}

}  // namespace qdstar::server
