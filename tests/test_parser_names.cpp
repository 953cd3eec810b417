// Named sub-expressions (docs/spec.md §2 "Named sub-expressions"): a formula
// written with definitions is the DAG of the formula written out in full
// (node count, values and enclosures at seeded random points), each
// definition one node however often it is used; every mistake names its
// statement and column; a long chain of definitions parses without
// recursion; names defined before the formula (a scene's model) are leaves.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "util/error.h"

namespace {

using namespace beamcast;

// Same node count, and the same value and enclosure at random points and boxes.
void expect_same_function(const std::string& named, const std::string& inlined,
                          const std::map<std::string, double>& params = {}) {
  SCOPED_TRACE(named + "  vs  " + inlined);
  const Expr a = parse(named, params), b = parse(inlined, params);
  EXPECT_EQ(a.nodes.size(), b.nodes.size()) << to_string(a) << "\n" << to_string(b);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0), w(0.0, 0.5);
  for (int i = 0; i < 300; ++i) {
    const double x = u(rng), y = u(rng), z = u(rng);
    const double va = eval_point(a, x, y, z), vb = eval_point(b, x, y, z);
    if (std::isnan(vb)) EXPECT_TRUE(std::isnan(va));
    else EXPECT_EQ(va, vb) << "at " << x << ", " << y << ", " << z;
    const Interval bx{x, x + w(rng)}, by{y, y + w(rng)}, bz{z, z + w(rng)};
    const Interval ia = eval_interval(a, bx, by, bz), ib = eval_interval(b, bx, by, bz);
    EXPECT_EQ(ia.is_empty(), ib.is_empty());
    if (!ib.is_empty()) {
      EXPECT_EQ(ia.lo, ib.lo);
      EXPECT_EQ(ia.hi, ib.hi);
    }
  }
}

TEST(ParserNames, TheDesignExampleIsItsInlinedFormula) {
  expect_same_function("r = sqrt(x^2 + y^2); box = max(abs(z) - 0.2, r - 1); min(box, x^2 + y^2 + z^2 - 0.25)",
                       "min(max(abs(z) - 0.2, sqrt(x^2 + y^2) - 1), x^2 + y^2 + z^2 - 0.25)");
}

TEST(ParserNames, ADefinitionUsedOftenIsOneNode) {
  expect_same_function("r2 = x^2 + y^2 + z^2; r2*r2 - 3*r2 + sin(r2)",
                       "(x^2 + y^2 + z^2)*(x^2 + y^2 + z^2) - 3*(x^2 + y^2 + z^2) + sin(x^2 + y^2 + z^2)");
  // Definitions of definitions, spaces around '=' and ';' optional.
  expect_same_function("a=x+y;b = a*a ;  c= b - a ; c/(1 + b)", "((x+y)*(x+y) - (x+y))/(1 + (x+y)*(x+y))");
  // Parameters, pi and e in definitions.
  expect_same_function("s = R*sin(pi*x); s + e*y", "R*sin(pi*x) + e*y", {{"R", 1.5}});
  // A definition that nothing uses leaves no node.
  expect_same_function("unused = exp(z); x - y", "x - y");
}

TEST(ParserNames, NamesMayLookLikeOps) {
  // Only x y z pi e, functions and parameters are reserved.
  expect_same_function("neg = -x; sqrt2 = sqrt(2); _t = neg*sqrt2; _t + y", "-x*sqrt(2) + y");
}

TEST(ParserNames, AChainOfAHundredThousandDefinitionsParses) {
  // Three-letter names, each the negation of the previous: 10^5 statements,
  // 900 kB, within kMaxFormulaLength, and as deep as the chain.
  // (Upper case first: no function or constant name starts so.)
  const char* const kFirst = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
  const std::string kRest = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_";
  std::vector<std::string> names;
  for (const char* f = kFirst; *f && names.size() < 100000; ++f)
    for (char c2 : kRest)
      for (char c3 : kRest) {
        if (names.size() >= 100000) break;
        names.push_back(std::string{*f, c2, c3});
      }
  ASSERT_EQ(names.size(), 100000u);
  std::string f = names[0] + "=x;";
  for (size_t i = 1; i < names.size(); ++i) f += names[i] + "=-" + names[i - 1] + ";";
  f += names.back();
  ASSERT_LE(f.size(), kMaxFormulaLength);
  const Expr e = parse(f);
  EXPECT_EQ(e.nodes.size(), 100000u);  // x and 99999 negations
  EXPECT_EQ(eval_point(e, 1.25, 0, 0), -1.25);
}

TEST(ParserNames, LimitsStillHold) {
  // Nesting within a statement.
  const std::string deep = "a = " + std::string(1001, '(') + "x" + std::string(1001, ')') + "; a";
  try {
    parse(deep);
    ADD_FAILURE() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.reason().rfind("in statement 1 (the definition of 'a'): the formula nests deeper than 1000", 0), 0u)
        << e.reason();
  }
  // Length, definitions or not.
  std::string big = "a = x;";
  while (big.size() <= kMaxFormulaLength) big += " a = a;";
  try {
    parse(big + " a");
    ADD_FAILURE() << "accepted";
  } catch (const ParseError& e) {
    ADD_FAILURE() << "a ParseError echoing the formula";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Parse);
  }
}

