// Loop-free integer powers (see powers.h). Each helper is the library
// function's loop unrolled: the same operations in the same order, the
// chain of products up to 64 and the repeated squaring past it.
#include "codegen/powers.h"

#include <cstdlib>
#include <sstream>

#include "ops/ops.h"
#include "util/error.h"

namespace beamcast::codegen {

namespace {

std::string suffix(int n) { return n < 0 ? "m" + std::to_string(-n) : std::to_string(n); }

// `r = STEP;` k times, STEP written with r (e.g. "up(r * v)").
std::string steps(int k, const std::string& step) {
  std::string s;
  for (int i = 0; i < k; ++i) s += "  r = " + step + ";\n";
  return s;
}

// Appends `body` (a definition of `name`) to defs once per shader.
void define(std::string& defs, const std::string& name, const std::string& body) {
  const std::string guard = "BC_HAVE_" + name;
  if (defs.find("#ifndef " + guard + "\n") != std::string::npos) return;
  defs += "#ifndef " + guard + "\n#define " + guard + "\n" + body + "#endif\n";
}

// How each product of a power is rounded: not at all (the deferred forms
// and the point evaluators), or outward per product (the interval form).
enum class Rounding { None, Down, Up };

std::string rounded(Rounding rnd, const std::string& product) {
  if (rnd == Rounding::Up) return "up(" + product + ")";
  if (rnd == Rounding::Down) return "max(0.0, dn(" + product + "))";
  return product;
}

// r = v, then r *= v: v^m by m - 1 products (iv_pow_dn / iv_pow_up and
// u_pow of shaders/lib/interval.glsl).
std::string chain(const std::string& name, int m, Rounding rnd, std::string& defs) {
  define(defs, name, "float " + name + "(float v) {\n  float r = v;\n" + steps(m - 1, rounded(rnd, "r * v")) +
                         "  return r;\n}\n");
  return name;
}

// r = 1.0, sq = v, then repeated squaring over the bits of m from the
// lowest (iv_pow_large, p_powi_large, g_powi_large); the last square,
// never used, is left out.
std::string squaring(const std::string& name, int m, Rounding rnd, std::string& defs) {
  std::string body = "float " + name + "(float v) {\n  float r = 1.0, sq = v;\n";
  for (int k = m; k > 0; k >>= 1) {
    if (k & 1) body += "  r = " + rounded(rnd, "r * sq") + ";\n";
    if (k > 1) body += "  sq = " + rounded(rnd, "sq * sq") + ";\n";
  }
  define(defs, name, body + "  return r;\n}\n");
  return name;
}

// The interval form's bound of v^m for v >= 0, rounded down or up: the
// chain up to 64, repeated squaring past it.
std::string iv_pow(bool upward, int m, std::string& defs) {
  const std::string name = std::string(upward ? "iv_pow_up_" : "iv_pow_dn_") + std::to_string(m);
  const Rounding rnd = upward ? Rounding::Up : Rounding::Down;
  return m > 64 ? squaring(name, m, rnd, defs) : chain(name, m, rnd, defs);
}

// r = 1.0, then r *= v, k times (p_powi, g_powi, af_pow_f).
std::string one_chain(int k, std::string& defs) {
  const std::string name = "bc_pow1_" + std::to_string(k);
  define(defs, name, "float " + name + "(float v) {\n  float r = 1.0;\n" + steps(k, "r * v") + "  return r;\n}\n");
  return name;
}

// 1.0 * v^k: the chain, or repeated squaring where the library's power
// (of |n| > 64) squares.
std::string one_pow(int k, bool by_squaring, std::string& defs) {
  return by_squaring ? squaring("bc_pow1sq_" + std::to_string(k), k, Rounding::None, defs) : one_chain(k, defs);
}

}  // namespace

std::string pow_call(PowKind kind, int n, const std::string& arg, std::string& defs) {
  // (-kMaxIntPower - 1: the derivative's power of x^-kMaxIntPower.)
  if (n > kMaxIntPower || n < -kMaxIntPower - 1) throw Error(ErrorKind::Internal, "pow_call: |n| past kMaxIntPower");
  const int m = std::abs(n);
  // The forms whose error bounds grow with n take only n <= 64 (their
  // callers decline larger powers).
  if (m > 64 && kind != PowKind::Interval && kind != PowKind::Point && kind != PowKind::Gradient)
    throw Error(ErrorKind::Internal, "pow_call: this form takes |n| <= 64");
  const std::string sn = suffix(n);
  std::ostringstream b;
  std::string name;
  switch (kind) {
    case PowKind::Interval: {  // i_powi
      name = "i_powi_" + sn;
      if (m == 0) {
        b << "vec2 " << name << "(vec2 a) { return vec2(1.0); }\n";
        break;
      }
      const std::string dn = iv_pow(false, m, defs), up = iv_pow(true, m, defs);
      b << "vec2 " << name << "(vec2 a) {\n  vec2 r;\n";
      if (m % 2 == 0)
        b << "  float lo = (a.x <= 0.0 && a.y >= 0.0) ? 0.0 : min(abs(a.x), abs(a.y));\n"
          << "  r = vec2(" << dn << "(lo), " << up << "(max(abs(a.x), abs(a.y))));\n";
      else
        b << "  r.x = a.x >= 0.0 ? " << dn << "(a.x) : -" << up << "(-a.x);\n"
          << "  r.y = a.y >= 0.0 ? " << up << "(a.y) : -" << dn << "(-a.y);\n";
      b << (n < 0 ? "  return i_div(vec2(1.0), r);\n}\n" : "  return r;\n}\n");
      break;
    }
    case PowKind::Deferred: {  // u_powi
      if (n < 1) throw Error(ErrorKind::Internal, "pow_call: u_powi takes n >= 1");
      name = "u_powi_" + sn;
      const std::string p = chain("u_pow_" + std::to_string(m), m, Rounding::None, defs);
      b << "vec2 " << name << "(vec2 a) {\n";
      if (m % 2 == 1)
        b << "  return vec2(" << p << "(a.x), " << p << "(a.y));\n}\n";
      else
        b << "  float lo = (a.x <= 0.0 && a.y >= 0.0) ? 0.0 : min(abs(a.x), abs(a.y));\n"
          << "  return vec2(" << p << "(lo), " << p << "(max(abs(a.x), abs(a.y))));\n}\n";
      break;
    }
    case PowKind::DeferredP:
      if (n < 1) throw Error(ErrorKind::Internal, "pow_call: u_pow takes n >= 1");
      return chain("u_pow_" + std::to_string(m), m, Rounding::None, defs) + "(" + arg + ")";
    case PowKind::MagPow:
      if (n < 1) throw Error(ErrorKind::Internal, "pow_call: u_mag_pow takes n >= 1");
      name = "u_mag_pow_" + sn;
      b << "float " << name << "(float m) {\n  float r = m;\n" << steps(m - 1, "r * m + IV_MAG_FLOOR") << "  return r;\n}\n";
      break;
    case PowKind::Point: {  // p_powi; p_powi_large for n = 0 and |n| > 64
      name = "p_powi_" + sn;
      if (m == 0) {
        b << "float " << name << "(float a) { return 1.0; }\n";
        break;
      }
      const std::string p = one_pow(m, m > 64, defs);
      b << "float " << name << "(float a) { return " << (n < 0 ? "1.0 / " : "") << p << "(a); }\n";
      break;
    }
    case PowKind::Gradient: {  // g_powi; g_powi_large for n = 0 and |n| > 64
      name = "g_powi_" + sn;
      if (m == 0) {
        b << "vec4 " << name << "(vec4 a) { return vec4(1.0, 0.0, 0.0, 0.0); }\n";
        break;
      }
      const std::string p = one_pow(m - 1, m > 64, defs);
      b << "vec4 " << name << "(vec4 a) {\n  float r = " << p << "(a.x);  // a^(|n|-1)\n";
      if (n > 0)
        b << "  return g_chain(a, r * a.x, float(" << n << ") * r);\n}\n";
      else
        b << "  float p = 1.0 / (r * a.x);  // a^n\n  return g_chain(a, p, float(" << n << ") * p / a.x);\n}\n";
      break;
    }
    case PowKind::Affine: {  // af_powi
      if (n < 0) throw Error(ErrorKind::Internal, "pow_call: af_powi takes n >= 0");
      if (n == 0) return "af_const(1.0, 0.0)";
      if (n == 1) return arg;
      if (n == 2) return "af_sq(" + arg + ")";
      name = "af_powi_" + sn;
      const std::string p1 = one_chain(n - 1, defs), p2 = one_chain(n - 2, defs);
      b << "AF " << name << "(AF a) {\n  const int n = " << n << ";\n"
        << "  float ra = af_l1(a.s), R = ra + a.r, M = abs(a.c) + R, fn = float(n);\n"
        << "  float cn1 = " << p1 << "(a.c), cn = cn1 * a.c, lin = fn * cn1;\n"
        << "  float q = (0.5 * fn * (fn - 1.0)) * " << p2 << "(M) * (R * R) * (1.0 + fn * IV_EPS);\n"
        << "  bool even = (n & 1) == 0;\n"
        << "  float c = even ? cn + 0.5 * q : cn;\n"
        << "  float r = abs(lin) * a.r + (even ? 0.5 * q : q) + ((fn + 2.0) * IV_EPS) * (abs(cn) + abs(lin) * ra + "
           "abs(c)) +\n            fn * IV_MINN;\n"
        << "  return AF(c, lin * a.s, af_up(r));\n}\n";
      break;
    }
  }
  define(defs, name, b.str());
  return name + "(" + arg + ")";
}

}  // namespace beamcast::codegen
