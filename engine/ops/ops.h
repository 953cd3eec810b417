// The one table of operations. Each row generates the Op enum, the parser's
// keyword (functions), and the name of the GLSL library function of every
// evaluator (i_NAME interval, p_NAME point, g_NAME gradient). Adding an op is
// one row here, one case in each evaluator (a missing case is a compile error:
// -Werror=switch), one section in each shaders/lib/*.glsl, and its tests.
#pragma once
#include <cstdint>
#include <optional>
#include <string_view>

namespace beamcast {

enum class OpKind : uint8_t { Leaf, Unary, Binary, Function };

//  X(Enum,  name,    arity, kind)
#define BC_OPS(X)                        \
  X(Const, "const", 0, Leaf)             \
  X(VarX, "x", 0, Leaf)                  \
  X(VarY, "y", 0, Leaf)                  \
  X(VarZ, "z", 0, Leaf)                  \
  X(Param, "param", 0, Leaf) /* a [params] value: Node::n indexes Expr::param_names */ \
  X(Neg, "neg", 1, Unary)                \
  X(Add, "add", 2, Binary)               \
  X(Sub, "sub", 2, Binary)               \
  X(Mul, "mul", 2, Binary)               \
  X(Div, "div", 2, Binary)               \
  X(PowI, "powi", 1, Unary) /* x^n, n an integer constant */ \
  X(Pow, "pow", 2, Function) /* x^y, y real: needs x > 0 */  \
  X(Sqrt, "sqrt", 1, Function)           \
  X(Exp, "exp", 1, Function)             \
  X(Log, "log", 1, Function)             \
  X(Sin, "sin", 1, Function)             \
  X(Cos, "cos", 1, Function)             \
  X(Tan, "tan", 1, Function)             \
  X(Atan, "atan", 1, Function)           \
  X(Abs, "abs", 1, Function)             \
  X(Min, "min", 2, Function)             \
  X(Max, "max", 2, Function)

enum class Op : uint8_t {
#define BC_X(e, n, a, k) e,
  BC_OPS(BC_X)
#undef BC_X
};

struct OpInfo {
  std::string_view name;
  int arity;
  OpKind kind;
};

inline constexpr OpInfo kOpInfo[] = {
#define BC_X(e, n, a, k) {n, a, OpKind::k},
    BC_OPS(BC_X)
#undef BC_X
};
inline constexpr int kOpCount = sizeof(kOpInfo) / sizeof(kOpInfo[0]);

constexpr const OpInfo& info(Op op) { return kOpInfo[static_cast<int>(op)]; }

// The function of that name (sqrt, min, ...), if any.
std::optional<Op> function_by_name(std::string_view name);

// Largest |n| accepted as an integer power x^n (a larger integer exponent is
// a formula error): every evaluator takes any |n| up to it, by repeated
// squaring past 64, and n - 1 and -n stay inside int.
inline constexpr int kMaxIntPower = 1 << 30;

}  // namespace beamcast
