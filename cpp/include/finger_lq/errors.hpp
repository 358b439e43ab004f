#pragma once
//! The two exception types the library throws. Both derive from the standard ones, so
//! nanobind maps them to ValueError (InvalidArgument) and RuntimeError (NumericalError)
//! without extra code. The library never prints, aborts or exits.
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace finger_lq {

//! Bad input: a wrong size, a non-positive length or mass, NaN/Inf, an unknown option.
//! The message names the function or field, what was expected and what came.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

//! A numerical failure on valid-looking input: a singular constraint Jacobian, a KKT
//! system that cannot be factorised, a non-finite intermediate result.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

//! A number as it should read in an error message (shortest round-trip-ish form).
inline std::string fmt(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

inline void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

//! Throws InvalidArgument "<where>: <field> must have size <expected>, got <actual>".
inline void require_size(long actual, long expected, const char* where, const char* field) {
  if (actual != expected) {
    std::ostringstream os;
    os << where << ": " << field << " must have size " << expected << ", got " << actual;
    throw InvalidArgument(os.str());
  }
}

//! Throws InvalidArgument if any coefficient is NaN or Inf.
template <class Derived>
void require_finite(const Derived& x, const char* where, const char* field) {
  for (long j = 0; j < x.cols(); ++j) {
    for (long i = 0; i < x.rows(); ++i) {
      if (!std::isfinite(x(i, j))) {
        std::ostringstream os;
        os << where << ": " << field << " must be finite, got " << x(i, j) << " at index ";
        if (x.cols() == 1)
          os << i;
        else
          os << "(" << i << ", " << j << ")";
        throw InvalidArgument(os.str());
      }
    }
  }
}

}  // namespace detail
}  // namespace finger_lq
