// The expression DAG: formula → parser → Expr. Nodes are hash-consed (a common
// subexpression is one node), constants are folded, and every node comes after
// its arguments, so the node order is an evaluation order.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "ops/ops.h"

namespace beamcast {

struct Node {
  Op op = Op::Const;
  int a = -1, b = -1;         // argument node indices
  int n = 0;                  // PowI: the integer exponent
  double lo = 0.0, hi = 0.0;  // Const: a double interval enclosing the exact value
  int column = 0;             // where it came from in the formula, for messages
};

struct Expr {
  std::vector<Node> nodes;  // topological: arguments before users; all reached from root (the readers prune)
  int root = -1;
  std::string formula;

  // Ops used by the reachable nodes (codegen includes only these).
  std::vector<Op> ops_used() const;
  bool uses(Op op) const;
};

// Limits on a formula (docs/spec.md §7): its length in bytes, and the
// depth of its nesting (parentheses, function calls and the right operand
// of '^' together, within one statement: a name is a leaf), which bounds
// the parser's recursion. Both are far above
// any formula written by hand, and leave room for generated models.
inline constexpr size_t kMaxFormulaLength = 1000000;
inline constexpr int kMaxFormulaDepth = 1000;

// Parses `formula` (docs/spec.md §2 "Formula syntax" and "Named
// sub-expressions": definitions `NAME = EXPRESSION;`, then F's expression)
// with named parameters substituted as constants. Throws ParseError with the
// column (in code points), the reason naming the statement when there are
// definitions, or Error(ErrorKind::Parse) for a formula over
// kMaxFormulaLength.
Expr parse(const std::string& formula, const std::map<std::string, double>& params = {});

// A name defined before the formula, standing for the root of `expr` (a
// scene's model, `model`); `what` says what it is in messages.
struct Predefined {
  std::string name;
  const Expr* expr;
  std::string what;
};
Expr parse(const std::string& formula, const std::map<std::string, double>& params,
           const std::vector<Predefined>& predefined);

// The formula as messages show it: valid UTF-8, each byte that is not
// part of a UTF-8 sequence replaced by U+FFFD (so columns still count code
// points). For callers that rethrow a ParseError with more context.
std::string shown_formula(const std::string& formula);

// Throws ParseError at the constant's column if a constant of `e` (after
// folding) is outside float range: the device evaluates in float, where it
// would be infinite. (The CPU evaluators, in double, do not need this.)
void check_float_constants(const Expr& e);

// A readable rendering of the DAG, for debugging (`beamcast eval --dump`).
std::string to_string(const Expr& e);

}  // namespace beamcast
