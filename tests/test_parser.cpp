// The formula parser (docs/spec.md §2 "Formula syntax") and the CPU reference
// interval arithmetic it folds constants with (engine/interval/interval.h):
//  - Parser*: every kind of malformed formula is rejected with the exact
//    reason and column, and the caret of what() sits under that column;
//    precedence and associativity, checked by evaluating at a point.
//  - Dag*: hash-consing (one node per common subexpression), constant folding
//    (a folded constant encloses the exact value), integer vs real powers.
//  - CpuInterval*: the enclosure property of eval_interval against eval_point
//    on seeded random boxes, for every op, and the tightness of a few rules.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "ops/ops.h"
#include "util/error.h"

namespace {

using namespace beamcast;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPiD = 3.141592653589793116;  // nearest double to pi
constexpr double kED = 2.718281828459045091;   // nearest double to e

// ---------------------------------------------------------------------------
// Malformed formulas
// ---------------------------------------------------------------------------

struct BadFormula {
  std::string formula;
  std::string reason;
  int column;
};

const char* const kExpectedOperand = "expected a number, variable, function or '('";
const char* const kExpectedOperator = "expected an operator or the end of the formula";
const char* const kNoVariable = "the formula does not depend on x, y or z";
const char* const kLayout = "tabs and line breaks are not allowed in a formula";

const std::vector<BadFormula>& bad_formulas() {
  static const std::vector<BadFormula> cases = {
      // Missing operands.
      {"1 + * x", kExpectedOperand, 5},
      {"", kExpectedOperand, 1},
      {"   ", kExpectedOperand, 4},
      {"x + y -", kExpectedOperand, 8},
      {"x ** 2", kExpectedOperand, 4},
      {"x^^2", kExpectedOperand, 3},
      {"x ^", kExpectedOperand, 4},
      {"()", kExpectedOperand, 2},
      {")x", kExpectedOperand, 1},
      {"x + ,", kExpectedOperand, 5},
      {"min(x,)", kExpectedOperand, 7},
      {"x / ", kExpectedOperand, 5},
      // Unary '+'.
      {"+x", "unary '+' is not supported", 1},
      {"x * +y", "unary '+' is not supported", 5},
      {"x + + y", "unary '+' is not supported", 5},
      // Names.
      {"x + foo", "unknown name 'foo'", 5},
      {"X + y", "unknown name 'X'", 1},
      {"sqrt2(x)", "unknown name 'sqrt2'", 1},
      {"2*pi2*x", "unknown name 'pi2'", 3},
      {"_a + x", "unknown name '_a'", 1},
      {"R*x", "unknown name 'R'", 1},  // no params given
      // Internal op names are not functions.
      {"neg(x)", "unknown name 'neg'", 1},
      {"powi(x)", "unknown name 'powi'", 1},
      {"x + const", "unknown name 'const'", 5},
      // Function without '('.
      {"sqrt x", "expected '(' after function 'sqrt'", 6},
      {"x + sin", "expected '(' after function 'sin'", 8},
      {"max + x", "expected '(' after function 'max'", 5},
      // Wrong arity: too many, too few.
      {"x + sqrt(x, y)", "function 'sqrt' takes 1 argument, got 2", 5},
      {"atan(x, y, z)", "function 'atan' takes 1 argument, got 3", 1},
      {"max(x, y, z)", "function 'max' takes 2 arguments, got 3", 1},
      {"sqrt()", "function 'sqrt' takes 1 argument, got 0", 1},
      {"min(x)", "function 'min' takes 2 arguments, got 1", 1},
      {"x*pow(x)", "function 'pow' takes 2 arguments, got 1", 3},
      {"y - min()", "function 'min' takes 2 arguments, got 0", 5},
      // Unclosed / stray parentheses.
      {"(x + y", "expected ')' to close the '(' at column 1", 7},
      {"x * (y + (z", "expected ')' to close the '(' at column 10", 12},
      {"(x + y   ", "expected ')' to close the '(' at column 1", 10},
      {"(x y)", "expected ')'", 4},
      {"sqrt(x", "expected ',' or ')' in the arguments of 'sqrt'", 7},
      {"min(x y)", "expected ',' or ')' in the arguments of 'min'", 7},
      {"x + y)", "unexpected ')'", 6},
      {"x)", "unexpected ')'", 2},
      {"(x))", "unexpected ')'", 4},
      // Trailing garbage.
      {"x y", kExpectedOperator, 3},
      {"2x", kExpectedOperator, 2},
      {"x.y", kExpectedOperator, 2},
      {"sin(x)(y)", kExpectedOperator, 7},
      {"x # y", kExpectedOperator, 3},
      // Malformed numbers.
      {"1e", "malformed number (exponent without digits)", 1},
      {"x + 1e", "malformed number (exponent without digits)", 5},
      {"1e+ * x", "malformed number (exponent without digits)", 1},
      {"x*2.5E-", "malformed number (exponent without digits)", 3},
      {"1.2.3 + x", "malformed number '1.2.3'", 1},
      {"x + .", "malformed number '.'", 5},
      {"x - 1..", "malformed number '1..'", 5},
      {"x --", kExpectedOperand, 5},
      {".e5", "malformed number '.e5'", 1},
      {"x + .e5", "malformed number '.e5'", 5},
      {"x*.E-3", "malformed number '.E'", 3},
      {"x + 2.5.", "malformed number '2.5.'", 5},
      {"x + ..5", "malformed number '..5'", 5},
      // Integer exponents past kMaxIntPower (an error, not a real power).
      {"x^1e10", "integer exponent 10000000000 is too large (at most 1073741824 in magnitude)", 2},
      {"x + pow(y, -2e9)", "integer exponent -2000000000 is too large (at most 1073741824 in magnitude)", 5},
      // Numbers out of range.
      {"1e999 + x", "number '1e999' is out of range", 1},
      {"x^1e400", "number '1e400' is out of range", 3},
      // Bad characters.
      {"x + #", "unexpected character '#'", 5},
      {"$x", "unexpected character '$'", 1},
      {"x * $", "unexpected character '$'", 5},
      {"x + y = 0", "expected an operator or the end of the formula", 7},
      {"x + (y; z)", "expected ')'", 7},
      {"x + ;", "unexpected character ';'", 5},
      // Layout characters.
      {"x +\ty", kLayout, 4},
      {"\tx", kLayout, 1},
      {"x\n+ y", kLayout, 2},
      {"x + y\t\n", kLayout, 6},
      // Constant domain errors, folded at parse time (column of the op).
      {"sqrt(-1) + x", "'sqrt' is undefined for these constant arguments", 1},
      {"log(0) + x", "'log' is undefined for these constant arguments", 1},
      {"x*log(-2)", "'log' is undefined for these constant arguments", 3},
      {"x + 1/0", "'div' is undefined for these constant arguments", 6},
      {"x + 5/(2 - 2)", "'div' is undefined for these constant arguments", 6},
      {"x + (-2)^0.5", "'pow' is undefined for these constant arguments", 9},
      {"x + pow(0, 0.5)", "'pow' is undefined for these constant arguments", 5},
      {"x + 0^-1", "'powi' is undefined for these constant arguments", 6},
      // No variable at all.
      {"1 + 2", kNoVariable, 1},
      {"pi*e", kNoVariable, 1},
      {"sin(1)", kNoVariable, 1},
  };
  return cases;
}

// Parses `f`, expecting a ParseError; returns it (and a failure if none).
std::optional<ParseError> parse_error(const std::string& f,
                                      const std::map<std::string, double>& params = {}) {
  try {
    Expr e = parse(f, params);
    ADD_FAILURE() << "accepted a malformed formula: \"" << f << "\"\n" << to_string(e);
  } catch (const ParseError& err) {
    return err;
  } catch (const std::exception& other) {
    ADD_FAILURE() << "\"" << f << "\" threw something other than ParseError: " << other.what();
  }
  return std::nullopt;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  for (std::string line; std::getline(is, line);) out.push_back(line);
  return out;
}

TEST(ParserErrors, AtLeastTwentyFiveCases) { EXPECT_GE(bad_formulas().size(), 25u); }

TEST(ParserErrors, ExactReasonAndColumn) {
  for (const BadFormula& c : bad_formulas()) {
    SCOPED_TRACE("formula \"" + c.formula + "\"");
    auto err = parse_error(c.formula);
    if (!err) continue;
    EXPECT_EQ(err->reason(), c.reason);
    EXPECT_EQ(err->column(), c.column);
    EXPECT_EQ(err->kind(), ErrorKind::Parse);
    EXPECT_EQ(err->exit_code(), 3);
  }
}

// what() is "REASON at column N", then the formula and a caret line, each
// indented by two spaces; the caret sits under column N.
TEST(ParserErrors, CaretSitsUnderTheColumn) {
  for (const BadFormula& c : bad_formulas()) {
    SCOPED_TRACE("formula \"" + c.formula + "\"");
    auto err = parse_error(c.formula);
    if (!err) continue;
    const std::string what = err->what();
    // The formula itself may hold a line break (rejected); check the others.
    if (c.formula.find('\n') != std::string::npos) {
      EXPECT_NE(what.find(c.reason), std::string::npos) << what;
      continue;
    }
    auto lines = split_lines(what);
    ASSERT_EQ(lines.size(), 3u) << what;
    EXPECT_EQ(lines[0], c.reason + " at column " + std::to_string(c.column));
    EXPECT_EQ(lines[1], "  " + c.formula);
    const std::string& caret = lines[2];
    ASSERT_FALSE(caret.empty());
    EXPECT_EQ(caret.back(), '^') << what;
    EXPECT_EQ(caret.find('^'), caret.size() - 1) << "one caret only:\n" << what;
    EXPECT_EQ(caret.find_first_not_of(' '), caret.size() - 1) << "spaces before the caret:\n" << what;
    // Column N (1-based) of the formula is at index 2 + N - 1 of its line.
    EXPECT_EQ(caret.size() - 1, 2u + static_cast<size_t>(c.column) - 1) << what;
    if (static_cast<size_t>(c.column) <= c.formula.size()) {
      EXPECT_EQ(lines[1][caret.size() - 1], c.formula[c.column - 1]) << what;
    }
  }
}

TEST(ParserErrors, CaretExampleFromTheBrief) {
  auto err = parse_error("1 + * x");
  ASSERT_TRUE(err);
  EXPECT_STREQ(err->what(),
               "expected a number, variable, function or '(' at column 5\n"
               "  1 + * x\n"
               "      ^");
}

TEST(ParserErrors, ParamsDoNotMakeAConstantFormulaValid) {
  auto err = parse_error("R^2 - 1", {{"R", 1.5}});
  ASSERT_TRUE(err);
  EXPECT_EQ(err->reason(), kNoVariable);
  EXPECT_EQ(err->column(), 1);
}

TEST(ParserErrors, ParamDomainErrorIsFolded) {
  auto err = parse_error("x + sqrt(R)", {{"R", -1.0}});
  ASSERT_TRUE(err);
  EXPECT_EQ(err->reason(), "'sqrt' is undefined for these constant arguments");
  EXPECT_EQ(err->column(), 5);
}

// ---------------------------------------------------------------------------
// Precedence and associativity, by evaluation
// ---------------------------------------------------------------------------

struct PointCase {
  std::string formula;
  double x, y, z;
  double expected;
};

double rel_err(double got, double want) {
  if (got == want) return 0.0;
  return std::fabs(got - want) / std::fmax(std::fabs(want), 1e-300);
}

TEST(ParserPrecedence, EvaluatesAsHandComputed) {
  const std::vector<PointCase> cases = {
      {"-x^2", 3, 0, 0, -9.0},                      // -(x^2), not (-x)^2
      {"-x^2 + y", 3, 1, 0, -8.0},
      {"x*2^3^2", 1.5, 0, 0, 1.5 * 512.0},          // 2^(3^2) = 512, not (2^3)^2 = 64
      {"x^3^2", 2, 0, 0, 512.0},
      {"(x^3)^2", 2, 0, 0, 64.0},
      {"x/y/z", 7, 3, 5, (7.0 / 3.0) / 5.0},        // left-associative
      {"x/(y/z)", 7, 3, 5, 7.0 / (3.0 / 5.0)},
      {"x - y - z", 10, 3, 2, 5.0},                 // (10 - 3) - 2
      {"x - (y - z)", 10, 3, 2, 9.0},
      {"2*-x", 3, 0, 0, -6.0},
      {"x*-y*z", 2, 3, 5, -30.0},
      {"--x", 4, 0, 0, 4.0},
      {"-x - -y", 4, 6, 0, 2.0},
      {"x^-1", 4, 0, 0, 0.25},                      // x^(-1)
      {"x^-y", 2, 3, 0, 0.125},
      {"x^-y^2", 2, 1.5, 0, std::pow(2.0, -2.25)},  // x^(-(y^2))
      {"-2^2 + x", 0, 0, 0, -4.0},
      {"x + y*z", 1, 2, 3, 7.0},
      {"x*y + z", 1, 2, 3, 5.0},
      {"(x + y)*z", 1, 2, 3, 9.0},
      {"x*y^2", 3, 2, 0, 12.0},
      {"x/y*z", 8, 2, 3, 12.0},                      // (x/y)*z
      {"x - y + z", 1, 2, 3, 2.0},
      {"2^x^y", 3, 2, 0, 512.0},                    // 2^(3^2)
      {"  x   *   ( y + z )  ", 2, 3, 4, 14.0},
      {"1e-3*x + 2.5E2*y + .5*z", 1000, 1, 2, 1.0 + 250.0 + 1.0},
      {"x*3.", 2, 0, 0, 6.0},
      // Functions.
      {"sqrt(x) + exp(y) - log(z)", 4, 0.5, 3, 2.0 + std::exp(0.5) - std::log(3.0)},
      {"sin(x)*cos(y) + tan(z)", 0.3, 0.7, 1.1, std::sin(0.3) * std::cos(0.7) + std::tan(1.1)},
      {"atan(x) + abs(y) + min(x, y) + max(y, z)", 0.5, -2, 1,
       std::atan(0.5) + 2.0 - 2.0 + 1.0},
      {"pow(x, y)", 2, 0.5, 0, std::sqrt(2.0)},
      {"pow(x, 3) - z", 1.5, 0, 1, 1.5 * 1.5 * 1.5 - 1.0},
      {"x^0.5", 9, 0, 0, 3.0},
      {"sqrt(x^2 + y^2 + z^2) - 1", 2, 3, 6, 6.0},
      {"-sin(x)^2 + cos(x)^2", 0.4, 0, 0, std::cos(0.8)},
      {"exp(-x^2)", 1.5, 0, 0, std::exp(-2.25)},
      {"min(max(x, y), z)", 1, 5, 3, 3.0},
      // Constants.
      {"x*pi", 1, 0, 0, kPiD},
      {"x*pi + e", 2, 0, 0, 2.0 * kPiD + kED},
      {"e^x", 1, 0, 0, kED},
      {"x^2/2 + 1/3*y", 2, 3, 0, 2.0 + 1.0},
  };
  for (const PointCase& c : cases) {
    SCOPED_TRACE("formula \"" + c.formula + "\"");
    Expr e = parse(c.formula);
    double v = eval_point(e, c.x, c.y, c.z);
    EXPECT_LE(rel_err(v, c.expected), 1e-14) << "got " << v << ", want " << c.expected << "\n"
                                             << to_string(e);
  }
}

// The number forms docs/spec.md §2 allows, each with its value.
TEST(ParserNumbers, ValidFormsAndTheirValues) {
  struct C {
    const char* text;
    double value;
  };
  for (C c : {C{"1.", 1.0}, C{".5", 0.5}, C{"1e-3", 1e-3}, C{"1E+3", 1e3}, C{"5.e2", 500.0}, C{"0.25e1", 2.5},
              C{"007", 7.0}, C{".5E-1", 0.05}}) {
    SCOPED_TRACE(c.text);
    EXPECT_DOUBLE_EQ(eval_point(parse(std::string("x*0 + ") + c.text), 0, 0, 0), c.value);
  }
}

int count_op(const Expr& e, Op op);  // (the DAG's section, below)

TEST(ParserPrecedence, ParamsAreLeavesWithTheirValuesInTheExpr) {
  Expr e = parse("x^2 + y^2 + z^2 - R^2", {{"R", 1.5}});
  EXPECT_EQ(eval_point(e, 1, 1, 0), 2.0 - 2.25);
  // The parameter is a leaf, not folded into a constant: its square is a
  // node of the DAG, one parameter slot whose value the host folds.
  EXPECT_EQ(count_op(e, Op::Const), 0) << to_string(e);
  ASSERT_EQ(count_op(e, Op::Param), 1) << to_string(e);
  EXPECT_EQ(e.param_names, std::vector<std::string>{"R"});
  EXPECT_EQ(e.param_values, std::vector<double>{1.5});
  const ParamSlots slots = param_slots(e);
  ASSERT_EQ(slots.nodes.size(), 1u);
  EXPECT_EQ(e.nodes[slots.nodes[0]].op, Op::PowI);
  const std::vector<Interval> v = slot_values(e, slots);
  EXPECT_EQ(v.at(0).lo, 2.25);
  EXPECT_EQ(v.at(0).hi, 2.25);
  // Hash-consing treats a parameter as a leaf: R*R and R^2 of one R share it.
  Expr shared = parse("R*x + R*y + S", {{"R", 2.0}, {"S", 1.0}});
  EXPECT_EQ(count_op(shared, Op::Param), 2) << to_string(shared);
  // In an exponent a parameter's value is folded (an integer power or a real one).
  Expr pw = parse("x^n + y", {{"n", 3.0}});
  EXPECT_EQ(count_op(pw, Op::PowI), 1) << to_string(pw);
  EXPECT_EQ(count_op(pw, Op::Param), 0) << to_string(pw);
  EXPECT_TRUE(pw.param_structural.at(0));

  Expr torus = parse("(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2)", {{"R", 1.0}, {"r", 0.4}});
  auto torus_d = [](double x, double y, double z) {
    double a = x * x + y * y + z * z + 1.0 - 0.16;
    return a * a - 4.0 * (x * x + y * y);
  };
  for (double x : {-1.2, 0.0, 0.7})
    for (double y : {-0.3, 1.4})
      for (double z : {0.0, 0.25}) EXPECT_NEAR(eval_point(torus, x, y, z), torus_d(x, y, z), 1e-12);

  // Parameter names with digits and underscores; x, y, z are variables even
  // when a parameter of that name exists.
  Expr p = parse("b_2*x + y", {{"b_2", -3.5}, {"y", 100.0}});
  EXPECT_EQ(eval_point(p, 2, 1, 0), -7.0 + 1.0);
}

TEST(ParserPrecedence, PiAndEEncloseTheExactConstants) {
  for (const char* f : {"x + pi", "x + e"}) {
    SCOPED_TRACE(f);
    Expr e = parse(f);
    const Node* c = nullptr;
    for (const Node& n : e.nodes)
      if (n.op == Op::Const) c = &n;
    ASSERT_NE(c, nullptr);
    double mid = std::string(f) == "x + pi" ? kPiD : kED;
    // The nearest double is within half an ulp of the constant, so its two
    // neighbours enclose the constant itself.
    EXPECT_LT(c->lo, mid);
    EXPECT_GT(c->hi, mid);
    EXPECT_EQ(c->lo, std::nextafter(mid, 0.0));
    EXPECT_EQ(c->hi, std::nextafter(mid, 4.0));
    EXPECT_EQ(eval_point(e, 0, 0, 0), mid);
  }
  // pi's enclosure, in long double: pi = 3.14159265358979323846264...
  Expr e = parse("x*pi");
  for (const Node& n : e.nodes)
    if (n.op == Op::Const) {
      EXPECT_LT(static_cast<long double>(n.lo), 3.14159265358979323846264L);
      EXPECT_GT(static_cast<long double>(n.hi), 3.14159265358979323846264L);
    }
}

// ---------------------------------------------------------------------------
// The DAG
// ---------------------------------------------------------------------------

int count_op(const Expr& e, Op op) {
  int k = 0;
  for (const Node& n : e.nodes) k += n.op == op;
  return k;
}

const Node& root(const Expr& e) { return e.nodes.at(static_cast<size_t>(e.root)); }

// Topological order, no dead nodes, the root last.
void expect_well_formed(const Expr& e) {
  ASSERT_FALSE(e.nodes.empty());
  EXPECT_EQ(e.root, static_cast<int>(e.nodes.size()) - 1) << to_string(e);
  std::vector<int> users(e.nodes.size(), 0);
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    int arity = info(n.op).arity;
    if (arity >= 1) {
      EXPECT_GE(n.a, 0) << to_string(e);
      EXPECT_LT(n.a, static_cast<int>(i)) << to_string(e);
      if (n.a >= 0) ++users[n.a];
    } else {
      EXPECT_EQ(n.a, -1);
    }
    if (arity == 2) {
      EXPECT_GE(n.b, 0) << to_string(e);
      EXPECT_LT(n.b, static_cast<int>(i)) << to_string(e);
      if (n.b >= 0) ++users[n.b];
    } else {
      EXPECT_EQ(n.b, -1) << to_string(e);
    }
  }
  for (size_t i = 0; i + 1 < e.nodes.size(); ++i) EXPECT_GT(users[i], 0) << "dead node v" << i << "\n" << to_string(e);
}

