// qdstar term: durations for people.
#pragma once
#include <string>

namespace qdstar::term {

/// "12s", "3m05s", "2h01m" (rounded to the second); "?" when negative or not finite.
std::string format_duration(double seconds);

}  // namespace qdstar::term
