// Expr → GLSL, and shader assembly from fragments (see glsl.h).
#include "codegen/glsl.h"

#include <algorithm>
#include <optional>
#include <set>
#include <sstream>

#include "codegen/embedded.h"
#include "codegen/interval_emit.h"
#include "codegen/powers.h"
#include "util/error.h"

namespace beamcast {

namespace embedded {
std::string_view source(std::string_view path) {
  for (const File& f : files())
    if (path == f.path) return f.text;
  throw Error(ErrorKind::Internal, "shader source not embedded: " + std::string(path));
}
}  // namespace embedded

using codegen::float_lit;

namespace {

const char* lib_of(Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "lib/interval.glsl";
    case Evaluator::Point: return "lib/point.glsl";
    case Evaluator::Gradient: return "lib/gradient.glsl";
    case Evaluator::IntervalGradient: return "lib/interval_gradient.glsl";
    case Evaluator::PointBound: return "lib/interval.glsl";  // its `deferred` section
    case Evaluator::Affine: return "lib/affine.glsl";
  }
  return "";
}

// The point (float) and gradient (vec4 dual number) evaluators' leaves.
std::string leaf_value(const Node& n, bool gradient) {
  const char* var = n.op == Op::VarX ? "x" : n.op == Op::VarY ? "y" : "z";
  if (!gradient) return std::string("p.") + var;
  return std::string("vec4(p.") + var + (n.op == Op::VarX ? ", 1.0, 0.0, 0.0)"
                                        : n.op == Op::VarY ? ", 0.0, 1.0, 0.0)"
                                                           : ", 0.0, 0.0, 1.0)");
}
std::string const_value(const Node& n, bool gradient) {
  std::string mid = float_lit(static_cast<float>(0.5 * (n.lo + n.hi)));
  return gradient ? "vec4(" + mid + ", 0.0, 0.0, 0.0)" : mid;
}

// Replaces each line `#include "PATH"` with the embedded shaders/PATH (once).
std::string expand_includes(std::string_view text, std::set<std::string>& seen) {
  std::string out;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("#include \"", 0) == 0) {
      std::string path = line.substr(10, line.find('"', 10) - 10);
      if (seen.insert(path).second) out += expand_includes(embedded::source(path), seen);
      continue;
    }
    out += line + "\n";
  }
  return out;
}

}  // namespace

namespace {
// One node of the affine evaluator: its GLSL expression (one library call),
// or nothing where the op has no affine rule. A product with a constant
// scales by the constant's float middle and radius.
std::optional<std::string> affine_node(const Expr& e, const Node& n, std::string& defs) {
  auto v = [](int i) { return "v" + std::to_string(i); };
  // A constant node's (middle, radius) as GLSL literals, if it is one.
  auto konst = [&](int i) -> std::optional<std::string> {
    const Node& c = e.nodes[i];
    if (c.op != Op::Const) return std::nullopt;
    float k = static_cast<float>(0.5 * (c.lo + c.hi));
    float kr = codegen::float_up(std::max(c.hi - static_cast<double>(k), static_cast<double>(k) - c.lo));
    return float_lit(k) + ", " + float_lit(kr);
  };
  switch (n.op) {
    case Op::Const: return "af_const(" + *konst(static_cast<int>(&n - e.nodes.data())) + ")";
    case Op::VarX: return std::string("X");
    case Op::VarY: return std::string("Y");
    case Op::VarZ: return std::string("Z");
    case Op::Neg: return "af_neg(" + v(n.a) + ")";
    case Op::Add: return "af_add(" + v(n.a) + ", " + v(n.b) + ")";
    case Op::Sub: return "af_sub(" + v(n.a) + ", " + v(n.b) + ")";
    case Op::Mul:
      if (auto k = konst(n.a)) return "af_scale(" + v(n.b) + ", " + *k + ")";
      if (auto k = konst(n.b)) return "af_scale(" + v(n.a) + ", " + *k + ")";
      if (n.a == n.b) return "af_sq(" + v(n.a) + ")";
      return "af_mul(" + v(n.a) + ", " + v(n.b) + ")";
    case Op::PowI:  // (af_powi's error bound is linear in n: small n only)
      if (n.n < 0 || n.n > 64) return std::nullopt;
      return codegen::pow_call(codegen::PowKind::Affine, n.n, v(n.a), defs);
    case Op::Div:
    case Op::Pow:
    case Op::Sqrt:
    case Op::Exp:
    case Op::Log:
    case Op::Sin:
    case Op::Cos:
    case Op::Tan:
    case Op::Atan:
    case Op::Abs:
    case Op::Min:
    case Op::Max: return std::nullopt;
  }
  return std::nullopt;
}

std::string generate_affine_evaluator(const Expr& e) {
  if (!affine_supported(e)) throw Error(ErrorKind::Internal, "the affine evaluator does not take: " + e.formula);
  std::ostringstream os;
  std::string defs;
  os << "AF bc_f_affine(AF X, AF Y, AF Z) {\n";
  for (size_t i = 0; i < e.nodes.size(); ++i)  // (a node without a rule is unreachable: affine_supported)
    os << "  AF v" << i << " = " << affine_node(e, e.nodes[i], defs).value_or("AF(0.0, AF_S(0.0), IV_INF)") << ";\n";
  os << "  return v" << e.root << ";\n}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
}
}  // namespace