TEST(DagShape, WellFormedForManyFormulas) {
  for (const char* f : {"x", "x + 2*3", "(x+y)*(x+y)", "x*y + y*x", "sqrt(x^2 + y^2) - 1",
                        "(x^2 + y^2 + z^2 + 1 - 0.16)^2 - 4*(x^2 + y^2)", "min(x, y) + max(y, x)",
                        "sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)", "((x))", "2*3 + x*0 + 1/3*y"}) {
    SCOPED_TRACE(f);
    expect_well_formed(parse(f));
  }
}

TEST(DagSharing, CommonSubexpressionIsOneNode) {
  Expr e = parse("(x+y)*(x+y)");
  EXPECT_EQ(count_op(e, Op::Add), 1) << to_string(e);
  EXPECT_EQ(count_op(e, Op::VarX), 1);
  EXPECT_EQ(count_op(e, Op::VarY), 1);
  EXPECT_EQ(root(e).op, Op::Mul);
  EXPECT_EQ(root(e).a, root(e).b);
  EXPECT_EQ(e.nodes.size(), 4u) << to_string(e);
}

TEST(DagSharing, CommutativeArgumentsAreOrdered) {
  Expr e = parse("x*y + y*x");
  EXPECT_EQ(count_op(e, Op::Mul), 1) << to_string(e);
  EXPECT_EQ(root(e).op, Op::Add);
  EXPECT_EQ(root(e).a, root(e).b);

  Expr m = parse("min(x, y) - min(y, x) + max(z, x)*max(x, z)");
  EXPECT_EQ(count_op(m, Op::Min), 1) << to_string(m);
  EXPECT_EQ(count_op(m, Op::Max), 1) << to_string(m);

  Expr a = parse("(y + z)/(z + y)");
  EXPECT_EQ(count_op(a, Op::Add), 1) << to_string(a);
}

