#pragma once
//! The two exception types the library throws. Both derive from the standard ones (a caller may
//! catch std::invalid_argument / std::runtime_error), and each can say more than its message where
//! the thrower knows it: the field of a bad input, the rank of a rank loss. The Python bindings raise
//! them as finger_lq.InvalidArgument (a ValueError) and finger_lq.NumericalError (a RuntimeError)
//! with these as attributes. The library never prints, aborts or exits. The helpers that build the
//! messages are compiled once (cpp/src/errors.cpp).
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace finger_lq {

//! Bad input: a wrong size, a non-positive length or mass, NaN/Inf, an unknown option.
//! The message names the function or field, what was expected and what came.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
  //! `field`: the offending field, argument or task-file key as the message names it ("masses", "x",
  //! "timing.dt").
  InvalidArgument(const std::string& message, std::string field)
      : std::invalid_argument(message), field_(std::move(field)) {}
  //! The offending field; empty where the thrower named none.
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

//! A numerical failure on valid-looking input: a singular constraint Jacobian, a KKT
//! system that cannot be factorised, a non-finite intermediate result.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  //! `quantity`: what failed ("J_Phi", "Gamma", "Rbar", ...); for a rank loss, the rank found and the
  //! rank needed.
  NumericalError(const std::string& message, std::string quantity, int rank = -1, int expected_rank = -1)
      : std::runtime_error(message), quantity_(std::move(quantity)), rank_(rank), expected_rank_(expected_rank) {}
  //! What failed; empty where the thrower named nothing.
  const std::string& quantity() const noexcept { return quantity_; }
  //! The rank found, for a rank loss; -1 otherwise.
  int rank() const noexcept { return rank_; }
  //! The rank needed, for a rank loss; -1 otherwise.
  int expected_rank() const noexcept { return expected_rank_; }

 private:
  std::string quantity_;
  int rank_ = -1;
  int expected_rank_ = -1;
};

namespace detail {

//! A number as it should read in an error message (shortest round-trip-ish form).
std::string fmt(double v);

//! Throws InvalidArgument(message) unless ok.
void require(bool ok, const std::string& message);

//! The same, naming the offending field (InvalidArgument::field()).
void require(bool ok, const std::string& message, const std::string& field);

//! Throws InvalidArgument "<where>: <field> must have size <expected>, got <actual>".
void require_size(long actual, long expected, const char* where, const char* field);

//! Throws InvalidArgument "<where>: <field> must be finite, got <value> at index <i>" (or "(i, j)" for a
//! matrix); require_finite's out-of-line half.
[[noreturn]] void throw_not_finite(const char* where, const char* field, double value, long i, long j, bool matrix);

//! Throws InvalidArgument if any coefficient is NaN or Inf.
template <class Derived>
void require_finite(const Derived& x, const char* where, const char* field) {
  for (long j = 0; j < x.cols(); ++j)
    for (long i = 0; i < x.rows(); ++i)
      if (!std::isfinite(x(i, j))) throw_not_finite(where, field, x(i, j), i, j, x.cols() != 1);
}

}  // namespace detail
}  // namespace finger_lq
