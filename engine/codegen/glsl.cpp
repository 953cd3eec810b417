// Expr → GLSL, and shader assembly from fragments (see glsl.h).
#include "codegen/glsl.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "codegen/affine_emit.h"
#include "codegen/chain_rule.h"
#include "codegen/embedded.h"
#include "codegen/interval_emit.h"
#include "codegen/poly_emit.h"
#include "codegen/powers.h"
#include "shaders/common/types.h"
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
    case Evaluator::Polynomial: return "lib/poly.glsl";
    case Evaluator::IntervalPruned: return "lib/interval.glsl";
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
  if (w == Evaluator::Affine) return codegen::generate_affine_evaluator(e);
  if (w == Evaluator::Polynomial) return codegen::generate_polynomial_evaluator(e);
  if (w == Evaluator::Interval || w == Evaluator::IntervalGradient)
    return codegen::generate_interval_evaluator(e, w == Evaluator::IntervalGradient);
  if (w == Evaluator::PointBound) return codegen::generate_point_bound_evaluator(e);
  if (w == Evaluator::IntervalPruned) return codegen::generate_pruned_interval_evaluator(e).text;
  // The point and gradient evaluators: one library call per node.
  const bool gradient = w == Evaluator::Gradient;
  const char* T = gradient ? "vec4" : "float";
  const char* P = gradient ? "g_" : "p_";
  std::ostringstream os;
  std::string defs;
  const ParamSlots ps = param_slots(e);
  os << T << (gradient ? " bc_f_gradient(vec3 p) {\n" : " bc_f_point(vec3 p) {\n");
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    if (ps.inside[i]) continue;  // folded into its slot on the host
    os << "  " << T << " v" << i << " = ";
    if (ps.slot_of_node[i] >= 0) {  // the slot's float middle, as const_value takes a constant's
      const std::string mid = codegen::slot_ref(ps.slot_of_node[i]) + ".z";
      os << (gradient ? "vec4(" + mid + ", 0.0, 0.0, 0.0)" : mid) << ";\n";
      continue;
    }
    switch (n.op) {
      case Op::Const: os << const_value(n, gradient); break;
      case Op::Param: throw Error(ErrorKind::Internal, "a parameter outside its slot");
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

std::vector<float> param_buffer_data(const Expr& e) {
  const ParamSlots ps = param_slots(e);
  const std::vector<Interval> values = slot_values(e, ps);
  std::vector<float> out(4 * (gpu::kParamSlotBase + values.size()), 0.0f);
  const float kMinNormal = std::numeric_limits<float>::min();
  bool point_ok = true;
  float max_mag = 0.0f;
  for (size_t k = 0; k < values.size(); ++k) {
    const Interval c = values[k];
    // Outward, as glsl() rounds a constant; a denormal end point is moved
    // outward to 0 or the smallest normal, so that a device flushing
    // denormals reads an enclosure still (deferred rounding takes a slot
    // as exact).
    float lo = codegen::float_down(c.lo), hi = codegen::float_up(c.hi);
    if (lo != 0.0f && std::fabs(lo) < kMinNormal) lo = lo > 0.0f ? 0.0f : -kMinNormal;
    if (hi != 0.0f && std::fabs(hi) < kMinNormal) hi = hi > 0.0f ? kMinNormal : -0.0f;
    // The middle and radius as the point, gradient and affine evaluators
    // take a constant's (const_value, float_mid_rad).
    const auto [mid, rad] = codegen::float_mid_rad(c.lo, c.hi);
    // The deferred point arithmetic counts the middle as one rounding.
    const double err = std::fmax(std::fabs(c.lo - mid), std::fabs(c.hi - mid));
    if (!(err <= std::ldexp(std::fabs(static_cast<double>(mid)), -24)) || (mid != 0.0f && std::fabs(mid) < kMinNormal))
      point_ok = false;
    max_mag = std::fmax(max_mag, std::fmax(std::fabs(lo), std::fabs(hi)));
    float* slot = &out[4 * (gpu::kParamSlotBase + k)];
    slot[0] = lo;
    slot[1] = hi;
    slot[2] = mid;
    slot[3] = rad;
  }
  out[0] = point_ok ? 1.0f : 0.0f;
  out[1] = max_mag;
  out[2] = static_cast<float>(values.size());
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
  // The parameter buffer, in every pass (types.h kParamSet): the generated
  // evaluators read their slots there.
  os << "layout(std430, set = kParamSet, binding = kParamBindSlots) readonly buffer BcParams { vec4 bc_param[]; };\n";
  // Each entry is copied once per invocation into a global (bc_p0 the
  // header, bc_pK slot K - kParamSlotBase), which the evaluators read:
  // lavapipe loads a storage buffer lane by lane, and an evaluator runs
  // many times per invocation.
  const size_t entries = gpu::kParamSlotBase + param_slots(e).nodes.size();
  std::string load = "void bc_load_params() {\n";
  for (size_t k = 0; k < entries; ++k) {
    os << "vec4 bc_p" << k << ";\n";
    load += "  bc_p" + std::to_string(k) + " = bc_param[" + std::to_string(k) + "];\n";
  }
  os << load << "}\n";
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
    if (w != Evaluator::Interval && w != Evaluator::PointBound && w != Evaluator::IntervalPruned) {
      std::vector<std::string> w_ops = ops;
      if (w == Evaluator::Affine)
        for (std::string& n : codegen::affine_extra_sections(e)) w_ops.push_back(std::move(n));
      os << library_sections(std::string(embedded::source(lib_of(w))), w_ops);
    }
  // The point bound falls back to the interval evaluator, so follows it.
  auto at = [&](Evaluator w) { return std::find(evaluators.begin(), evaluators.end(), w) - evaluators.begin(); };
  if (at(Evaluator::PointBound) < static_cast<long>(evaluators.size()) && at(Evaluator::Interval) > at(Evaluator::PointBound))
    throw Error(ErrorKind::Internal, "the point-bound evaluator needs the interval evaluator listed before it");
  for (Evaluator w : evaluators) os << generate_evaluator(e, w);
  std::set<std::string> seen;
  std::string body = expand_includes(embedded::source(pass), seen);
  const size_t main_at = body.find("void main()");
  const size_t open = main_at == std::string::npos ? main_at : body.find('{', main_at);
  if (open == std::string::npos) throw Error(ErrorKind::Internal, "no main() in " + pass);
  body.insert(open + 1, "\n  bc_load_params();");
  os << body;
  return os.str();
}

}  // namespace beamcast