TEST(DagSharing, NonCommutativeArgumentsAreNotMerged) {
  Expr e = parse("(x - y)*(y - x)");
  EXPECT_EQ(count_op(e, Op::Sub), 2) << to_string(e);
  Expr d = parse("x/y + y/x");
  EXPECT_EQ(count_op(d, Op::Div), 2) << to_string(d);
  Expr p = parse("pow(x, y) + pow(y, x)");
  EXPECT_EQ(count_op(p, Op::Pow), 2) << to_string(p);
}

TEST(DagSharing, SharedAcrossFunctionsAndPowers) {
  Expr e = parse("sin(x^2) + cos(x^2) + sin(x*x) + x^2");
  EXPECT_EQ(count_op(e, Op::PowI), 1) << to_string(e);
  EXPECT_EQ(count_op(e, Op::Sin), 2) << to_string(e);  // sin(x^2) and sin(x*x) differ
  EXPECT_EQ(count_op(e, Op::Mul), 1) << to_string(e);
  EXPECT_EQ(count_op(e, Op::Cos), 1) << to_string(e);
  // Equal constants are one node; different ones are not.
  Expr c = parse("2*x + 2*y + 3*z");
  EXPECT_EQ(count_op(c, Op::Const), 2) << to_string(c);
}

TEST(DagFolding, ConstantProductIsOneExactConst) {
  Expr e = parse("x + 2*3");
  ASSERT_EQ(count_op(e, Op::Const), 1) << to_string(e);
  EXPECT_EQ(count_op(e, Op::Mul), 0);
  EXPECT_EQ(e.nodes.size(), 3u) << to_string(e);
  for (const Node& n : e.nodes)
    if (n.op == Op::Const) {
      EXPECT_TRUE(n.lo <= 6.0 && 6.0 <= n.hi);
      EXPECT_EQ(n.lo, 6.0);  // 2*3 is exact: no widening
      EXPECT_EQ(n.hi, 6.0);
    }
  EXPECT_EQ(root(e).op, Op::Add);
}

