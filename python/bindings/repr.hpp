#pragma once
// The __repr__ of the bound classes: Name(field=value, ...) with the fields that matter, short.
// Numbers in 6 significant digits, short vectors in full, matrices and long vectors as their shape.
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "finger_lq/fwd.hpp"

namespace finger_lq::python {

class Repr {
 public:
  explicit Repr(const char* name) {
    os_.precision(6);
    os_ << name << '(';
  }

  //! A number, a bool (True/False), a string as it is (enum names), or a vector [a, b, c].
  template <class T>
  Repr& operator()(const char* key, const T& value) {
    sep(key);
    put(value);
    return *this;
  }
  //! A matrix or vector by its shape: (rows, cols).
  template <class M>
  Repr& shape(const char* key, const M& m) {
    sep(key);
    os_ << '(' << m.rows() << ", " << m.cols() << ')';
    return *this;
  }
  //! A quoted string.
  Repr& quoted(const char* key, const std::string& s) {
    sep(key);
    os_ << '\'' << s << '\'';
    return *this;
  }
  std::string str() const { return os_.str() + ")"; }

 private:
  static constexpr Eigen::Index kMaxShown = 8;  // longer vectors are shown by their size

  void sep(const char* key) {
    if (!first_) os_ << ", ";
    first_ = false;
    os_ << key << '=';
  }
  void put(bool v) { os_ << (v ? "True" : "False"); }
  void put(const char* s) { os_ << s; }
  void put(const std::string& s) { os_ << s; }
  template <class T>
  std::enable_if_t<std::is_arithmetic_v<T>> put(T v) {
    os_ << v;
  }
  template <class T>
  void put(const std::vector<T>& v) {
    os_ << '[';
    for (std::size_t i = 0; i < v.size(); ++i) os_ << (i ? ", " : "") << v[i];
    os_ << ']';
  }
  template <class Derived>
  void put(const Eigen::MatrixBase<Derived>& v) {
    if (v.cols() != 1 || v.size() > kMaxShown) {
      os_ << "<(" << v.rows() << ", " << v.cols() << ")>";
      return;
    }
    os_ << '[';
    for (Eigen::Index i = 0; i < v.size(); ++i) os_ << (i ? ", " : "") << v(i);
    os_ << ']';
  }

  std::ostringstream os_;
  bool first_ = true;
};

}  // namespace finger_lq::python
