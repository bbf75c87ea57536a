// qdstar server: watch streams on gRPC's callback API (see watch.hpp).
#include "watch.hpp"

#include <chrono>
#include <optional>

namespace qdstar::server {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kMinInterval = std::chrono::milliseconds(250);  ///< between two updates of one stream
constexpr auto kStoreInterval = std::chrono::seconds(2);       ///< the store is read again at least this often

bool final_state(v1::State s) { return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED; }

grpc::Status status_of(const ApiError& e) { return grpc::Status(e.code, e.message); }

}  // namespace

/// A stream's life: the first update at once, then one each time poll() has one, until final.
/// Every StartWrite and the one Finish happen under mu_, so the pump, a write's completion and a
/// cancellation never race.
class StreamBase {
 public:
  virtual ~StreamBase() = default;
  /// Called by the pump: start the next write if the stream waits and has a change to send.
  virtual void pump(bool draining) = 0;
};

namespace {

template <class Update>
class Stream : public StreamBase, public grpc::ServerWriteReactor<Update>, public std::enable_shared_from_this<Stream<Update>> {
 public:
  Stream(WatchPump& pump, JobManager& m, grpc::CallbackServerContext* ctx) : m_(m), ctx_(ctx), pump_(pump) {}

  /// Start: the first update, or Finish with the error (a missing job, an exhausted limit).
  void begin(const std::function<Update()>& first) {
    std::lock_guard<std::mutex> lk(mu_);
    try {
      update_ = first();
    } catch (const ApiError& e) {
      finish(status_of(e));
      return;
    } catch (const std::exception& e) {
      finish(grpc::Status(grpc::StatusCode::INTERNAL, e.what()));
      return;
    }
    write();
  }

