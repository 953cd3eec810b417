// The expression DAG: formula → parser → Expr. Nodes are hash-consed (a common
// subexpression is one node), constants are folded, and every node comes after
// its arguments, so the node order is an evaluation order. A [params] name is
// a leaf (Op::Param) whose value lives in the Expr, not in the DAG: constant
// folding stops at it, so a new value needs no new DAG and no new code.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "interval/interval.h"
#include "ops/ops.h"

namespace beamcast {

struct Node {
  Op op = Op::Const;
  int a = -1, b = -1;         // argument node indices
  int n = 0;                  // PowI: the integer exponent; Param: its index in Expr::param_names
  double lo = 0.0, hi = 0.0;  // Const: a double interval enclosing the exact value
  int column = 0;             // where it came from in the formula, for messages
};

struct Expr {
  std::vector<Node> nodes;  // topological: arguments before users; all reached from root (the readers prune)
  int root = -1;
  std::string formula;
  // The [params] the formula was parsed with, sorted by name (a Param
  // node's n indexes them), and their values, which every evaluator reads.
  std::vector<std::string> param_names;
  std::vector<double> param_values;
  // Per parameter: whether an exponent reaches it. x^n is an integer power
  // or a real one depending on n's value, so such a parameter is folded
  // into the DAG at parse time; a new value needs a new parse.
  std::vector<char> param_structural;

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
// with each named parameter a leaf (Op::Param; in an exponent, its value
// folded: Expr::param_structural). A parameter value that takes an op
// outside its domain ("x + sqrt(R)", R < 0) is a ParseError at the op, as a
// constant argument is. Throws ParseError with the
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
// folding), or a parameter slot's value, is outside float range: the device evaluates in float, where it
// would be infinite. (The CPU evaluators, in double, do not need this.)
void check_float_constants(const Expr& e);

// The parameter slots of a formula: its maximal sub-expressions that depend
// on a parameter and on no variable ("uniform": one value a frame, such as
// 4*R^2 or (3*mu2 - 1)/(3 - mu2)). The host folds each slot's value in
// double intervals, as the parser folds constants (slot_values), and the
// evaluators read it as they read a constant; the nodes inside a slot are
// never evaluated on the device.
struct ParamSlots {
  std::vector<int> slot_of_node;  // per node: its slot, or -1
  std::vector<char> inside;       // per node: uniform but not a slot (only slots and inner nodes use it)
  std::vector<int> nodes;         // per slot: its node (node order)
};
ParamSlots param_slots(const Expr& e);

// Every slot's value at e.param_values: its double enclosure, folded as
// the builder folds constants. Throws ParseError at the op whose arguments
// leave its domain.
std::vector<Interval> slot_values(const Expr& e, const ParamSlots& s);

// New values for e's parameters: `params` must name exactly e.param_names
// (else Error(Usage)), a structural parameter (one in an exponent) must
// keep its value (else Error(Usage): that needs a new parse), and every
// slot must stay inside its ops' domains and float range (else the
// ParseError of slot_values / check_float_constants); e is unchanged on
// any error.
void set_param_values(Expr& e, const std::map<std::string, double>& params);

// A readable rendering of the DAG, for debugging (`beamcast eval --dump`).
std::string to_string(const Expr& e);

}  // namespace beamcast
