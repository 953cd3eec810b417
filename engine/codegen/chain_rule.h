// What the interval emitters share (interval_emit.cpp's per-op emitter and
// deferred_emit.cpp's deferred-rounding one): the stream and the names they
// declare, and the chain rule over the DAG that drives either.
#pragma once
#include <sstream>
#include <string>
#include <vector>

#include "expr/expr.h"
#include "interval/interval.h"

namespace beamcast::codegen {

// What both emitters share: the stream they write to, the numbering of
// the names they declare (t0, t1, ...), and library calls returning IG.
// The GLSL of parameter slot k's entry of the parameter buffer (a vec4:
// lo, hi, mid, radius; shaders/common/types.h kParamSlotBase), as the
// shader's copy in a global variable (assemble_shader).
std::string slot_ref(int k);

// The pruned evaluator's capture (generate_pruned_interval_evaluator): each
// node's code filed apart, so that the code only one side of a min/max
// reaches can be laid out in a block its choice guards; the code before the
// first node (head) and after the walk (tail); and each min/max that a
// choice selects, with its operands' enclosures, to be emitted when the
// blocks are laid out.
struct Capture {
  struct Choice {
    int node;
    Op op;
    std::string a, b, var, mag;  // mag: the deferred emitter's magnitude variable, else empty
  };
  int cur = -1;
  std::string head, tail, defs;
  std::vector<std::string> text;
  std::vector<Choice> choices;
  std::vector<int> choice_of;  // per node: its choice, or -1
  explicit Capture(size_t nodes) : text(nodes), choice_of(nodes, -1) {}
};

class EmitterBase {
 public:
  Capture* cap = nullptr;
  void begin_node(size_t i) {
    if (!cap) return;
    flush();
    cap->cur = static_cast<int>(i);
  }
  void flush() {
    if (!cap) return;
    (cap->cur >= 0 ? cap->text[cap->cur] : cap->head) += os_.str();
    os_.str("");
  }
  // A library call returning IG; its fields become quantities.
  std::string emit_ig(const std::string& expr) {
    std::string name = "g" + std::to_string(next_++);
    os_ << "  IG " << name << " = " << expr << ";\n";
    return name;
  }
  // Definitions of the power helpers the body calls (codegen/powers.h),
  // to go ahead of the function.
  std::string defs;

 protected:
  explicit EmitterBase(std::ostringstream& os) : os_(os) {}
  std::ostringstream& os_;
  int next_ = 0;
};

// The chain rule over the DAG, shared by the per-op and the deferred
// emitters (E: Emitter with quantities Q and nodes G, or DeferredEmitter
// with DQ and DG): v[i] is node i's value and gradient. False where the
// emitter does not take an op (the deferred one: not polynomial).
// A parameter slot (expr.h ParamSlots) is a leaf here, em.slot(k): its
// value is read from the parameter buffer, its gradient is 0, and the
// nodes inside it are not walked.
template <class E, class QT, class GT>
bool walk_chain_rule(const Expr& e, bool gradient, E& em, std::vector<GT>& v) {
  const ParamSlots slots = param_slots(e);
  std::vector<bool> live(e.nodes.size(), false);
  live[e.root] = true;
  for (size_t i = e.nodes.size(); i-- > 0;)
    if (live[i] && slots.slot_of_node[i] < 0) {
      if (e.nodes[i].a >= 0) live[e.nodes[i].a] = true;
      if (e.nodes[i].b >= 0) live[e.nodes[i].b] = true;
    }
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    if (!live[i]) continue;
    // An emitter that files its code per node (the pruned evaluator's) is told where each begins.
    if constexpr (requires { em.begin_node(i); }) em.begin_node(i);
    const Node& n = e.nodes[i];
    GT& r = v[i];
    for (QT& d : r.d) d = QT::constant({0.0, 0.0});
    if (slots.slot_of_node[i] >= 0) {
      r.v = em.slot(slots.slot_of_node[i]);
      continue;
    }
    const GT* a = n.a >= 0 ? &v[n.a] : nullptr;
    const GT* b = n.b >= 0 ? &v[n.b] : nullptr;
    switch (n.op) {
      case Op::Const: r.v = QT::constant({n.lo, n.hi}); continue;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: {
        int axis = n.op == Op::VarX ? 0 : n.op == Op::VarY ? 1 : 2;
        r.v = em.input(axis);
        r.d[axis] = QT::constant({1.0, 1.0});
        continue;
      }
      default: break;
    }
    // 1. Every operand known: fold (its derivatives are 0).
    if (a->v.known && (!b || b->v.known)) {
      r.v = QT::constant(iv::apply(n.op, a->v.c, b ? b->v.c : Interval{}, n.n));
      continue;
    }
    switch (n.op) {
      case Op::Neg:
        r.v = em.neg(a->v);
        if (gradient)
          for (int c = 0; c < 3; ++c) r.d[c] = em.neg(a->d[c]);
        continue;
      case Op::Add:
      case Op::Sub: {
        bool sub = n.op == Op::Sub;
        r.v = em.add(a->v, b->v, sub);
        if (gradient)
          for (int c = 0; c < 3; ++c) r.d[c] = em.add(a->d[c], b->d[c], sub);
        continue;
      }
      case Op::Mul:
        r.v = em.mul(a->v, b->v);
        if (gradient)  // (ab)' = a' b + a b'
          for (int c = 0; c < 3; ++c) r.d[c] = em.add(em.mul(a->d[c], b->v), em.mul(a->v, b->d[c]), false);
        continue;
      case Op::PowI: {
        if (!em.takes_powi(n.n)) break;
        r.v = em.powi(a->v, n.n);
        if (!gradient) continue;
        // (a^n)' = n a^(n-1) a'
        double k = static_cast<double>(n.n);
        QT dv = n.n == 1 ? QT::constant({1.0, 1.0}) : em.scale(em.powi(a->v, n.n - 1), {k, k});
        for (int c = 0; c < 3; ++c) r.d[c] = em.mul(a->d[c], dv);
        continue;
      }
      case Op::Div:
        // 3. By a constant without 0: a times the enclosure of 1/b.
        if (b->v.known && (b->v.c.lo > 0.0 || b->v.c.hi < 0.0)) {
          Interval inv = iv::apply(Op::Div, {1.0, 1.0}, b->v.c, 0);
          r.v = em.scale(a->v, inv);
          if (gradient)
            for (int c = 0; c < 3; ++c) r.d[c] = em.scale(a->d[c], inv);
          continue;
        }
        break;
      default: break;
    }
    if (!em.library(n.op, a, b, gradient, r)) return false;
  }
  return true;
}

}  // namespace beamcast::codegen