  void pump(bool draining) override {
    std::lock_guard<std::mutex> lk(mu_);
    if (finished_ || writing_) return;
    // A cancel that came while a write was in flight (whose completion still said ok) ends it here.
    if (cancelled_) return finish(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away"));
    if (draining) return finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is draining; watch again after it restarts"));
    try {
      if (!next(update_, Clock::now() >= earliest_)) return;
    } catch (const ApiError& e) {
      return finish(status_of(e));
    } catch (const std::exception& e) {
      return finish(grpc::Status(grpc::StatusCode::INTERNAL, e.what()));
    }
    write();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lk(mu_);
    writing_ = false;
    if (finished_) return;
    if (!ok) return finish(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away"));
    if (is_final(update_)) return finish(grpc::Status::OK);
    earliest_ = Clock::now() + kMinInterval;
  }

  void OnCancel() override {
    std::lock_guard<std::mutex> lk(mu_);
    if (!finished_ && !writing_) finish(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away"));
    cancelled_ = true;
  }

  void OnDone() override {
    auto self = this->shared_from_this();  // lives until the end of this call
    pump_.remove(this);
  }

 protected:
  /// The next update into `u` if there is a change to send (false: nothing new yet). Before `due`
  /// (kMinInterval after the last write) only an urgent change goes: a job's event, such as its end.
  virtual bool next(Update& u, bool due) = 0;
  virtual bool is_final(const Update& u) const = 0;
  virtual const char* method() const = 0;

  JobManager& m_;
  grpc::CallbackServerContext* ctx_;

 private:
  void write() {
    if (cancelled_) return finish(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away"));
    writing_ = true;
    this->StartWrite(&update_);
  }
  void finish(const grpc::Status& s) {
    if (finished_) return;
    finished_ = true;
    m_.metrics().rpc(method(), s.error_code());
    this->Finish(s);
  }

  WatchPump& pump_;
  std::mutex mu_;
  Update update_;
  bool writing_ = false, finished_ = false, cancelled_ = false;
  Clock::time_point earliest_{};
};

class JobStream final : public Stream<v1::JobUpdate> {
 public:
  JobStream(WatchPump& pump, JobManager& m, grpc::CallbackServerContext* ctx, std::function<Caller()> who,
            std::string id, std::unique_ptr<StreamSlots::Slot> slot)
      : Stream(pump, m, ctx), who_(std::move(who)), id_(std::move(id)), slot_(std::move(slot)) {}

  v1::JobUpdate first() {
    job_ = m_.get_job(who_(), id_, false);
    seen_ = m_.hub().version(id_);
    last_read_ = Clock::now();
    return update();
  }

 protected:
  bool next(v1::JobUpdate& u, bool due) override {
    const auto v = m_.hub().version(id_);
    if (v == seen_) return false;
    // Progress comes from the hub; the store (and the token) is read again when the job reported an
    // event (a state change comes with one: it goes at once, so a watch ends as the job does) or
    // every two seconds.
    std::uint64_t peek = cursor_;
    const bool event = !m_.hub().messages(id_, peek).empty();
    if (!due && !event) return false;
    seen_ = v;
    if (event || Clock::now() - last_read_ > kStoreInterval) {
      job_ = m_.get_job(who_(), id_, false);
      last_read_ = Clock::now();
    } else if (auto p = m_.hub().progress(id_)) {
      *job_.mutable_progress() = *p;
    }
    u = update();
    return true;
  }
  bool is_final(const v1::JobUpdate& u) const override { return final_state(u.job().state()); }
  const char* method() const override { return "WatchJob"; }

 private:
  v1::JobUpdate update() {
    v1::JobUpdate u;
    *u.mutable_job() = job_;
    for (auto& msg : m_.hub().messages(id_, cursor_)) u.add_messages(std::move(msg));
    return u;
  }

  std::function<Caller()> who_;
  std::string id_;
  std::unique_ptr<StreamSlots::Slot> slot_;
  v1::Job job_;
  std::uint64_t seen_ = 0, cursor_ = 0;
  Clock::time_point last_read_;
};

class SweepStream final : public Stream<v1::SweepUpdate> {
 public:
  SweepStream(WatchPump& pump, JobManager& m, grpc::CallbackServerContext* ctx, std::function<Caller()> who,
              std::string id, std::unique_ptr<StreamSlots::Slot> slot)
      : Stream(pump, m, ctx), who_(std::move(who)), id_(std::move(id)), slot_(std::move(slot)) {}

  v1::SweepUpdate first() {
    seen_ = m_.hub().version();
    return read();
  }

 protected:
  bool next(v1::SweepUpdate& u, bool due) override {
    const auto v = m_.hub().version();
    if (!due || v == seen_) return false;
    seen_ = v;
    u = read();
    return true;
  }
  bool is_final(const v1::SweepUpdate& u) const override { return final_state(u.sweep().state()); }
  const char* method() const override { return "WatchSweep"; }

 private:
  v1::SweepUpdate read() {
    v1::SweepUpdate u;
    const Caller caller = who_();
    *u.mutable_sweep() = m_.get_sweep(caller, id_);
    for (const auto& jid : u.sweep().job_ids()) {
      v1::Job j = m_.get_job(caller, jid, false);
      j.clear_summary();
      *u.add_jobs() = std::move(j);
    }
    return u;
  }

  std::function<Caller()> who_;
  std::string id_;
  std::unique_ptr<StreamSlots::Slot> slot_;
  std::uint64_t seen_ = 0;
};

}  // namespace

WatchPump::WatchPump(JobManager& m, Who who, StreamSlots& slots)
    : m_(m), who_(std::move(who)), slots_(slots), thread_([this] { loop(); }) {}

WatchPump::~WatchPump() { stop(); }

void WatchPump::stop() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  m_.hub().wake_all();
  if (thread_.joinable()) thread_.join();
}

std::size_t WatchPump::open() const {
  std::lock_guard<std::mutex> lk(mu_);
  return streams_.size();
}

void WatchPump::add(std::shared_ptr<StreamBase> s) {
  std::lock_guard<std::mutex> lk(mu_);
  streams_.insert(std::move(s));
}

void WatchPump::remove(const StreamBase* s) {
  std::lock_guard<std::mutex> lk(mu_);
  for (auto it = streams_.begin(); it != streams_.end(); ++it)
    if (it->get() == s) { streams_.erase(it); return; }
}

namespace {

/// A new stream of type S on `ctx`, registered with the pump and started.
template <class S>
S* open_stream(WatchPump& pump, JobManager& m, grpc::CallbackServerContext* ctx,
               const WatchPump::Who& who, StreamSlots& slots, const std::string& id,
               const std::function<void(std::shared_ptr<StreamBase>)>& add) {
  std::unique_ptr<StreamSlots::Slot> slot;
  std::optional<ApiError> error;
  std::function<Caller()> caller = [who, ctx] { return who(ctx, false); };
  try {
    slot = std::make_unique<StreamSlots::Slot>(slots, who(ctx, true).user);
  } catch (const ApiError& e) {
    error = e;
  }
  auto s = std::make_shared<S>(pump, m, ctx, caller, id, std::move(slot));
  add(s);
  s->begin([&] {
    if (error) throw *error;
    return s->first();
  });
  return s.get();
}

}  // namespace

grpc::ServerWriteReactor<v1::JobUpdate>* WatchPump::watch_job(grpc::CallbackServerContext* ctx, const std::string& id) {
  return open_stream<JobStream>(*this, m_, ctx, who_, slots_, id, [this](auto s) { add(std::move(s)); });
}

grpc::ServerWriteReactor<v1::SweepUpdate>* WatchPump::watch_sweep(grpc::CallbackServerContext* ctx, const std::string& id) {
  return open_stream<SweepStream>(*this, m_, ctx, who_, slots_, id, [this](auto s) { add(std::move(s)); });
}

void WatchPump::loop() {
  std::uint64_t seen = m_.hub().version();
  for (;;) {
    seen = m_.hub().wait(seen, kMinInterval);
    std::vector<std::shared_ptr<StreamBase>> now;
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (stop_) return;
      now.reserve(streams_.size());
      for (const auto& s : streams_) now.push_back(s);
    }
    const bool draining = m_.draining();
    for (const auto& s : now) s->pump(draining);
  }
}

}  // namespace qdstar::server