TEST(DagFolding, OneThirdIsEnclosedWithinTwoUlps) {
  Expr e = parse("x*(1/3)");
  ASSERT_EQ(count_op(e, Op::Const), 1) << to_string(e);
  EXPECT_EQ(count_op(e, Op::Div), 0);
  for (const Node& n : e.nodes)
    if (n.op == Op::Const) {
      // 3*lo and 3*hi are exact in long double (64-bit significand).
      EXPECT_LE(3.0L * n.lo, 1.0L) << n.lo;
      EXPECT_GE(3.0L * n.hi, 1.0L) << n.hi;
      EXPECT_LT(n.lo, n.hi);  // 1/3 is not a double
      EXPECT_LE(n.hi, std::nextafter(std::nextafter(n.lo, kInf), kInf)) << n.lo << " " << n.hi;
    }
}

TEST(DagFolding, DecimalLiteralsAreEnclosed) {
  // 0.1 is not a double: its enclosure is two neighbouring doubles.
  Expr e = parse("x + 0.1");
  for (const Node& n : e.nodes)
    if (n.op == Op::Const) {
      EXPECT_LT(n.lo, n.hi);
      EXPECT_EQ(std::nextafter(n.lo, kInf), n.hi);
      EXPECT_LT(10.0L * n.lo, 1.0L);
      EXPECT_GT(10.0L * n.hi, 1.0L);
    }
  // Exact literals stay points.
  for (const char* f : {"x + 3", "x + 2.5", "x + 1e3", "x + 0.125"}) {
    Expr p = parse(f);
    for (const Node& n : p.nodes)
      if (n.op == Op::Const) {
        EXPECT_EQ(n.lo, n.hi) << f;
      }
  }
  // 1e-999 underflows: the enclosure is [0, smallest denormal].
  Expr u = parse("x + 1e-999");
  for (const Node& n : u.nodes)
    if (n.op == Op::Const) {
      EXPECT_EQ(n.lo, 0.0);
      EXPECT_EQ(n.hi, std::numeric_limits<double>::denorm_min());
    }
}

TEST(DagFolding, FoldedFunctionsEncloseTheValue) {
  struct C {
    const char* f;
    long double exact;
  };
  for (C c : {C{"x + sqrt(2)", 1.41421356237309504880L}, C{"x + exp(1)", 2.71828182845904523536L},
              C{"x + log(10)", 2.30258509299404568402L}, C{"x + sin(1)", 0.84147098480789650665L},
              C{"x + atan(1)*4", 3.14159265358979323846L}, C{"x + 2^0.5", 1.41421356237309504880L},
              C{"x + (1/3)^2", 1.0L / 9.0L}}) {
    SCOPED_TRACE(c.f);
    Expr e = parse(c.f);
    ASSERT_EQ(count_op(e, Op::Const), 1) << to_string(e);
    for (const Node& n : e.nodes)
      if (n.op == Op::Const) {
        EXPECT_LE(static_cast<long double>(n.lo), c.exact);
        EXPECT_GE(static_cast<long double>(n.hi), c.exact);
        EXPECT_LT(n.hi - n.lo, 1e-14);
      }
  }
}

