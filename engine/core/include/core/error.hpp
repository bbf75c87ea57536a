// qdstar engine: error reporting without exceptions crossing the hot loops and without aborts.
#pragma once
#include <stdexcept>
#include <string>

namespace qdstar {

/// Thrown for invalid input (a scene field out of range). `field` names the field as the user wrote it
/// (e.g. "shock_tube.particles"); what() gives the full message with the allowed range.
class InvalidInput : public std::invalid_argument {
 public:
  InvalidInput(std::string field, const std::string& message)
      : std::invalid_argument(field + ": " + message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// Thrown when a run cannot go on numerically (NaN, negative density, dt below the minimum).
class NumericalFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace qdstar
