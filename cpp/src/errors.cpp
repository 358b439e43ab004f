// The error helpers of errors.hpp, compiled once: every file of the engine includes them, and as inline
// functions each one compiled its string formatting again.
#include "finger_lq/errors.hpp"

#include <sstream>

namespace finger_lq::detail {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

void require(bool ok, const std::string& message, const std::string& field) {
  if (!ok) throw InvalidArgument(message, field);
}

void require_size(long actual, long expected, const char* where, const char* field) {
  if (actual != expected) {
    std::ostringstream os;
    os << where << ": " << field << " must have size " << expected << ", got " << actual;
    throw InvalidArgument(os.str(), field);
  }
}

void throw_not_finite(const char* where, const char* field, double value, long i, long j, bool matrix) {
  std::ostringstream os;
  os << where << ": " << field << " must be finite, got " << value << " at index ";
  if (matrix)
    os << "(" << i << ", " << j << ")";
  else
    os << i;
  throw InvalidArgument(os.str(), field);
}

}  // namespace finger_lq::detail