struct Bad {
  std::string formula;
  std::string reason;
  int column;
};

TEST(ParserNames, EveryMistakeNamesTheStatementAndColumn) {
  const std::string d1 = "in statement 1 (the definition of 'a'): ";
  const std::vector<Bad> cases = {
      {"r = x; r = y; r", "in statement 2 (the definition of 'r'): 'r' is already defined (statement 1)", 8},
      {"x = 1; x", "in statement 1 (the definition of 'x'): 'x' is a variable and cannot be defined", 1},
      {"z = 1; x", "in statement 1 (the definition of 'z'): 'z' is a variable and cannot be defined", 1},
      {"pi = 3; pi*x", "in statement 1 (the definition of 'pi'): 'pi' is a constant and cannot be defined", 1},
      {"e = 3; e*x", "in statement 1 (the definition of 'e'): 'e' is a constant and cannot be defined", 1},
      {"sin = x; sin", "in statement 1 (the definition of 'sin'): 'sin' is a function and cannot be defined", 1},
      {"  R = x; R", "in statement 1 (the definition of 'R'): 'R' is a parameter and cannot be defined", 3},
      {"a = b + 1; b = x; a", d1 + "'b' is used before its definition (statement 2)", 5},
      {"a = a + x; a", d1 + "'a' is used in its own definition", 5},
      {"a = foo; a", d1 + "unknown name 'foo'", 5},
      {"a = ; x", d1 + "unexpected character ';'", 5},
      {"a == x; a", d1 + "unexpected character '='", 4},
      {"a = x", d1 + "expected ';' after the definition of 'a' (the formula ends with the expression of F)", 6},
      {"a = x y; a", d1 + "expected an operator or ';' after the definition of 'a'", 7},
      {"a = (x; a", d1 + "expected ')'", 7},
      {"a = x); a", d1 + "unexpected ')'", 6},
      {"a = x;", d1 + "expected the expression of F after the definitions", 7},
      {"a = x;   ", d1 + "expected the expression of F after the definitions", 10},
      {"a = x; b = sqrt(; a", "in statement 2 (the definition of 'b'): unexpected character ';'", 17},
      {"a = x; b = y; c", "in statement 3 (the expression of F): unknown name 'c'", 15},
      {"a = x; a;", "in statement 2 (the expression of F): ';' ends a definition (NAME = EXPRESSION;), but this is "
                    "the expression of F, which ends the formula",
       9},
      {"a = 1; b = a - 1; x + 1/b",
       "in statement 3 (the expression of F): 'div' is undefined for these constant arguments", 24},
      {"a = 1e400; x", d1 + "number '1e400' is out of range", 5},
      // One statement: the messages of formulas without definitions.
      {"x; y", "';' ends a definition (NAME = EXPRESSION;), but this is the expression of F, which ends the formula",
       2},
      {"a = 1; 2*a", "the formula does not depend on x, y or z", 1},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.formula);
    try {
      parse(c.formula, {{"R", 1.0}});
      ADD_FAILURE() << "accepted";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.reason(), c.reason);
      EXPECT_EQ(e.column(), c.column);
      EXPECT_EQ(e.exit_code(), 3);
      // The caret line sits under the column, as for every formula error.
      std::istringstream lines(e.what());
      std::string head, text, caret;
      std::getline(lines, head);
      std::getline(lines, text);
      std::getline(lines, caret);
      EXPECT_EQ(head, c.reason + " at column " + std::to_string(c.column));
      EXPECT_EQ(text, "  " + c.formula);
      EXPECT_EQ(caret, std::string(2 + c.column - 1, ' ') + "^");
    }
  }
}

TEST(ParserNames, PredefinedNamesStandForTheirExpression) {
  const Expr sphere = parse("x^2 + y^2 + z^2 - 1");
  const std::vector<Predefined> model{{"model", &sphere, "the scene's model"}};
  const Expr e = parse("max(model, abs(z) - 0.2)", {}, model);
  expect_same_function("m = x^2 + y^2 + z^2 - 1; max(m, abs(z) - 0.2)", "max(x^2 + y^2 + z^2 - 1, abs(z) - 0.2)");
  EXPECT_EQ(e.nodes.size(), parse("max(x^2 + y^2 + z^2 - 1, abs(z) - 0.2)").nodes.size());
  EXPECT_EQ(eval_point(e, 0.5, 0.25, 1.0), std::fmax(0.25 + 0.0625 + 1.0 - 1.0, 0.8));
  try {
    parse("model = x; model", {}, model);
    ADD_FAILURE() << "accepted";
  } catch (const ParseError& err) {
    EXPECT_EQ(err.reason(),
              "in statement 1 (the definition of 'model'): 'model' is already defined (the scene's model)");
  }
  // Unused, it leaves nothing: the formula alone must depend on x, y or z.
  EXPECT_EQ(parse("x - 1", {}, model).nodes.size(), parse("x - 1").nodes.size());
}

}  // namespace