TEST(DagPowers, IntegerExponentIsPowI) {
  Expr e = parse("x^2");
  EXPECT_EQ(root(e).op, Op::PowI);
  EXPECT_EQ(root(e).n, 2);
  EXPECT_EQ(e.nodes.at(root(e).a).op, Op::VarX);
  EXPECT_EQ(count_op(e, Op::Const), 0) << "the exponent constant is not a node:\n" << to_string(e);

  Expr p3 = parse("pow(x, 3)");
  EXPECT_EQ(root(p3).op, Op::PowI);
  EXPECT_EQ(root(p3).n, 3);

  struct C {
    const char* f;
    int n;
  };
  for (C c : {C{"x^-1", -1}, C{"x^3.0", 3}, C{"x^(1+1)", 2}, C{"x^64", 64}, C{"x^-64", -64},
              C{"x^(6/2)", 3}, C{"pow(x, -2)", -2}, C{"x^2e1", 20}}) {
    SCOPED_TRACE(c.f);
    Expr ex = parse(c.f);
    EXPECT_EQ(root(ex).op, Op::PowI) << to_string(ex);
    EXPECT_EQ(root(ex).n, c.n);
  }
  // x^1 is x itself.
  Expr one = parse("x^1");
  EXPECT_EQ(root(one).op, Op::VarX);
  EXPECT_EQ(one.nodes.size(), 1u);
}

TEST(DagPowers, RealExponentIsPow) {
  Expr e = parse("x^0.5");
  EXPECT_EQ(root(e).op, Op::Pow);
  EXPECT_EQ(e.nodes.at(root(e).a).op, Op::VarX);
  EXPECT_EQ(e.nodes.at(root(e).b).op, Op::Const);
  for (const char* f : {"x^y", "pow(x, 0.5)", "x^65.5", "x^-0.5", "x^(1/3)", "x^pi", "2^x"}) {
    SCOPED_TRACE(f);
    Expr ex = parse(f);
    EXPECT_EQ(root(ex).op, Op::Pow) << to_string(ex);
    EXPECT_FALSE(ex.uses(Op::PowI));
  }
}

// Integer exponents of any size (up to kMaxIntPower) are integer powers,
// defined for every x (and x != 0 when negative), not exp(n log x).
TEST(DagPowers, LargeIntegerExponentIsPowI) {
  struct C {
    const char* f;
    int n;
  };
  for (C c : {C{"x^65", 65}, C{"x^-65", -65}, C{"x^1000", 1000}, C{"x^-3", -3}, C{"pow(x, 1001)", 1001},
              C{"x^1073741824", 1073741824}, C{"x^-1073741824", -1073741824}, C{"x^1e6", 1000000}}) {
    SCOPED_TRACE(c.f);
    Expr ex = parse(c.f);
    EXPECT_EQ(root(ex).op, Op::PowI) << to_string(ex);
    EXPECT_EQ(root(ex).n, c.n);
  }
}

// The CPU evaluators on large powers, negative bases included (a real
// power would be empty there).
TEST(CpuInterval, LargeIntegerPowers) {
  Interval r = eval_interval(parse("x^65"), {-1.01, -1.0}, {0, 0}, {0, 0});
  EXPECT_LE(r.lo, -std::pow(1.01, 65));
  EXPECT_GE(r.hi, -1.0);
  EXPECT_LT(r.hi, -0.999);
  EXPECT_NEAR(eval_point(parse("x^65"), -1.01, 0, 0), -std::pow(1.01, 65), 1e-9);
  // Repeated squaring (n > 64) still encloses: x^1000 at 1 + 2^-20, both signs.
  const double v = 1.0 + std::ldexp(1.0, -20);
  const long double exact = std::pow(static_cast<long double>(v), 1000);
  for (double s : {1.0, -1.0}) {
    Interval p = eval_interval(parse("x^1000"), {s * v, s * v}, {0, 0}, {0, 0});
    EXPECT_LE(static_cast<long double>(p.lo), exact);
    EXPECT_GE(static_cast<long double>(p.hi), exact);
    EXPECT_LT(p.hi - p.lo, 1e-12);
    Interval q = eval_interval(parse("x^1001"), {s * v, s * v}, {0, 0}, {0, 0});
    EXPECT_LE(static_cast<long double>(q.lo), s * exact * v);
    EXPECT_GE(static_cast<long double>(q.hi), s * exact * v);
  }
  // Even power over a box straddling 0; huge n overflows to inf, not NaN.
  Interval e = eval_interval(parse("x^2000"), {-2.0, 1.5}, {0, 0}, {0, 0});
  EXPECT_EQ(e.lo, 0.0);
  EXPECT_EQ(e.hi, kInf);
  Interval big = eval_interval(parse("x^1073741823"), {-1.5, 0.5}, {0, 0}, {0, 0});
  EXPECT_EQ(big.lo, -kInf);
  EXPECT_GE(big.hi, 0.0);
  // x^-3 for x != 0, on both sides of 0.
  Interval neg = eval_interval(parse("x^-3"), {-2.0, -1.0}, {0, 0}, {0, 0});
  EXPECT_LE(neg.lo, -1.0);
  EXPECT_GE(neg.hi, -0.125);
  EXPECT_LT(neg.hi, 0.0);
  EXPECT_DOUBLE_EQ(eval_point(parse("x^-3"), -2.0, 0, 0), -0.125);
  Gradient g = eval_gradient(parse("x^1000"), -1.0, 0, 0);
  EXPECT_DOUBLE_EQ(g.v, 1.0);
  EXPECT_DOUBLE_EQ(g.dx, -1000.0);
}

// ---------------------------------------------------------------------------
// Limits: nesting depth and length (docs/spec.md §7); no input exhausts the stack
// ---------------------------------------------------------------------------

