// Code generation and run-time compilation: the assembled shader holds only
// the library sections a formula uses (and what they need), constants are
// enclosed exactly, the SPIR-V cache is used and survives corruption, and a
// compile error names its line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unistd.h>

#include "codegen/compiler.h"
#include "codegen/embedded.h"
#include "codegen/glsl.h"
#include "util/error.h"

namespace beamcast {
namespace {

bool has(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

std::string ray_shader(const char* f) {
  return assemble_shader(parse(f), "ray/ray.comp", {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient}, {});
}

TEST(Codegen, ShaderHoldsOnlyTheOpsTheFormulaUses) {
  std::string s = ray_shader("x*y + z");
  for (const char* used : {"vec2 i_mul(", "vec2 i_add(", "float p_mul(", "vec4 g_add("}) EXPECT_TRUE(has(s, used)) << used;
  for (const char* unused : {"i_sin(", "i_log(", "i_div(", "i_powi(", "p_sqrt(", "g_exp(", "iv_sincos("})
    EXPECT_FALSE(has(s, unused)) << unused << " is in a shader that does not use it";
}

TEST(Codegen, SectionsPullInWhatTheyNeed) {
  std::string s = ray_shader("tan(x) + y^-2 + pow(z, 0.5)");
  // tan needs the trig helpers and div; a negative power needs div; pow needs exp, log, mul.
  for (const char* need : {"vec2 i_tan(", "vec2 iv_sincos(", "vec2 i_div(", "vec2 i_exp(", "vec2 i_log(", "vec2 i_powi("})
    EXPECT_TRUE(has(s, need)) << need;
  EXPECT_FALSE(has(s, "vec2 i_sin(")) << "tan needs the trig helpers, not i_sin";
}

TEST(Codegen, LibrarySectionsClosure) {
  const std::string lib =
      "//@section common\nC\n//@section a needs b\nA\n//@section b needs c\nB\n//@section c\nCC\n//@section d\nD\n";
  EXPECT_EQ(library_sections(lib, {"a"}), "C\nA\nB\nCC\n");
  EXPECT_EQ(library_sections(lib, {"d"}), "C\nD\n");
}

TEST(Codegen, IntervalConstantsEncloseTheDecimalValue) {
  std::string body = generate_evaluator(parse("x + 0.1"), Evaluator::Interval);
  // The constant is emitted as vec2(uintBitsToFloat(LO), uintBitsToFloat(HI)).
  size_t p = body.find("vec2(uintBitsToFloat(0x");
  ASSERT_NE(p, std::string::npos) << body;
  unsigned lo_bits = std::strtoul(body.c_str() + p + 23, nullptr, 16);
  size_t q = body.find("uintBitsToFloat(0x", p + 25);
  unsigned hi_bits = std::strtoul(body.c_str() + q + 18, nullptr, 16);
  float lo, hi;
  std::memcpy(&lo, &lo_bits, 4);
  std::memcpy(&hi, &hi_bits, 4);
  EXPECT_LT(static_cast<double>(lo), 0.1);
  EXPECT_GT(static_cast<double>(hi), 0.1);
  EXPECT_EQ(std::nextafter(lo, 1.0f), hi) << "adjacent floats";
}

// The point bound: float arithmetic with its rounding error where the
// formula is a polynomial (the fast default), the interval evaluator on
// the point where it is not; and it must follow the interval evaluator it
// falls back to.
TEST(Codegen, PointBoundIsFloatArithmeticForPolynomials) {
  std::string poly = generate_evaluator(parse("(x^2 + y^2 - 1)^2 * 2.5 + z"), Evaluator::PointBound);
  const size_t fast_end = poly.find("#else");
  ASSERT_NE(fast_end, std::string::npos) << poly;
  const std::string fast = poly.substr(0, fast_end);
  EXPECT_TRUE(has(fast, "u_widen_p(")) << fast;
  EXPECT_FALSE(has(fast, "vec2 t")) << "no interval quantities in the point arithmetic:\n" << fast;
  std::string trig = generate_evaluator(parse("sin(x) + y"), Evaluator::PointBound);
  EXPECT_FALSE(has(trig, "#else")) << trig;
  EXPECT_TRUE(has(trig, "return bc_f_interval(vec2(p.x), vec2(p.y), vec2(p.z));")) << trig;
  EXPECT_THROW(assemble_shader(parse("x"), "eval/eval.comp", {Evaluator::PointBound, Evaluator::Interval}, {}), Error);
}

// Integer powers of any size compile in every evaluator (repeated squaring
// past 64); deferred rounding, whose error bound grows with n, declines
// them and leaves them to the per-op library, and the affine form takes
// their interval as an independent term.
TEST(Codegen, LargeIntegerPowersInEveryEvaluator) {
  const char* f = "x^65 + y^1000 - z^-1001 + x^1073741823 - 1";
  Expr e = parse(f);
  EXPECT_TRUE(affine_supported(e));
  EXPECT_FALSE(affine_polynomial(e));
  EXPECT_TRUE(affine_polynomial(parse("x^64 + y")));
  const std::string af = generate_evaluator(e, Evaluator::Affine);
  EXPECT_TRUE(has(af, "i_powi_1000(") && has(af, "af_hull(")) << af;
  EXPECT_FALSE(has(generate_evaluator(parse("x^65 + y"), Evaluator::Interval), "#if !BC_WIDEN_EXACT"));
  std::string src = assemble_shader(e, "ray/ray.comp", {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient}, {});
  EXPECT_TRUE(has(src, "i_powi_1073741823(X)")) << src;
  EXPECT_NO_THROW(compile_compute(src, "powers.comp"));
}

// Integer powers call loop-free helpers, not the library's loops: each
// inlined loop costs lavapipe's pipeline creation far more than its
// products (docs/platform.md), and every iteration spends the device's loop
// limit (docs/spec.md §7). No generated evaluator holds a loop, whatever
// the power, and a helper used by two evaluators of one shader is defined
// once.
TEST(Codegen, IntegerPowersAreLoopFree) {
  for (const char* f : {"x^2 + y^3 - z^4 + (x*y)^7 - 1", "sqrt(x^2 + y^2) - z^-3 + abs(y)^5", "x^64 - y^-63 + z^-64",
                        "x^65 - y^1000 + z^-70 + (x*y)^1073741824 - x^-1073741824 + y^0", "x^65537 - y^-1073741823"}) {
    Expr e = parse(f);
    for (Evaluator w : {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient, Evaluator::IntervalGradient,
                        Evaluator::PointBound, Evaluator::Affine}) {
      if (w == Evaluator::Affine && !affine_supported(e)) continue;
      std::string body = generate_evaluator(e, w);
      for (const char* loop : {"for (", "while (", "do {"}) EXPECT_FALSE(has(body, loop)) << f << "\n" << body;
      for (const char* lib : {"i_powi(", "u_powi(", "u_pow(", "u_mag_pow(", "p_powi(", "g_powi(", "af_powi(",
                              "_large("})
        EXPECT_FALSE(has(body, lib)) << f << ": " << lib << "\n" << body;
    }
    std::vector<Evaluator> all = {Evaluator::Interval, Evaluator::IntervalGradient, Evaluator::PointBound,
                                  Evaluator::Point, Evaluator::Gradient};
    if (affine_supported(e)) all.push_back(Evaluator::Affine);
    ShaderOptions so;
    so.defines = {{"BC_EVAL_MODE", "5"}, {"BC_AF_DIM", "3"}};
    EXPECT_NO_THROW(compile_compute(assemble_shader(e, "eval/eval.comp", all, so), "powers.comp")) << f;
  }
  // Repeated squaring: about 2 log2 n products per end point, not n.
  std::string body = generate_evaluator(parse("x^1073741823"), Evaluator::Interval);
  EXPECT_LT(body.size(), 8000u) << body;
}

// GLSL's functions by name (overloads together) with their bodies, and
// each #define as one more "function" (its text), comments stripped: enough
// to follow calls through a shader, over-approximated (every identifier a
// body names counts as a call).
std::map<std::string, std::string> functions(const std::string& src) {
  std::string code, text;
  for (size_t i = 0; i < src.size(); ++i) {  // strip comments
    if (src.compare(i, 2, "//") == 0) i = std::min(src.find('\n', i), src.size()) - 1;
    else if (src.compare(i, 2, "/*") == 0) i = std::min(src.find("*/", i), src.size()) + 1;
    else text += src[i];
  }
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    size_t h = line.find_first_not_of(" \t");
    if (h != std::string::npos && line[h] == '#') {
      std::istringstream ls(line.substr(h + 1));
      std::string directive, name;
      if (ls >> directive >> name && directive == "define") out[name.substr(0, name.find('('))] += line;
      continue;
    }
    code += line + "\n";
  }
  int depth = 0;
  size_t head = 0, open = 0;
  for (size_t i = 0; i < code.size(); ++i) {
    if (code[i] == '{' && depth++ == 0) open = i;
    if (code[i] == '}' && --depth == 0) {
      std::string header = code.substr(head, open - head);
      size_t paren = header.find('(');
      if (paren != std::string::npos) {
        size_t end = header.find_last_not_of(" \t\n", paren - 1) + 1, start = end;
        while (start > 0 && (std::isalnum(static_cast<unsigned char>(header[start - 1])) || header[start - 1] == '_'))
          --start;
        out[header.substr(start, end - start)] += code.substr(open, i - open + 1);
      }
      head = i + 1;
    }
    if (code[i] == ';' && depth == 0) head = i + 1;
  }
  return out;
}

std::set<std::string> identifiers(const std::string& s) {
  std::set<std::string> ids;
  for (size_t i = 0; i < s.size();) {
    auto word = [&](size_t k) { return std::isalnum(static_cast<unsigned char>(s[k])) || s[k] == '_'; };
    if (!word(i)) { ++i; continue; }
    size_t j = i;
    while (j < s.size() && word(j)) ++j;
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) ids.insert(s.substr(i, j - i));
    i = j;
  }
  return ids;
}

bool holds_loop(const std::string& body) {
  for (const std::string& id : identifiers(body))
    if (id == "for" || id == "while" || id == "do") return true;
  return false;
}

// The functions a shader's main reaches, over its calls.
std::set<std::string> reachable(const std::map<std::string, std::string>& fns) {
  std::set<std::string> seen = {"main"};
  std::vector<std::string> todo = {"main"};
  while (!todo.empty()) {
    std::string f = todo.back();
    todo.pop_back();
    auto it = fns.find(f);
    if (it == fns.end()) continue;
    for (const std::string& id : identifiers(it->second))
      if (fns.count(id) && seen.insert(id).second) todo.push_back(id);
  }
  return seen;
}

// The loops a pass runs are its own, counted against the device's loop
// limit (docs/spec.md §7): no function of the op libraries or of the
// generated evaluators that a beam or ray pass reaches holds a loop, for a
// formula with every op and powers past 64 (the affine form too).
TEST(Codegen, PassesReachNoLoopOutsideTheirOwn) {
  std::map<std::string, std::string> formula_code;  // the libraries' functions and the evaluators'
  for (const embedded::File& f : embedded::files())
    if (std::string(f.path).rfind("lib/", 0) == 0)
      for (auto& [name, body] : functions(f.text)) formula_code[name] += body;
  ASSERT_TRUE(holds_loop(formula_code.at("iv_pow_large"))) << "the loop finder finds the library's loops";
  const Evaluator E = Evaluator::Interval, P = Evaluator::Point, G = Evaluator::Gradient,
                  IG = Evaluator::IntervalGradient, PB = Evaluator::PointBound, A = Evaluator::Affine;
  const std::string general =
      "min(sin(x)*cos(y) + tan(z) - atan(x/y), max(sqrt(abs(x)) + exp(y) - log(z^2 + 1), pow(x^2 + 1, 0.3))) - x^65 + "
      "y^1000 - z^-70 + (x*y)^1073741824 - x^-1073741824 + z^-64 + y^7 - 1";
  const std::string polynomial = "x^64 - y^63*z + (x*y)^5 - z^2 + 1";
  struct Build {
    const std::string* f;
    const char* pass;
    std::vector<Evaluator> evs;
  };
  std::vector<Build> builds = {{&general, "ray/ray.comp", {E, P, G}},    {&general, "beam/cast.comp", {E}},
                               {&general, "beam/cast.comp", {E, IG, PB}}, {&polynomial, "beam/cast.comp", {E, A}},
                               {&general, "beam/cast.comp", {E, A}},     {&general, "beam/probe.comp", {P, G}},
                               {&general, "beam/cast.comp", {E, Evaluator::IntervalPruned}}};
  for (const char* shade : {"beam/shade_pixels.comp", "beam/shade_hits.comp", "beam/shade_march.comp",
                            "beam/shade_search.comp", "beam/shade_search_refill.comp"}) {
    builds.push_back({&general, shade, {E, P, G}});
    builds.push_back({&general, shade, {E, P, G, IG, PB}});
    builds.push_back({&polynomial, shade, {E, P, G, A}});
    builds.push_back({&general, shade, {E, P, G, A}});
  }
  for (const Build& b : builds) {
    Expr e = parse(*b.f);
    if (std::find(b.evs.begin(), b.evs.end(), A) != b.evs.end()) {
      ASSERT_TRUE(affine_supported(e));
    }
    std::map<std::string, std::string> own = formula_code;
    for (Evaluator w : b.evs)
      for (auto& [name, body] : functions(generate_evaluator(e, w))) own[name] += body;
    std::map<std::string, std::string> fns = functions(assemble_shader(e, b.pass, b.evs, {}));
    std::set<std::string> reached = reachable(fns);
    SCOPED_TRACE(std::string(b.pass) + " of " + *b.f);
    auto evaluator = [](const std::string& f) { return f.rfind("bc_f_", 0) == 0; };
    if (std::string(b.pass) != "beam/shade_pixels.comp") {  // (which runs no evaluator)
      EXPECT_TRUE(std::any_of(reached.begin(), reached.end(), evaluator)) << "the pass reaches an evaluator";
    }
    for (const std::string& f : reached)
      if (own.count(f)) {
        EXPECT_FALSE(holds_loop(fns.at(f))) << f << " holds a loop:\n" << fns.at(f);
      }
  }
}

// Deferred rounding's error factor (d + 2) 2^-24 holds for depth d < 2000:
// a deeper chain keeps the per-op rounding.
TEST(Codegen, DeepChainsKeepPerOpRounding) {
  std::string chain = "x";
  for (int i = 0; i < 2100; ++i) chain += " + x*y";
  EXPECT_FALSE(has(generate_evaluator(parse(chain), Evaluator::Interval), "#if !BC_WIDEN_EXACT"));
  EXPECT_TRUE(has(generate_evaluator(parse("x*y + x*y*z + z"), Evaluator::Interval), "#if !BC_WIDEN_EXACT"));
}

// Generation is linear in the formula's size: a 100000-node formula (a
// large model's scale) gives every evaluator's GLSL in well under the
// time a quadratic step would take (that step once checked every node
// against every other).
TEST(Codegen, LargeFormulasGenerateInLinearTime) {
  std::string f = "x";
  for (int i = 1; i <= 50000; ++i) f += " + " + std::to_string(i) + "*y";
  Expr e = parse(f);
  ASSERT_GT(e.nodes.size(), 100000u);
  EXPECT_TRUE(affine_supported(e));
  for (Evaluator w : {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient, Evaluator::IntervalGradient,
                      Evaluator::PointBound, Evaluator::Affine})
    EXPECT_FALSE(generate_evaluator(e, w).empty());
}

// Deferred rounding's magnitude guard over many library results is built
// in statements, not one expression nested as deep as the formula.
TEST(Codegen, ManyLibraryOpsKeepTheGuardFlat) {
  std::string f = "x";
  for (int i = 1; i <= 200; ++i) f += " + sqrt(x*x + " + std::to_string(i) + ")";
  Expr e = parse(f);
  for (bool gradient : {false, true}) {
    std::string body = generate_evaluator(e, gradient ? Evaluator::IntervalGradient : Evaluator::Interval);
    ASSERT_TRUE(has(body, "#if !BC_WIDEN_EXACT")) << "deferred rounding applies";
    EXPECT_TRUE(has(body, "bc_guard = max(bc_guard, ")) << body.substr(0, 2000);
    EXPECT_FALSE(has(body, "max(max(max(max(")) << "nested guard";
  }
  std::string src = assemble_shader(e, "ray/ray.comp", {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient}, {});
  EXPECT_NO_THROW(compile_compute(src, "guard.comp"));
}

// A constant past float range would be infinite on the device: a formula
// error naming its column, before any shader is built.
TEST(Codegen, ConstantsPastFloatRangeAreFormulaErrors) {
  try {
    assemble_shader(parse("x - 1e39"), "ray/ray.comp", {Evaluator::Interval}, {});
    FAIL() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.column(), 5);
    EXPECT_TRUE(has(e.reason(), "outside float range")) << e.what();
  }
}

class CompilerCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("bc-cache-test-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    setenv("BEAMCAST_CACHE_DIR", dir_.c_str(), 1);
  }
  void TearDown() override {
    unsetenv("BEAMCAST_CACHE_DIR");
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

TEST_F(CompilerCache, SecondCompileReadsTheCacheAndCorruptionIsIgnored) {
  std::string src = ray_shader("x^2 + y^2 + z^2 - 1");
  CompileResult a = compile_compute(src, "t.comp");
  EXPECT_FALSE(a.from_cache);
  ASSERT_GT(a.spirv.size(), 5u);
  EXPECT_EQ(a.spirv[0], 0x07230203u);
  CompileResult b = compile_compute(src, "t.comp");
  EXPECT_TRUE(b.from_cache);
  EXPECT_EQ(a.spirv, b.spirv);
  // Corrupt every cached file: the next compile must notice and recompile.
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir_))
    if (f.is_regular_file()) std::ofstream(f.path(), std::ios::binary) << "garbage!";
  CompileResult c = compile_compute(src, "t.comp");
  EXPECT_FALSE(c.from_cache);
  EXPECT_EQ(a.spirv, c.spirv);
}

TEST(Compiler, ErrorsNameTheLine) {
  try {
    compile_compute("#version 450\nlayout(local_size_x = 1) in;\nvoid main() {\n  float v = ;\n}\n", "broken.comp");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Compile);
    EXPECT_TRUE(has(e.what(), "broken.comp")) << e.what();
    EXPECT_TRUE(has(e.what(), "4 >   float v = ;")) << e.what();
  }
}

}  // namespace
}  // namespace beamcast
