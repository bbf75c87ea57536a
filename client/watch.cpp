// qdstar client: progress display on a terminal.
#include "watch.hpp"

#include <algorithm>

#include "output.hpp"

namespace qdstar::client {
namespace {

bool finished(v1::State s) { return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED; }

std::string plural(int n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

}  // namespace

std::string point_text(const v1::Scene& scene) {
  if (!scene.has_qdstar()) return scene.name();
  const auto& q = scene.qdstar();
  // The material as the scene names it (a sweep always does); an unnamed one is the engine's default,
  // which the client does not repeat.
  std::string s = q.target().material();
  if (!q.impactor_material().empty() && q.impactor_material() != s) s += "<-" + q.impactor_material();
  if (!s.empty()) s += " ";
  char numbers[96];
  std::snprintf(numbers, sizeof numbers, "R=%.4g km v=%.4g m/s %.3gdeg", q.target().radius() / 1e3, q.speed(),
                q.angle_degrees());
  s += numbers;
  if (q.target().has_particles()) s += " N=" + std::to_string(q.target().particles());
  return s;
}

std::string job_tail(const v1::Job& job) {
  std::string s = " ";
  if (job.state() != v1::RUNNING) s += v1::State_Name(job.state()) + " ";
  if (job.state() == v1::QUEUED && !job.has_progress()) return s;
  s += progress_text(job.progress());
  if (!job.error().empty()) s += " " + job.error();
  return s;
}

std::string sweep_job_line(const v1::Job& job, int columns) {
  std::string state = v1::State_Name(job.state());
  state.resize(std::max<std::size_t>(state.size(), 9), ' ');
  std::string line = "  " + job.id() + " " + state + " " + point_text(job.scene());
  if (job.state() == v1::RUNNING) {
    line += "  " + progress_text(job.progress());
  }
  if (const std::string r = result_text(job); finished(job.state()) && !r.empty()) line += "  " + r;
  const auto visible = static_cast<std::size_t>(std::max(columns - 1, 20));
  if (line.size() > visible) line.resize(visible);
  return line;
}

std::vector<std::string> sweep_lines(const v1::SweepUpdate& u, const Terminal& term) {
  const auto max_jobs = static_cast<std::size_t>(std::max(term.rows - 3, 1));
  std::vector<const v1::Job*> shown;
  for (const auto& j : u.jobs()) {
    if (j.state() == v1::RUNNING && shown.size() < max_jobs) shown.push_back(&j);
  }
  for (const auto& j : u.jobs()) {
    if (j.state() != v1::RUNNING && shown.size() < max_jobs) shown.push_back(&j);
  }
  std::vector<std::string> lines;  // in the sweep's order
  for (const auto& j : u.jobs()) {
    if (std::find(shown.begin(), shown.end(), &j) != shown.end()) lines.push_back(sweep_job_line(j, term.columns));
  }
  if (shown.size() < static_cast<std::size_t>(u.jobs().size())) {
    lines.push_back("  ... " + std::to_string(u.jobs().size() - static_cast<int>(shown.size())) + " more");
  }
  const auto& s = u.sweep();
  char done[96];
  std::snprintf(done, sizeof done, " %.1f%% %d/%d completed", 100.0 * std::clamp(s.fraction(), 0.0, 1.0), s.completed(),
                s.points());
  std::string tail = done;
  if (s.failed() > 0) tail += ", " + std::to_string(s.failed()) + " failed";
  if (s.cancelled() > 0) tail += ", " + std::to_string(s.cancelled()) + " cancelled";
  if (s.state() != v1::RUNNING) tail += " " + v1::State_Name(s.state());
  lines.push_back(bar_line(s.id(), s.fraction(), tail, term.columns, term.color));
  return lines;
}

std::vector<SweepChange> SweepChanges::diff(const v1::SweepUpdate& u) {
  std::vector<SweepChange> out;
  for (const auto& j : u.jobs()) {
    const std::pair<v1::State, int> now{j.state(), j.progress().trials_done()};
    const auto it = jobs_.find(j.id());
    if (it == jobs_.end()) {
      out.push_back({&j, v1::STATE_UNSPECIFIED, 0});
      jobs_.emplace(j.id(), now);
    } else if (it->second != now) {
      out.push_back({&j, it->second.first, it->second.second});
      it->second = now;
    }
  }
  const auto& s = u.sweep();
  const std::array<int, 3> counts{s.completed(), s.failed(), s.cancelled()};
  if (!seen_ || s.state() != state_ || counts != counts_) {
    out.push_back({nullptr, seen_ ? state_ : v1::STATE_UNSPECIFIED, 0});
    seen_ = true;
    state_ = s.state();
    counts_ = counts;
  }
  return out;
}

std::vector<std::string> sweep_change_lines(const v1::SweepUpdate& u, const std::vector<SweepChange>& changes) {
  std::vector<std::string> lines;
  for (const auto& c : changes) {
    if (c.job == nullptr) {
      const auto& s = u.sweep();
      std::string line = s.id() + " " + v1::State_Name(s.state()) + ": " + std::to_string(s.completed()) + "/" +
                         plural(s.points(), "point") + " done";
      if (s.failed() > 0) line += ", " + std::to_string(s.failed()) + " failed";
      if (s.cancelled() > 0) line += ", " + std::to_string(s.cancelled()) + " cancelled";
      lines.push_back(line);
      continue;
    }
    const v1::Job& j = *c.job;
    const std::string head = j.id() + " " + point_text(j.scene()) + ": ";
    const int trials = j.progress().trials_done();
    const bool first = c.state_before == v1::STATE_UNSPECIFIED;
    if (first && j.state() == v1::QUEUED) lines.push_back(head + "QUEUED");
    for (int t = first ? trials + 1 : c.trials_before + 1; t <= trials; ++t) {
      lines.push_back(head + "trial " + std::to_string(t) + " finished");
    }
    if (j.state() == v1::RUNNING && (c.state_before != v1::RUNNING || trials != c.trials_before)) {
      lines.push_back(head + "trial " + std::to_string(trials + 1) + " started");
    }
    if (finished(j.state()) && j.state() != c.state_before) {
      const std::string r = result_text(j);
      const int n = std::max(trials, c.trials_before);
      lines.push_back(head + v1::State_Name(j.state()) + (r.empty() ? "" : " " + r) +
                      (n > 0 ? " after " + plural(n, "trial") : ""));
    }
  }
  return lines;
}

void LiveBlock::draw(std::vector<std::string> lines, bool force) {
  if (ended_) return;
  lines_ = std::move(lines);
  pending_ = true;
  const auto now = std::chrono::steady_clock::now();
  if (!force && drawn_ > 0 && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  redraw();
}

void LiveBlock::redraw() {
  std::string s;
  if (drawn_ > 0) {
    s += "\r";
    if (drawn_ > 1) s += "\033[" + std::to_string(drawn_ - 1) + "A";
  }
  for (std::size_t i = 0; i < lines_.size(); ++i) s += lines_[i] + "\033[K" + (i + 1 < lines_.size() ? "\n" : "");
  s += "\033[J";  // clear what is left below (a block that shrank)
  std::fputs(s.c_str(), out_);
  std::fflush(out_);
  drawn_ = lines_.size();
  pending_ = false;
}

void LiveBlock::print_above(const std::string& line) {
  if (ended_) {
    std::fprintf(out_, "%s\n", line.c_str());
    return;
  }
  std::string s;
  if (drawn_ > 0) {
    s += "\r";
    if (drawn_ > 1) s += "\033[" + std::to_string(drawn_ - 1) + "A";
    s += "\033[J";
  }
  std::fprintf(out_, "%s%s\n", s.c_str(), line.c_str());
  drawn_ = 0;
  if (!lines_.empty()) redraw();
}

void LiveBlock::end() {
  if (ended_) return;
  if (pending_) redraw();
  ended_ = true;
  if (drawn_ > 0) std::fputc('\n', out_);
  std::fflush(out_);
}

}  // namespace qdstar::client