std::string repeat(const std::string& s, int n) {
  std::string out;
  out.reserve(s.size() * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

const char* const kTooDeep =
    "the formula nests deeper than 1000 levels (parentheses, function calls and chained '^' together)";

TEST(ParserLimits, RunsOfUnaryMinusAreALoop) {
  Expr odd = parse(repeat("-", 100001) + "x");
  EXPECT_EQ(root(odd).op, Op::Neg);
  EXPECT_EQ(odd.nodes.size(), 2u);
  Expr even = parse(repeat("- ", 100000) + "x");
  EXPECT_EQ(root(even).op, Op::VarX);
  EXPECT_DOUBLE_EQ(eval_point(parse("y - --x"), 2.0, 5.0, 0.0), 3.0);
  EXPECT_DOUBLE_EQ(eval_point(parse("---x^2"), 3.0, 0.0, 0.0), -9.0);
}

TEST(ParserLimits, NestingUpToTheLimitParses) {
  const int n = kMaxFormulaDepth;
  EXPECT_EQ(root(parse(repeat("(", n) + "x" + repeat(")", n))).op, Op::VarX);
  EXPECT_EQ(root(parse(repeat("sin(", n) + "x" + repeat(")", n))).op, Op::Sin);
  // x^x^...^x with n carets: n levels.
  Expr tower = parse("x" + repeat("^x", n));
  EXPECT_EQ(root(tower).op, Op::Pow);
}

TEST(ParserLimits, DeeperNestingIsAnErrorAtItsColumn) {
  const int n = kMaxFormulaDepth;
  struct C {
    std::string f;
    int column;
  };
  const C cases[] = {
      {repeat("(", n + 1) + "x" + repeat(")", n + 1), n + 1},
      {repeat("(", 50000) + "x" + repeat(")", 50000), n + 1},
      {repeat("(", 50000), n + 1},
      {repeat("sqrt(", n + 1) + "x" + repeat(")", n + 1), 5 * (n + 1)},
      {"x" + repeat("^x", 20000), 2 * (n + 1)},
      {"x" + repeat("^-x", 20000), 3 * n + 2},
      {repeat("(-", 30000) + "x", 2 * n + 1},
  };
  for (const C& c : cases) {
    SCOPED_TRACE(c.f.substr(0, 40));
    auto err = parse_error(c.f);
    if (!err) continue;
    EXPECT_EQ(err->reason(), kTooDeep);
    EXPECT_EQ(err->column(), c.column);
  }
}

TEST(ParserLimits, LengthLimit) {
  // At the limit: parses (a long sum of ones folds to one constant).
  std::string ok = "x+(1" + repeat("+1", static_cast<int>((kMaxFormulaLength - 5) / 2)) + ")";
  ASSERT_LE(ok.size(), kMaxFormulaLength);
  Expr e = parse(ok);
  EXPECT_LE(e.nodes.size(), 3u);
  std::string long_one = ok + repeat(" ", static_cast<int>(kMaxFormulaLength - ok.size()) + 1);
  try {
    parse(long_one);
    ADD_FAILURE() << "accepted a formula past kMaxFormulaLength";
  } catch (const ParseError&) {
    ADD_FAILURE() << "a ParseError would echo the whole formula";
  } catch (const Error& err) {
    EXPECT_EQ(err.kind(), ErrorKind::Parse);
    EXPECT_NE(std::string(err.what()).find("more than the 1000000 allowed"), std::string::npos) << err.what();
    EXPECT_LT(std::string(err.what()).size(), 200u);
  }
}

// ---------------------------------------------------------------------------
// Messages are valid UTF-8, columns count code points
// ---------------------------------------------------------------------------

bool valid_utf8(const std::string& s) {
  for (size_t i = 0; i < s.size();) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += n;
  }
  return true;
}

TEST(ParserErrors, NonAsciiIsNamedWholeAndTheCaretCountsCodePoints) {
  struct C {
    std::string f, reason, shown;
    int column;
  };
  const C cases[] = {
      {"x + \xC3\xA9", "unexpected character '\xC3\xA9' (U+00E9)", "x + \xC3\xA9", 5},
      {"\xC3\xA9 + x", "unexpected character '\xC3\xA9' (U+00E9)", "\xC3\xA9 + x", 1},
      {"x \xE2\x88\x92" " y", "expected an operator or the end of the formula", "x \xE2\x88\x92" " y", 3},
      {"x * \xE2\x88\x9A" "2", "unexpected character '\xE2\x88\x9A' (U+221A)", "x * \xE2\x88\x9A" "2", 5},
      {"x + \xF0\x9F\x98\x80", "unexpected character '\xF0\x9F\x98\x80' (U+1F600)", "x + \xF0\x9F\x98\x80", 5},
      // After a non-ASCII character the column is in characters, not bytes.
      {"(\xC3\xA9) + foo", "unexpected character '\xC3\xA9' (U+00E9)", "(\xC3\xA9) + foo", 2},
      // Bytes that are not UTF-8: named by value, shown as U+FFFD.
      {"x + \xFF", "byte 0xFF is not UTF-8", "x + \xEF\xBF\xBD", 5},
      {"x + \xC3", "byte 0xC3 is not UTF-8", "x + \xEF\xBF\xBD", 5},
      {"x + \xC0\xAF", "byte 0xC0 is not UTF-8", "x + \xEF\xBF\xBD\xEF\xBF\xBD", 5},
      {"\xFF\xFE + q", "byte 0xFF is not UTF-8", "\xEF\xBF\xBD\xEF\xBF\xBD + q", 1},
  };
  for (const C& c : cases) {
    SCOPED_TRACE(c.f);
    auto err = parse_error(c.f);
    if (!err) continue;
    EXPECT_EQ(err->reason(), c.reason);
    EXPECT_EQ(err->column(), c.column);
    const std::string what = err->what();
    EXPECT_TRUE(valid_utf8(what)) << what;
    auto lines = split_lines(what);
    ASSERT_EQ(lines.size(), 3u) << what;
    EXPECT_EQ(lines[1], "  " + c.shown);
    EXPECT_EQ(lines[2], std::string(2 + c.column - 1, ' ') + "^");
  }
  // An error after a non-ASCII character: its column counts characters.
  auto err = parse_error("x + \xC3\xA9\t");
  ASSERT_TRUE(err);
  EXPECT_EQ(err->reason(), kLayout);
  EXPECT_EQ(err->column(), 6);
}

// Constants past float range are refused for the device (not by parse,
// which serves the double-precision CPU evaluators too).
TEST(DagConstants, FloatRangeCheckForTheDevice) {
  EXPECT_NO_THROW(check_float_constants(parse("x - 3e38 + y*1e-50")));
  for (auto [f, column] : {std::pair{"x - 1e39", 5}, {"x*(1e20*1e20)", 8}, {"x + 2^200", 6}}) {
    SCOPED_TRACE(f);
    Expr e = parse(f);
    try {
      check_float_constants(e);
      ADD_FAILURE() << "accepted";
    } catch (const ParseError& err) {
      EXPECT_NE(err.reason().find("outside float range"), std::string::npos) << err.what();
      EXPECT_EQ(err.column(), column);
    }
  }
}

TEST(DagOpsUsed, ListsReachableOps) {
  Expr e = parse("sqrt(x) + 2*3");
  EXPECT_TRUE(e.uses(Op::Sqrt));
  EXPECT_TRUE(e.uses(Op::Add));
  EXPECT_FALSE(e.uses(Op::Mul)) << "folded away";
  EXPECT_FALSE(e.uses(Op::VarY));
  auto ops = e.ops_used();
  EXPECT_EQ(ops.size(), 4u);  // VarX, Sqrt, Const, Add
  EXPECT_EQ(e.formula, "sqrt(x) + 2*3");
}

// ---------------------------------------------------------------------------
// CPU interval arithmetic: enclosure property and tightness
// ---------------------------------------------------------------------------

// Deterministic uniform [0, 1) from a 32-bit generator (std::uniform_real_distribution
// is not specified bit for bit).
double u01(std::mt19937& g) { return (static_cast<double>(g()) + 0.5) * (1.0 / 4294967296.0); }

const double kAdversarial[] = {0.0,
                               -0.0,
                               1e-300,
                               -1e-300,
                               std::numeric_limits<double>::denorm_min(),
                               -std::numeric_limits<double>::denorm_min(),
                               std::numeric_limits<double>::min(),
                               -std::numeric_limits<double>::min(),
                               1.0,
                               -1.0,
                               0.5 * kPiD,
                               -0.5 * kPiD,
                               kPiD,
                               -kPiD,
                               2.0 * kPiD,
                               1e-6,
                               -1e-6,
                               2.0};

Interval random_axis(std::mt19937& g) {
  double c;
  double sel = u01(g);
  if (sel < 0.5) c = -2.0 + 4.0 * u01(g);
  else if (sel < 0.8) c = -20.0 + 40.0 * u01(g);
  else c = -1000.0 + 2000.0 * u01(g);
  double w = std::pow(10.0, -6.0 + 9.0 * u01(g));  // 1e-6 .. 1e3
  double lo = c - 0.5 * w, hi = c + 0.5 * w;
  constexpr int kAdv = sizeof(kAdversarial) / sizeof(kAdversarial[0]);
  if (u01(g) < 0.2) lo = kAdversarial[g() % kAdv];
  if (u01(g) < 0.2) hi = kAdversarial[g() % kAdv];
  // Sometimes a degenerate (point) box.
  if (u01(g) < 0.03) hi = lo;
  if (lo > hi) std::swap(lo, hi);
  return {lo, hi};
}

double random_in(std::mt19937& g, Interval a) {
  double s = u01(g);
  if (s < 0.1) return a.lo;
  if (s < 0.2) return a.hi;
  double v = a.lo + u01(g) * (a.hi - a.lo);
  return std::fmin(std::fmax(v, a.lo), a.hi);
}

std::string iv_str(Interval a) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g]", a.lo, a.hi);
  return buf;
}

