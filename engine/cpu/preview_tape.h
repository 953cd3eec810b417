// The preview's evaluator (cpu/preview.h): a formula's DAG flattened once
// into a straight tape of ops over slot indices, evaluated on interval
// boxes with interval/interval.h's outward-rounded ops, and pruned per
// region as fidget does: where a box's enclosures prove one argument of a
// min or max always wins, the region's tape keeps only that side.
//
// The unpruned tape is the DAG's nodes in their order with each [params]
// value folded to a constant, so its enclosure equals eval_interval's
// (cpu/evaluate.h) on every box. A pruned tape is sound on any box inside
// the one it was pruned on: there the dropped side never decides the
// min/max, so the pruned tape's value is F's wherever F is defined (where
// only the dropped side is undefined it says a value where F has none:
// more surface, never less).
#pragma once
#include <cstdint>
#include <vector>

#include "expr/expr.h"
#include "interval/interval.h"

namespace beamcast {

struct PreviewTape {
  struct Ins {
    Op op = Op::Const;
    int a = -1, b = -1;         // argument slots (earlier instructions)
    int n = 0;                  // PowI: the exponent
    double lo = 0.0, hi = 0.0;  // Const (and folded Param): the value
  };
  std::vector<Ins> ins;  // the last one is F
  bool needs_fenv = false;  // an op whose interval rule switches the rounding mode through fenv (sin, cos, ...)
  bool empty() const { return ins.empty(); }
  size_t size() const { return ins.size(); }
};

// The tape of e's reachable nodes at its current parameter values.
PreviewTape make_preview_tape(const Expr& e);

// Per min/max instruction after an evaluation: which side won on the box.
enum class Choice : uint8_t { Both, Left, Right };

// F's enclosure over the box; empty where a sub-expression is (F undefined
// on the whole box). With `choices`, records per instruction which side of
// each min/max wins strictly on the box (Both elsewhere, and for every
// instruction after an empty one).
Interval eval_tape(const PreviewTape& t, Interval x, Interval y, Interval z, std::vector<Interval>& scratch,
                   std::vector<Choice>* choices = nullptr);

// The tape with each decided min/max replaced by its winning side and
// every instruction F no longer reaches dropped; `choices` from eval_tape
// on a box B. Sound on every box inside B.
PreviewTape prune_tape(const PreviewTape& t, const std::vector<Choice>& choices);

// Test-only (tests/test_preview.cpp): a deliberately broken rule, to show
// the property tests catch it. 0: none; 1: a min/max is decided by the
// lower ends alone; 2: an addition keeps only the lower half of its range.
extern int g_preview_tape_mutation;

}  // namespace beamcast
