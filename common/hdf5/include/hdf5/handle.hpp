// qdstar hdf5: HDF5 C API plumbing shared by the server's snapshot writer and checkpoint files and the
// client's snapshot reader (render): the error stack as text, a scope with HDF5's own error printing
// off (never process-wide), and an owning identifier. Errors become
// std::runtime_error("HDF5: what: reason").
#pragma once
#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace qdstar::hdf5 {

/// Text of the current HDF5 error stack (innermost first), for exception messages.
inline std::string error_text() {
  std::string text;
  auto walk = [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
    auto& out = *static_cast<std::string*>(data);
    if (n >= 4) return 0;  // the first few frames carry the reason; the rest is call stack
    if (!out.empty()) out += "; ";
    out += e->desc != nullptr && e->desc[0] != '\0' ? e->desc : (e->func_name != nullptr ? e->func_name : "?");
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk, &text);
  H5Eclear2(H5E_DEFAULT);
  return text.empty() ? "unknown HDF5 error" : text;
}

/// Turns HDF5's automatic error printing off for this scope (errors become exceptions instead).
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

[[noreturn]] inline void fail(const std::string& what) { throw std::runtime_error("HDF5: " + what + ": " + error_text()); }

inline void check(herr_t rc, const std::string& what) {
  if (rc < 0) fail(what);
}

/// Owning HDF5 identifier with its matching close function.
class Handle {
 public:
  using Close = herr_t (*)(hid_t);
  /// Throws (naming `what` and HDF5's reason) when `id` is invalid.
  Handle(hid_t id, Close closer, const std::string& what) : id_(id), close_(closer) {
    if (id_ < 0) fail(what);
  }
  /// Keeps an invalid `id` (check ok()): for callers with their own messages.
  Handle(hid_t id, Close closer) : id_(id), close_(closer) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Close now and report failure (a destructor cannot).
  void close(const std::string& what) {
    const hid_t id = std::exchange(id_, -1);
    check(close_(id), what);
  }

 private:
  hid_t id_;
  Close close_;
};

}  // namespace qdstar::hdf5