// For ~20 formulas covering every op: eval_point at points of a box (when
// finite) lies in eval_interval of the box.
TEST(CpuIntervalSoundness, PointValuesLieInTheEnclosure) {
  const std::vector<std::pair<std::string, std::map<std::string, double>>> formulas = {
      {"x + y - z", {}},
      {"x*y*z - 3", {}},
      {"-x*y + z/7", {}},
      {"x / y", {}},
      {"(x + 1) / (y*y - z)", {}},
      {"x^2 + y^3 - z^4", {}},
      {"x^-1 + y^-2 - z^-3", {}},
      {"x^5*y - z^7 + x^64", {}},
      {"pow(x, y)", {}},
      {"x^0.5 + y^1.5 - pow(z, -0.25)", {}},
      {"sqrt(x) + sqrt(y*z)", {}},
      {"exp(x) - exp(-y*z)", {}},
      {"log(x) + log(y*y) - log(1 + z)", {}},
      {"sin(x) + cos(y) - sin(z*pi)", {}},
      {"sin(x*y)*cos(z) + cos(x + y)", {}},
      {"tan(x) + tan(y*z)", {}},
      {"atan(x) - atan(y*z) + atan(1/z)", {}},
      {"abs(x) - abs(y - z) + abs(x*z)", {}},
      {"min(x, y) + max(y, z) - min(x*x, z)", {}},
      {"max(-x, y^2) - min(y, -z)", {}},
      {"(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2)", {{"R", 1.0}, {"r", 0.4}}},
      {"x*pi + e - exp(-(x^2 + y^2)/(1 + z^2))", {}},
      {"sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)", {}},
      {"sqrt(x^2 + y^2) - log(abs(z) + 1e-300)", {}},
  };
  // Every op of the table is exercised.
  std::vector<bool> covered(kOpCount, false);
  for (const auto& [f, params] : formulas)
    for (Op op : parse(f, params).ops_used()) covered[static_cast<int>(op)] = true;
  for (int i = 0; i < kOpCount; ++i) EXPECT_TRUE(covered[i]) << "op " << kOpInfo[i].name << " not covered";

  std::mt19937 g(20240611u);
  long checked = 0;
  for (const auto& [f, params] : formulas) {
    SCOPED_TRACE("formula \"" + f + "\"");
    Expr e = parse(f, params);
    int failures = 0, finite_points = 0;
    for (int box = 0; box < 2000; ++box) {
      Interval bx = random_axis(g), by = random_axis(g), bz = random_axis(g);
      Interval r = eval_interval(e, bx, by, bz);
      for (int k = 0; k < 8; ++k) {
        double px = random_in(g, bx), py = random_in(g, by), pz = random_in(g, bz);
        double v = eval_point(e, px, py, pz);
        if (!std::isfinite(v)) continue;
        ++finite_points;
        ++checked;
        if (!r.contains(v)) {
          if (++failures <= 5)
            ADD_FAILURE() << "F(" << px << ", " << py << ", " << pz << ") = " << v << " not in "
                          << iv_str(r) << "\n  box x " << iv_str(bx) << " y " << iv_str(by) << " z "
                          << iv_str(bz);
        }
      }
    }
    EXPECT_EQ(failures, 0);
    EXPECT_GT(finite_points, 2000) << "too few points in the domain to mean anything";
  }
  RecordProperty("points_checked", static_cast<int>(checked));
}

// Each op alone, also on boxes straddling its domain edges and singularities.
TEST(CpuIntervalSoundness, SingleOpsOnAdversarialBoxes) {
  std::mt19937 g(7u);
  for (int i = 0; i < kOpCount; ++i) {
    Op op = static_cast<Op>(i);
    if (info(op).arity == 0) continue;
    SCOPED_TRACE(std::string("op ") + std::string(info(op).name));
    int failures = 0;
    for (int trial = 0; trial < 4000; ++trial) {
      Interval a = random_axis(g), b = random_axis(g);
      int n = 0;
      if (op == Op::PowI) n = static_cast<int>(g() % 17) - 8;
      Interval r = iv::apply(op, a, b, n);
      // The op at points of the boxes, by eval_point's rules.
      for (int k = 0; k < 8; ++k) {
        double pa = random_in(g, a), pb = random_in(g, b);
        double v = 0.0;
        switch (op) {
          case Op::Neg: v = -pa; break;
          case Op::Add: v = pa + pb; break;
          case Op::Sub: v = pa - pb; break;
          case Op::Mul: v = pa * pb; break;
          case Op::Div: v = pb == 0.0 ? NAN : pa / pb; break;
          case Op::PowI: v = std::pow(pa, n); break;
          case Op::Pow: v = pa > 0.0 ? std::pow(pa, pb) : NAN; break;
          case Op::Sqrt: v = pa >= 0.0 ? std::sqrt(pa) : NAN; break;
          case Op::Exp: v = std::exp(pa); break;
          case Op::Log: v = pa > 0.0 ? std::log(pa) : NAN; break;
          case Op::Sin: v = std::sin(pa); break;
          case Op::Cos: v = std::cos(pa); break;
          case Op::Tan: v = std::tan(pa); break;
          case Op::Atan: v = std::atan(pa); break;
          case Op::Abs: v = std::fabs(pa); break;
          case Op::Min: v = std::fmin(pa, pb); break;
          case Op::Max: v = std::fmax(pa, pb); break;
          case Op::Const:
          case Op::Param:
          case Op::VarX:
          case Op::VarY:
          case Op::VarZ: break;
        }
        if (!std::isfinite(v) || r.contains(v)) continue;
        if (++failures <= 3)
          ADD_FAILURE() << info(op).name << " n=" << n << " of a=" << iv_str(a) << " b=" << iv_str(b) << " at ("
                        << pa << ", " << pb << ") = " << v << " not in " << iv_str(r);
      }
    }
    EXPECT_EQ(failures, 0);
  }
}

// Outward rounding for real: the interval of + - * / sqrt over point boxes
// holds the exact result, known from error-free transformations (TwoSum, and
// fma for the residuals of *, / and sqrt). Where the exact result is not a
// double, lo < hi.
//
// sign(exact - v) for a bound v, where exact = s + e with s = RN(exact) and
// e the exact rounding error: v below s lies below exact, v above s above it.
int sign_of_exact_minus(double v, double s, double e) {
  if (v < s) return 1;
  if (v > s) return -1;
  return (e > 0) - (e < 0);
}