bool affine_supported(const Expr& e) {
  // Reachable nodes only (one pass from the root: the node order is an
  // evaluation order), so a large formula costs linear time.
  std::vector<char> live(e.nodes.size(), 0);
  if (e.root >= 0) live[e.root] = 1;
  for (size_t i = e.nodes.size(); i-- > 0;) {
    if (!live[i]) continue;
    const Node& n = e.nodes[i];
    std::string defs;  // (not needed here)
    if (!affine_node(e, n, defs)) return false;
    if (n.a >= 0) live[n.a] = 1;
    if (n.b >= 0) live[n.b] = 1;
  }
  return true;
}

namespace {
// Statements of generated code between two block boundaries (split_blocks).
constexpr int kStatementsPerBlock = 32;

// Ends the straight-line block every kStatementsPerBlock statements with an
// empty `if (true) {}`. Each node calls a library function, and the
// driver's inlining of a call moves the rest of the calling block (Mesa's
// NIR splits the block at the call and stitches the callee in), so in one
// block the inlining grows with the square of the formula's size; between
// boundaries it is bounded. The optimiser removes the empty branches
// before code generation: the compiled code is the same
// (docs/platform.md, "What a model's size costs"). A statement here is a
// line of two spaces' indent ending in ';' that assigns, as every emitter
// writes them.
std::string split_blocks(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  out.reserve(text.size() + text.size() / 16);
  int statements = 0;
  while (std::getline(in, line)) {
    const bool statement = line.size() > 3 && line.compare(0, 2, "  ") == 0 && line[2] != ' ' &&
                           line.back() == ';' && line.compare(0, 8, "  return") != 0 &&
                           line.find('=') != std::string::npos;
    if (statement && ++statements % kStatementsPerBlock == 0) out += "  if (true) {}\n";
    out += line;
    out += '\n';
  }
  return out;
}

std::string generate_unsplit(const Expr& e, Evaluator w);
}  // namespace

std::string generate_evaluator(const Expr& e, Evaluator w) { return split_blocks(generate_unsplit(e, w)); }

namespace {
std::string generate_unsplit(const Expr& e, Evaluator w) {
  if (w == Evaluator::Affine) return generate_affine_evaluator(e);
  if (w == Evaluator::Interval || w == Evaluator::IntervalGradient)
    return codegen::generate_interval_evaluator(e, w == Evaluator::IntervalGradient);
  if (w == Evaluator::PointBound) return codegen::generate_point_bound_evaluator(e);
  // The point and gradient evaluators: one library call per node.
  const bool gradient = w == Evaluator::Gradient;
  const char* T = gradient ? "vec4" : "float";
  const char* P = gradient ? "g_" : "p_";
  std::ostringstream os;
  std::string defs;
  os << T << (gradient ? " bc_f_gradient(vec3 p) {\n" : " bc_f_point(vec3 p) {\n");
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    os << "  " << T << " v" << i << " = ";
    switch (n.op) {
      case Op::Const: os << const_value(n, gradient); break;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: os << leaf_value(n, gradient); break;
      // A loop-free helper, any n (codegen/powers.h).
      case Op::PowI:
        os << codegen::pow_call(gradient ? codegen::PowKind::Gradient : codegen::PowKind::Point, n.n,
                                "v" + std::to_string(n.a), defs);
        break;
      case Op::Neg:
      case Op::Sqrt:
      case Op::Exp:
      case Op::Log:
      case Op::Sin:
      case Op::Cos:
      case Op::Tan:
      case Op::Atan:
      case Op::Abs: os << P << info(n.op).name << "(v" << n.a << ")"; break;
      case Op::Add:
      case Op::Sub:
      case Op::Mul:
      case Op::Div:
      case Op::Pow:
      case Op::Min:
      case Op::Max: os << P << info(n.op).name << "(v" << n.a << ", v" << n.b << ")"; break;
    }
    os << ";\n";
  }
  os << "  return v" << e.root << ";\n}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
}
}  // namespace

