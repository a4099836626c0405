#pragma once
// A math expression in the time variable t [s], evaluated with muparser
// (docs/file_formats.md#patterns): the C <math.h> functions (sin … atan2, exp, log, log10, sqrt,
// pow, fabs, floor, ceil, fmod, hypot, …), the operators + − * / ^, and the constants pi and e
// (also muparser's _pi and _e). Unknown functions or variables are errors that
// name the token and its column.
//
//   Expression u("6*sin(2*pi*t)");
//   double volts = u(0.25);   // 6

#include <memory>
#include <stdexcept>
#include <string>

namespace ipamacs::controller {

/// A parse or evaluation error; column() is 1-based within the expression text.
class ExpressionError : public std::runtime_error {
 public:
  ExpressionError(const std::string& message, int column, std::string token)
      : std::runtime_error(message), column_(column), token_(std::move(token)) {}
  int column() const { return column_; }
  const std::string& token() const { return token_; }

 private:
  int column_;
  std::string token_;
};

class Expression {
 public:
  /// Parses `text` and evaluates it once at t = 0 to surface every error now.
  /// Throws ExpressionError.
  explicit Expression(const std::string& text);
  ~Expression();
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  Expression(const Expression&) = delete;
  Expression& operator=(const Expression&) = delete;

  /// Value at time t [s]. Not thread-safe per object (muparser keeps state).
  double operator()(double t) const;
  const std::string& text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::controller
