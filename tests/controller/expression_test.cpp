#include "controller/expression.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ipamacs::controller {
namespace {

TEST(Expression, EvaluatesInTWithMathHFunctions) {
  EXPECT_DOUBLE_EQ(Expression("0.5*sin(5*t)")(0.3), 0.5 * std::sin(1.5));
  EXPECT_DOUBLE_EQ(Expression("pow(t, 3) + fmod(t, 0.25)")(1.1),
                   std::pow(1.1, 3) + std::fmod(1.1, 0.25));
  EXPECT_DOUBLE_EQ(Expression("fabs(t - 2) + floor(t) + ceil(t)")(1.5), 0.5 + 1 + 2);
  EXPECT_DOUBLE_EQ(Expression("atan2(1, t) + hypot(3, 4)")(1.0), std::atan2(1.0, 1.0) + 5.0);
  EXPECT_DOUBLE_EQ(Expression("exp(-t) * log10(100) + sqrt(t) + log(e)")(4.0),
                   std::exp(-4.0) * 2 + 2 + 1);
  EXPECT_DOUBLE_EQ(Expression("2*pi*t")(1.0), 2 * M_PI);
  EXPECT_DOUBLE_EQ(Expression("_pi")(0.0), M_PI);
  EXPECT_DOUBLE_EQ(Expression(" 1.5e-3 * t ")(2.0), 3e-3);  // scientific notation survives 'e'
  EXPECT_DOUBLE_EQ(Expression("-1")(7.0), -1.0);
  EXPECT_DOUBLE_EQ(Expression("abs(t-1)")(0.25), 0.75);
}

TEST(Expression, ErrorsNameTheTokenAndColumn) {
  try {
    Expression bad("0.5*sin(5*x)");
    FAIL() << "expected an error";
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.column(), 11);
    EXPECT_EQ(e.token(), "x");
    EXPECT_NE(std::string(e.what()).find("unknown name 'x'"), std::string::npos);
  }
  try {
    Expression bad("sinn(t)");
    FAIL() << "expected an error";
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.column(), 1);
    EXPECT_NE(std::string(e.what()).find("sinn"), std::string::npos);
  }
  try {
    Expression bad("sin(2*t");
    FAIL() << "expected an error";
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.column(), 8);  // just past the end
  }
  EXPECT_THROW(Expression(""), ExpressionError);
}

TEST(Expression, MovableAndIndependent) {
  Expression a("t*2");
  Expression b = std::move(a);
  EXPECT_DOUBLE_EQ(b(3.0), 6.0);
  Expression c("t+1");
  EXPECT_DOUBLE_EQ(c(1.0), 2.0);
  EXPECT_DOUBLE_EQ(b(1.0), 2.0);
}

}  // namespace
}  // namespace ipamacs::controller
