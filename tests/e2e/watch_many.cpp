// watch_many: open N WatchJob streams of one job on one channel (gRPC's client callback API: no
// thread per stream here either), for the e2e test that counts the server's threads while they are
// idle. Prints "open N" once every stream has had its first update (or ended), with a count per
// status of those that ended ("ended 8 4 <message>": code, count, the first message) and "ready",
// then waits for its standard
// input to close, cancels every stream, and exits 0.
//   watch_many ADDR JOB_ID N [TOKEN [CA_FILE]]
#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "qdstar/v1/service.grpc.pb.h"

namespace {

struct Tally {
  std::mutex mu;
  std::condition_variable cv;
  int started = 0, done = 0;
  std::map<int, std::pair<int, std::string>> ended;  // code -> count, first message
};

class Watch : public grpc::ClientReadReactor<qdstar::v1::JobUpdate> {
 public:
  Watch(qdstar::v1::QdstarService::Stub& stub, const std::string& id, const std::string& token, Tally& t) : t_(t) {
    if (!token.empty()) ctx_.AddMetadata("authorization", "Bearer " + token);
    req_.set_id(id);
    stub.async()->WatchJob(&ctx_, &req_, this);
    StartRead(&u_);
    StartCall();
  }
  void OnReadDone(bool ok) override {
    if (ok && !first_) {
      first_ = true;
      std::lock_guard<std::mutex> lk(t_.mu);
      ++t_.started;
      t_.cv.notify_all();
    }
    if (ok) StartRead(&u_);
  }
  void OnDone(const grpc::Status& s) override {
    std::lock_guard<std::mutex> lk(t_.mu);
    if (!first_) {
      auto& e = t_.ended[s.error_code()];
      if (e.first++ == 0) e.second = s.error_message();
    }
    ++t_.done;
    t_.cv.notify_all();
  }
  void cancel() { ctx_.TryCancel(); }

 private:
  Tally& t_;
  grpc::ClientContext ctx_;
  qdstar::v1::WatchJobRequest req_;
  qdstar::v1::JobUpdate u_;
  bool first_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: watch_many ADDR JOB_ID N [TOKEN [CA_FILE]]\n");
    return 2;
  }
  const std::string addr = argv[1], id = argv[2], token = argc > 4 ? argv[4] : "";
  const int n = std::stoi(argv[3]);
  std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials();
  if (argc > 5) {
    std::ifstream in(argv[5]);
    std::stringstream pem;
    pem << in.rdbuf();
    grpc::SslCredentialsOptions o;
    o.pem_root_certs = pem.str();
    creds = grpc::SslCredentials(o);
  }
  auto stub = qdstar::v1::QdstarService::NewStub(grpc::CreateChannel(addr, creds));
  Tally t;
  std::vector<std::unique_ptr<Watch>> w;
  for (int i = 0; i < n; ++i) w.push_back(std::make_unique<Watch>(*stub, id, token, t));
  {
    std::unique_lock<std::mutex> lk(t.mu);
    t.cv.wait(lk, [&] {
      int ended = 0;
      for (const auto& [c, e] : t.ended) ended += e.first;
      return t.started + ended >= n;
    });
    std::printf("open %d\n", t.started);
    for (const auto& [code, e] : t.ended) std::printf("ended %d %d %s\n", code, e.first, e.second.c_str());
    std::printf("ready\n");
    std::fflush(stdout);
  }
  std::string line;
  while (std::getline(std::cin, line)) {
  }
  for (auto& x : w) x->cancel();
  std::unique_lock<std::mutex> lk(t.mu);
  t.cv.wait(lk, [&] { return t.done >= n; });
  return 0;
}
