// fidget's `.vm` tapes (docs/spec.md §2 "Models as tapes"): one instruction
// a line, `ID OP ARG...`, each ARG an earlier ID or, for `const`, a decimal
// number; `#` starts a comment line; the last instruction is the root. A
// tape is read into the same Expr DAG the formula parser builds (the same
// builder, hash-consing and folding), and into formula text that parses
// back to that DAG node for node: one definition per instruction, so a scene
// can hand a model to everything that reads formulas.
#pragma once
#include <cstddef>
#include <string>

#include "expr/expr.h"

namespace beamcast {

struct Tape {
  Expr expr;                // Node::column holds the line of the tape it came from
  std::string definitions;  // "_0=x;_1=2.5;_2=_0*_1;...": one definition per instruction
  std::string root;         // the root instruction's name in `definitions`
  int instructions = 0;
  // The tape as one formula: parse(formula()) is `expr`, node for node.
  std::string formula() const { return definitions + root; }
};

// The most bytes a tape file may hold (docs/spec.md §7): far above any model
// a formula could carry (kMaxFormulaLength), and a bound on what reading a
// file that never ends (a device, a pipe) may cost.
inline constexpr size_t kMaxTapeBytes = size_t{64} << 20;

// Reads a tape; `source` names it in messages; the formula text names
// instruction k `prefix` + k in base 36 (the caller picks a prefix no other
// name of its formula starts with). Throws Error(ErrorKind::Scene)
// "SOURCE:LINE: problem" for an unknown op (or a fidget op beamcast lacks),
// a missing, undefined, later or duplicate ID, a wrong number of arguments,
// a malformed or out-of-range constant, a constant argument outside an
// op's domain, a tape that does not depend on x, y or z, and an empty tape.
// Linear in the tape's length; no recursion.
Tape read_tape(const std::string& text, const std::string& source, const std::string& prefix = "_");

// The text of the tape file at `path`: Error(ErrorKind::Io) if it cannot be
// read, Error(ErrorKind::Scene) past kMaxTapeBytes.
std::string read_tape_file(const std::string& path);

// Throws Error(ErrorKind::Scene) "SOURCE:LINE: ..." for a constant of a tape's
// DAG (after folding) beyond float's range, which the device computes in:
// check_float_constants for tapes.
void check_tape_float_constants(const Expr& e, const std::string& source);

}  // namespace beamcast
