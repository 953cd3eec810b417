// The expression DAG: formula → parser → Expr. Nodes are hash-consed (a common
// subexpression is one node), constants are folded, and every node comes after
// its arguments, so the node order is an evaluation order.
#pragma once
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
  std::vector<Node> nodes;  // topological: arguments before users
  int root = -1;
  std::string formula;

  // Ops used by the reachable nodes (codegen includes only these).
  std::vector<Op> ops_used() const;
  bool uses(Op op) const;
};

// Parses `formula` (docs/spec.md §2 "Formula syntax") with named parameters
// substituted as constants. Throws ParseError with the column.
Expr parse(const std::string& formula, const std::map<std::string, double>& params = {});

// A readable rendering of the DAG, for debugging (`beamcast eval --dump`).
std::string to_string(const Expr& e);

}  // namespace beamcast
