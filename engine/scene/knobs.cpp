// The knobs' range check and their text for --help and the README
// (scene/knobs.h).
#include "scene/knobs.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "util/error.h"

namespace beamcast {

Method method_by_name(const std::string& name) {
  if (name == "beam") return Method::Beam;
  if (name == "ray") return Method::Ray;
  if (name == "sample") return Method::Sample;
  if (name == "analytic") return Method::Analytic;
  throw Error(ErrorKind::Usage, "unknown method '" + name + "' (known: beam, ray, sample, analytic)");
}

const char* method_name(Method m) {
  switch (m) {
    case Method::Beam: return "beam";
    case Method::Ray: return "ray";
    case Method::Sample: return "sample";
    case Method::Analytic: return "analytic";
  }
  return "?";
}

namespace {

std::string shortest(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// 2^p as people write it: 2⁻¹⁶ in Markdown, 2^-16 in a terminal.
std::string power_of_two(int p, bool markdown) {
  if (!markdown) return "2^" + std::to_string(p);
  static const char* const kDigit[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string s = "2";
  if (p < 0) s += "⁻";
  for (char c : std::to_string(std::abs(p))) s += kDigit[c - '0'];
  return s;
}

// A default or a range end for people to read: integers up to 2^16 and
// halves in decimal, 1/4 to 1/64 as fractions, other powers of two as
// powers, anything else the shortest decimal that reads back the same.
std::string readable(const KnobInfo& k, double v, bool markdown) {
  if (k.type == KnobType::Bool) return v != 0.0 ? "true" : "false";
  int e = 0;
  if (v > 0.0 && std::frexp(v, &e) == 0.5) {
    const int p = e - 1;  // v = 2^p
    if (p > 16 || p < -6) return power_of_two(p, markdown);
    if (p < -1) return "1/" + std::to_string(1 << -p);
  }
  return knob_text(k, v);
}

std::string readable_range(const KnobInfo& k, bool markdown) {
  const std::string lo = readable(k, k.lo, markdown), hi = readable(k, k.hi, markdown);
  const std::string range = markdown ? lo + " – " + hi : lo + ".." + hi;
  return k.rule == KnobRule::Pow2 ? "power of two, " + range : range;
}

std::string what(const KnobInfo& k) { return knob_methods(k) + ": " + std::string(k.help); }

}  // namespace

std::string knob_text(const KnobInfo& k, double v) {
  if (k.type == KnobType::Bool) return v != 0.0 ? "true" : "false";
  if (k.type == KnobType::Int && v == std::trunc(v) && std::fabs(v) < 9.2e18)
    return std::to_string(static_cast<long long>(v));
  return shortest(v);
}

std::string knob_problem(const KnobInfo& k, double v) {
  if (knob_in_range(k, v)) return "";
  const std::string lo = knob_text(k, k.lo), hi = knob_text(k, k.hi), got = ", got " + knob_text(k, v);
  if (k.rule == KnobRule::Pow2) return "must be a power of two from " + lo + " to " + hi + got;
  return "must be between " + lo + " and " + hi + got;
}

std::string knob_methods(const KnobInfo& k) {
  std::string s;
  for (Method m : {Method::Beam, Method::Ray, Method::Sample, Method::Analytic})
    if (k.methods & (1u << static_cast<int>(m))) s += (s.empty() ? "" : ", ") + std::string(method_name(m));
  return s;
}

std::string knobs_help() {
  size_t width = 0;
  for (const KnobInfo& k : kKnobs) width = std::max(width, k.flag.size() + 1 + k.metavar.size());
  std::string s;
  for (const KnobInfo& k : kKnobs) {
    if (k.flag.empty()) continue;
    std::string name = std::string(k.flag) + " " + std::string(k.metavar);
    name.resize(std::max(width + 2, size_t{17}), ' ');
    s += "  " + name + what(k) + " (" + readable_range(k, false) + ", default " + readable(k, k.def, false) + ")\n";
  }
  return s;
}

std::string knobs_markdown() {
  std::string s =
      "| flag | `[render]` key | methods | default | range |\n"
      "|---|---|---|---|---|\n";
  auto code = [](std::string_view v) { return v.empty() ? std::string("none") : "`" + std::string(v) + "`"; };
  for (const KnobInfo& k : kKnobs) {
    if (!knob_exposed(k)) continue;
    const std::string flag = k.flag.empty() ? "" : std::string(k.flag) + " " + std::string(k.metavar);
    s += "| " + code(flag) + " | " + code(k.key) + " | " + what(k) + " | " + readable(k, k.def, true) + " | " +
         readable_range(k, true) + " |\n";
  }
  return s;
}

}  // namespace beamcast