namespace {
struct Section {
  std::string name, text;
  std::vector<std::string> needs;
};
// Splits a library into sections: "//@section NAME [needs A B]".
std::vector<Section> split_sections(const std::string& lib) {
  std::vector<Section> sections;
  std::istringstream in(lib);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("//@section ", 0) == 0) {
      std::istringstream hs(line.substr(11));
      Section s;
      hs >> s.name;
      std::string word;
      if (hs >> word && word == "needs")
        while (hs >> word) s.needs.push_back(word);
      sections.push_back(std::move(s));
    } else if (!sections.empty()) {
      sections.back().text += line + "\n";
    }
  }
  return sections;
}
std::set<std::string> closure(const std::vector<Section>& sections, const std::vector<std::string>& ops) {
  std::set<std::string> want(ops.begin(), ops.end());
  want.insert("common");
  for (bool grew = true; grew;) {
    grew = false;
    for (const Section& s : sections)
      if (want.count(s.name))
        for (const std::string& n : s.needs) grew |= want.insert(n).second;
  }
  return want;
}
}  // namespace

std::vector<std::string> library_closure(const std::string& lib, const std::vector<std::string>& ops) {
  std::set<std::string> want = closure(split_sections(lib), ops);
  return {want.begin(), want.end()};
}

std::string library_sections(const std::string& lib, const std::vector<std::string>& ops) {
  std::vector<Section> sections = split_sections(lib);
  std::set<std::string> want = closure(sections, ops);
  std::string out;
  for (const Section& s : sections)
    if (want.count(s.name)) out += s.text;
  return out;
}

void check_device_nodes(const Expr& e) {
  if (e.nodes.size() <= kMaxDeviceNodes) return;
  throw Error(ErrorKind::Parse, "formula too large for the device: " + std::to_string(e.nodes.size()) +
                                    " nodes (operations, variables and constants, a shared one counted once), more than "
                                    "the limit of " + std::to_string(kMaxDeviceNodes) +
                                    ", past which its compile would not end in useful time (docs/spec.md §7)");
}

std::string assemble_shader(const Expr& e, const std::string& pass, const std::vector<Evaluator>& evaluators,
                            const ShaderOptions& opts) {
  check_device_nodes(e);     // before any code is generated: the compile would not end in useful time
  check_float_constants(e);  // a constant past float range would be infinite on the device
  std::vector<std::string> ops;
  for (Op op : e.ops_used()) ops.emplace_back(info(op).name);
  // Every pass builds world boxes with interval add and mul.
  ops.emplace_back("add");
  ops.emplace_back("mul");
  std::ostringstream os;
  os << "#version 450\n";
  os << "#define BC_WIDEN_EXACT " << (opts.widen_exact ? 1 : 0) << "\n";
  for (const auto& [k, v] : opts.defines) os << "#define " << k << " " << v << "\n";
  os << embedded::source("common/types.h") << "\n";
  // The interval library is always present: passes use its helpers, and the
  // interval-gradient library (and the mean-value form) is built on it.
  // The generated interval code may also negate and subtract
  // (engine/codegen/interval_emit.cpp).
  std::vector<std::string> iv_ops = ops;
  iv_ops.emplace_back("neg");
  iv_ops.emplace_back("sub");
  iv_ops.emplace_back("deferred");  // the generated evaluators' deferred-rounding ops
  bool ig = std::find(evaluators.begin(), evaluators.end(), Evaluator::IntervalGradient) != evaluators.end();
  if (ig) {
    for (const std::string& n : library_closure(std::string(embedded::source(lib_of(Evaluator::IntervalGradient))), ops))
      iv_ops.push_back(n);
  }
  os << library_sections(std::string(embedded::source(lib_of(Evaluator::Interval))), iv_ops);
  for (Evaluator w : evaluators)
    if (w != Evaluator::Interval && w != Evaluator::PointBound)
      os << library_sections(std::string(embedded::source(lib_of(w))), ops);
  // The point bound falls back to the interval evaluator, so follows it.
  auto at = [&](Evaluator w) { return std::find(evaluators.begin(), evaluators.end(), w) - evaluators.begin(); };
  if (at(Evaluator::PointBound) < static_cast<long>(evaluators.size()) && at(Evaluator::Interval) > at(Evaluator::PointBound))
    throw Error(ErrorKind::Internal, "the point-bound evaluator needs the interval evaluator listed before it");
  for (Evaluator w : evaluators) os << generate_evaluator(e, w);
  std::set<std::string> seen;
  os << expand_includes(embedded::source(pass), seen);
  return os.str();
}

}  // namespace beamcast
