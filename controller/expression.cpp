#include "controller/expression.h"

#include <muParser.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace ipamacs::controller {
namespace {

// <math.h> functions muparser does not define itself.
using Unary = double (*)(double);
using Binary = double (*)(double, double);
constexpr std::pair<const char*, Unary> kUnary[] = {
    {"fabs", [](double a) { return std::fabs(a); }},
    {"floor", [](double a) { return std::floor(a); }},
    {"ceil", [](double a) { return std::ceil(a); }},
    {"trunc", [](double a) { return std::trunc(a); }},
    {"round", [](double a) { return std::round(a); }},
    {"cbrt", [](double a) { return std::cbrt(a); }},
    {"exp2", [](double a) { return std::exp2(a); }},
    {"expm1", [](double a) { return std::expm1(a); }},
    {"log1p", [](double a) { return std::log1p(a); }},
    {"erf", [](double a) { return std::erf(a); }},
    {"erfc", [](double a) { return std::erfc(a); }},
    {"tgamma", [](double a) { return std::tgamma(a); }},
    {"lgamma", [](double a) { return std::lgamma(a); }},
};
constexpr std::pair<const char*, Binary> kBinary[] = {
    {"pow", [](double a, double b) { return std::pow(a, b); }},
    {"fmod", [](double a, double b) { return std::fmod(a, b); }},
    {"atan2", [](double a, double b) { return std::atan2(a, b); }},
    {"hypot", [](double a, double b) { return std::hypot(a, b); }},
    {"fmin", [](double a, double b) { return std::fmin(a, b); }},
    {"fmax", [](double a, double b) { return std::fmax(a, b); }},
    {"fdim", [](double a, double b) { return std::fdim(a, b); }},
    {"copysign", [](double a, double b) { return std::copysign(a, b); }},
    {"remainder", [](double a, double b) { return std::remainder(a, b); }},
};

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
    // muparser's own _pi and _e are truncated (3.141592653589); make them exact.
    p.DefineConst("_pi", M_PI);
    p.DefineConst("_e", M_E);
    for (const auto& [name, f] : kUnary) p.DefineFun(name, f);
    for (const auto& [name, f] : kBinary) p.DefineFun(name, f);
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