TEST(CpuIntervalRounding, ExactResultsOfBasicOpsAreEnclosed) {
  std::mt19937 g(99u);
  auto random_double = [&g]() {
    uint64_t bits = (static_cast<uint64_t>(g()) << 32 | g()) >> 12;  // 52 random bits
    double m = 1.0 + std::ldexp(static_cast<double>(bits), -52);      // [1, 2)
    int ex = static_cast<int>(g() % 41) - 20;
    return ((g() & 1u) ? -1.0 : 1.0) * std::ldexp(m, ex);
  };
  for (Op op : {Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sqrt}) {
    SCOPED_TRACE(std::string("op ") + std::string(info(op).name));
    int failures = 0, inexact = 0, points = 0;
    for (int trial = 0; trial < 100000; ++trial) {
      double a = random_double(), b = random_double();
      if (op == Op::Sqrt) a = std::fabs(a);
      double s = 0.0, e = 0.0;  // exact = s + e, in the sense of sign(exact - v) above
      switch (op) {
        case Op::Add:
        case Op::Sub: {
          double bb = op == Op::Add ? b : -b;
          s = a + bb;  // TwoSum
          double ap = s - bb, bp = s - ap;
          e = (a - ap) + (bb - bp);
          break;
        }
        case Op::Mul:
          s = a * b;
          e = std::fma(a, b, -s);
          break;
        case Op::Div:
          s = a / b;
          e = std::fma(-s, b, a) * (b > 0 ? 1.0 : -1.0);  // sign(a/b - s) = sign(a - s*b) * sign(b)
          break;
        case Op::Sqrt:
          s = std::sqrt(a);
          e = std::fma(-s, s, a);  // sign(sqrt(a) - s) = sign(a - s*s)
          break;
        default: break;
      }
      Interval r = iv::apply(op, Interval::point(a), Interval::point(b), 0);
      ++points;
      inexact += e != 0.0;
      bool ok = sign_of_exact_minus(r.lo, s, e) >= 0 && sign_of_exact_minus(r.hi, s, e) <= 0;
      if (e != 0.0) ok = ok && r.lo < r.hi;
      if (!ok && ++failures <= 3)
        ADD_FAILURE() << std::string(info(op).name) << "(" << a << ", " << b << "): nearest " << s
                      << (e > 0 ? " < exact" : e < 0 ? " > exact" : " = exact") << ", got " << iv_str(r);
    }
    EXPECT_EQ(failures, 0) << "of " << points << " (" << inexact << " inexact)";
    // The trials must exercise inexact results (about 27% of random sums are inexact).
    EXPECT_GT(inexact, points / 5);
  }
}

TEST(CpuIntervalTightness, EvenPowerAbsSin) {
  Interval sq = eval_interval(parse("x^2"), {-1, 2}, {0, 0}, {0, 0});
  EXPECT_EQ(sq.lo, 0.0);
  EXPECT_EQ(sq.hi, 4.0);

  Interval ab = eval_interval(parse("abs(x)"), {-3, 2}, {0, 0}, {0, 0});
  EXPECT_EQ(ab.lo, 0.0);
  EXPECT_EQ(ab.hi, 3.0);

  Interval s = eval_interval(parse("sin(x)"), {0, kPiD}, {0, 0}, {0, 0});
  EXPECT_GE(s.hi, 1.0);
  EXPECT_LE(s.hi, 1.0);  // sin never exceeds 1
  EXPECT_LE(s.lo, 0.0);
  EXPECT_GE(s.lo, -1e-15);
}

TEST(CpuIntervalTightness, MoreRules) {
  auto ev = [](const char* f, Interval x) { return eval_interval(parse(f), x, {0, 0}, {0, 0}); };
  Interval c = ev("x^3", {-1, 2});
  EXPECT_EQ(c.lo, -1.0);
  EXPECT_EQ(c.hi, 8.0);
  Interval q = ev("x^4", {-2, -1});
  EXPECT_EQ(q.lo, 1.0);
  EXPECT_EQ(q.hi, 16.0);
  Interval m = eval_interval(parse("min(x, y)"), {-1, 3}, {0, 2}, {0, 0});
  EXPECT_EQ(m.lo, -1.0);
  EXPECT_EQ(m.hi, 2.0);
  Interval M = eval_interval(parse("max(x, y)"), {-1, 3}, {0, 2}, {0, 0});
  EXPECT_EQ(M.lo, 0.0);
  EXPECT_EQ(M.hi, 3.0);
  Interval co = ev("cos(x)", {-0.5, 0.5});
  EXPECT_EQ(co.hi, 1.0);
  EXPECT_LE(co.lo, std::cos(0.5));
  EXPECT_GE(co.lo, std::cos(0.5) - 1e-15);
  Interval sr = ev("sqrt(x)", {-4, 4});  // evaluated on the part inside the domain
  EXPECT_EQ(sr.lo, 0.0);
  EXPECT_EQ(sr.hi, 2.0);
  Interval lg = ev("log(x)", {-1, 1});
  EXPECT_EQ(lg.lo, -kInf);
  EXPECT_GE(lg.hi, 0.0);
  EXPECT_LE(lg.hi, 1e-300);
  EXPECT_TRUE(ev("sqrt(x)", {-4, -1}).is_empty());
  EXPECT_TRUE(ev("log(x)", {-4, 0}).is_empty());
  EXPECT_TRUE(ev("x^0.5", {-4, 0}).is_empty());
  Interval d = ev("1/x", {-1, 2});
  EXPECT_EQ(d.lo, -kInf);
  EXPECT_EQ(d.hi, kInf);
  Interval d0 = ev("1/x", {0, 2});
  EXPECT_EQ(d0.lo, 0.5);
  EXPECT_EQ(d0.hi, kInf);
  Interval sum = eval_interval(parse("x + y"), {0.1, 0.1}, {0.2, 0.2}, {0, 0});
  EXPECT_LT(sum.lo, sum.hi);  // rounded outward: 0.1 + 0.2 is inexact
  EXPECT_EQ(std::nextafter(sum.lo, kInf), sum.hi);
}

// An empty subexpression makes F undefined on the whole box (interval.h), and
// eval_point is documented to give NaN where F is undefined, so eval_point must
// not hide a NaN argument behind min/max or a zeroth power.
TEST(CpuIntervalDomain, PointIsNanWhereTheIntervalIsEmpty) {
  struct C {
    const char* f;
    double x;
  };
  for (C c : {C{"sqrt(x) + 1", -1.0}, C{"log(x)*0", -1.0}, C{"min(sqrt(x), 1)", -1.0},
              C{"max(log(x), 0)", -2.0}, C{"sqrt(x)^0", -1.0}}) {
    SCOPED_TRACE(c.f);
    Expr e = parse(c.f);
    Interval r = eval_interval(e, {c.x, c.x}, {0, 0}, {0, 0});
    EXPECT_TRUE(r.is_empty()) << iv_str(r);
    EXPECT_TRUE(std::isnan(eval_point(e, c.x, 0, 0))) << "eval_point = " << eval_point(e, c.x, 0, 0);
  }
}

}  // namespace
