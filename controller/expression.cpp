#include "controller/expression.h"

#include <muParser.h>

#include <algorithm>
#include <cmath>

namespace ipamacs::controller {
namespace {

// <math.h> functions muparser does not define itself.
double f_pow(double a, double b) { return std::pow(a, b); }
double f_fmod(double a, double b) { return std::fmod(a, b); }
double f_atan2(double a, double b) { return std::atan2(a, b); }
double f_hypot(double a, double b) { return std::hypot(a, b); }
double f_fmin(double a, double b) { return std::fmin(a, b); }
double f_fmax(double a, double b) { return std::fmax(a, b); }
double f_fdim(double a, double b) { return std::fdim(a, b); }
double f_copysign(double a, double b) { return std::copysign(a, b); }
double f_remainder(double a, double b) { return std::remainder(a, b); }
double f_fabs(double a) { return std::fabs(a); }
double f_floor(double a) { return std::floor(a); }
double f_ceil(double a) { return std::ceil(a); }
double f_trunc(double a) { return std::trunc(a); }
double f_round(double a) { return std::round(a); }
double f_cbrt(double a) { return std::cbrt(a); }
double f_exp2(double a) { return std::exp2(a); }
double f_expm1(double a) { return std::expm1(a); }
double f_log1p(double a) { return std::log1p(a); }
double f_erf(double a) { return std::erf(a); }
double f_erfc(double a) { return std::erfc(a); }
double f_tgamma(double a) { return std::tgamma(a); }
double f_lgamma(double a) { return std::lgamma(a); }

}  // namespace

struct Expression::Impl {
  std::string text;
  double t = 0.0;
  mu::Parser parser;
};

Expression::Expression(const std::string& text) : impl_(std::make_unique<Impl>()) {
  impl_->text = text;
  mu::Parser& p = impl_->parser;
  try {
    p.DefineVar("t", &impl_->t);
    p.DefineConst("pi", M_PI);
    p.DefineConst("e", M_E);
    p.DefineFun("pow", f_pow);
    p.DefineFun("fmod", f_fmod);
    p.DefineFun("atan2", f_atan2);
    p.DefineFun("hypot", f_hypot);
    p.DefineFun("fmin", f_fmin);
    p.DefineFun("fmax", f_fmax);
    p.DefineFun("fdim", f_fdim);
    p.DefineFun("copysign", f_copysign);
    p.DefineFun("remainder", f_remainder);
    p.DefineFun("fabs", f_fabs);
    p.DefineFun("floor", f_floor);
    p.DefineFun("ceil", f_ceil);
    p.DefineFun("trunc", f_trunc);
    p.DefineFun("round", f_round);
    p.DefineFun("cbrt", f_cbrt);
    p.DefineFun("exp2", f_exp2);
    p.DefineFun("expm1", f_expm1);
    p.DefineFun("log1p", f_log1p);
    p.DefineFun("erf", f_erf);
    p.DefineFun("erfc", f_erfc);
    p.DefineFun("tgamma", f_tgamma);
    p.DefineFun("lgamma", f_lgamma);
    p.SetExpr(text);
    p.Eval();
  } catch (const mu::Parser::exception_type& e) {
    // muparser may report a position past the end (a missing ')'): point just after it.
    const int column = static_cast<int>(std::min<std::size_t>(e.GetPos(), text.size())) + 1;
    std::string message = e.GetMsg();
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN) {
      message = "unknown name '" + e.GetToken() +
                "' (only the variable t, the constants pi "
                "and e, and the <math.h> functions are defined)";
    }
    throw ExpressionError(message, column, e.GetToken());
  }
}

Expression::~Expression() = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;

double Expression::operator()(double t) const {
  impl_->t = t;
  return impl_->parser.Eval();
}

const std::string& Expression::text() const { return impl_->text; }

}  // namespace ipamacs::controller
