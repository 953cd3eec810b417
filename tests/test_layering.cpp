// The engine's layering, kept by a test: every `#include "..."` under engine/
// is read from the sources and checked against the rule below. A file may
// include its own layer and any lower rank; layers of one rank are
// independent of each other. app/, viewer/ and tests/ sit above the engine
// and may include anything. A new folder under engine/ fails here until it
// is given a rank, so the rule is decided, not drifted into.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Lowest first: util; ops (the op table); interval (interval arithmetic on
// the ops, used by the parser's constant folding, codegen and the CPU
// reference); expr (the parser and the DAG); codegen, vk, image and scene
// (independent of each other); pass (a kernel from generated code and a
// Vulkan pipeline, and the host half of the GPU structs); cpu, eval, render
// and metrics (the users of a pass or of the scene, independent of each other).
const std::map<std::string, int> kRank = {
    {"util", 0},  {"ops", 1},   {"interval", 2}, {"expr", 3},   {"codegen", 4}, {"vk", 4},
    {"image", 4}, {"scene", 4}, {"pass", 5},     {"cpu", 6},    {"eval", 6},    {"render", 6},
    {"metrics", 6},
};

// Includes across the rule that are allowed, each with its reason (none
// now; a new one must say why here).
struct Exception {
  const char* from_layer;
  const char* header;
  const char* why;
};
const std::vector<Exception> kExceptions = {};

// Headers shared by C++ and GLSL: the host-GPU contract, allowed anywhere.
bool is_shared_with_glsl(const std::string& path) {
  return path.rfind("shaders/common/", 0) == 0 && path.size() > 2 && path.compare(path.size() - 2, 2, ".h") == 0;
}

struct Include {
  std::string file;    // relative to the repository, e.g. engine/expr/parser.cpp
  int line;
  std::string target;  // as resolved: relative to engine/ (codegen/glsl.h) or to the root (shaders/...)
  bool in_engine;      // target is under engine/
};

// The layer of a path relative to engine/: its first folder ("" at the top).
std::string layer_of(const std::string& rel) {
  size_t slash = rel.find('/');
  return slash == std::string::npos ? std::string() : rel.substr(0, slash);
}

// Resolves `name` as the compiler does here: beside the including file, then
// under engine/, then under the repository root (both are include paths).
bool resolve(const fs::path& root, const fs::path& file, const std::string& name, Include& inc) {
  const fs::path engine = root / "engine";
  fs::path beside = file.parent_path() / name;
  if (fs::exists(beside)) {
    inc.target = fs::relative(beside, engine).lexically_normal().generic_string();
    inc.in_engine = inc.target.rfind("..", 0) != 0;
    if (!inc.in_engine) inc.target = fs::relative(beside, root).lexically_normal().generic_string();
    return true;
  }
  if (fs::exists(engine / name)) {
    inc.target = fs::path(name).lexically_normal().generic_string();
    inc.in_engine = true;
    return true;
  }
  if (fs::exists(root / name)) {
    inc.target = fs::path(name).lexically_normal().generic_string();
    inc.in_engine = false;
    return true;
  }
  return false;
}

// Every quoted include of every source under `dir`; unresolved names go to
// `unresolved` as "file:line: name".
std::vector<Include> quoted_includes(const fs::path& root, const fs::path& dir, std::vector<std::string>& unresolved) {
  static const std::regex kInclude(R"re(^\s*#\s*include\s*"([^"]+)")re");
  std::vector<Include> out;
  for (const fs::directory_entry& de : fs::recursive_directory_iterator(dir)) {
    if (!de.is_regular_file()) continue;
    const std::string ext = de.path().extension().string();
    if (ext != ".h" && ext != ".cpp" && ext != ".hpp" && ext != ".inc") continue;
    std::ifstream in(de.path());
    std::string text;
    int n = 0;
    const std::string rel = fs::relative(de.path(), root).generic_string();
    while (std::getline(in, text)) {
      ++n;
      std::smatch m;
      if (!std::regex_search(text, m, kInclude)) continue;
      Include inc{rel, n, {}, false};
      if (resolve(root, de.path(), m[1].str(), inc))
        out.push_back(inc);
      else
        unresolved.push_back(rel + ":" + std::to_string(n) + ": " + m[1].str());
    }
  }
  return out;
}

// The violations of the rule among `incs`, one message each.
std::vector<std::string> violations(const std::vector<Include>& incs) {
  std::vector<std::string> bad;
  auto rank_text = [](const std::string& layer) {
    auto it = kRank.find(layer);
    return it == kRank.end() ? std::string("no rank") : "rank " + std::to_string(it->second);
  };
  for (const Include& inc : incs) {
    const std::string from = layer_of(inc.file.substr(std::string("engine/").size()));
    const std::string where = inc.file + ":" + std::to_string(inc.line) + ": ";
    if (!kRank.count(from)) {
      bad.push_back(where + "the layer '" + from + "' has no rank: add it to kRank in tests/test_layering.cpp");
      continue;
    }
    if (!inc.in_engine) {
      if (!is_shared_with_glsl(inc.target))
        bad.push_back(where + from + " includes " + inc.target + ", which is outside engine/ and not a header "
                      "shared with GLSL (shaders/common/*.h)");
      continue;
    }
    const std::string to = layer_of(inc.target);
    if (to == from) continue;
    bool excepted = false;
    for (const Exception& e : kExceptions) excepted |= from == e.from_layer && inc.target == e.header;
    if (excepted) continue;
    auto rf = kRank.find(from), rt = kRank.find(to);
    if (rt != kRank.end() && rt->second < rf->second) continue;
    bad.push_back(where + from + " (" + rank_text(from) + ") includes " + inc.target + " of " +
                  (to.empty() ? std::string("no layer") : to) + " (" + rank_text(to) + "): " +
                  (rt == kRank.end()       ? "that layer has no rank"
                   : rt->second == rf->second ? "layers of one rank are independent"
                                              : "a layer includes only lower ranks"));
  }
  return bad;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += "\n  " + x;
  return s;
}

TEST(Layering, EngineIncludesFollowTheLayers) {
  const fs::path root = BC_SOURCE_DIR;
  std::vector<std::string> unresolved;
  std::vector<Include> incs = quoted_includes(root, root / "engine", unresolved);
  EXPECT_GT(incs.size(), 50u) << "too few includes found under " << (root / "engine").string();
  EXPECT_TRUE(unresolved.empty()) << "includes that name no file:" << joined(unresolved);
  std::vector<std::string> bad = violations(incs);
  EXPECT_TRUE(bad.empty()) << bad.size() << " includes cross the layering:" << joined(bad);
}

// Every named exception is still in use, so a stale one does not linger.
TEST(Layering, EveryExceptionIsUsed) {
  const fs::path root = BC_SOURCE_DIR;
  std::vector<std::string> unresolved;
  std::vector<Include> incs = quoted_includes(root, root / "engine", unresolved);
  for (const Exception& e : kExceptions) {
    bool used = false;
    for (const Include& inc : incs)
      used |= inc.in_engine && inc.target == e.header &&
              layer_of(inc.file.substr(std::string("engine/").size())) == e.from_layer;
    EXPECT_TRUE(used) << e.from_layer << " no longer includes " << e.header << ": drop the exception";
  }
}

// The check itself: includes against the rule are found and named.
TEST(Layering, TheCheckFindsIncludesAgainstTheRule) {
  auto at = [](const char* file, const char* target) { return Include{file, 7, target, true}; };
  const std::vector<Include> good = {at("engine/expr/parser.cpp", "interval/interval.h"),
                                     at("engine/render/renderer.cpp", "scene/camera.h"),
                                     at("engine/codegen/glsl.cpp", "codegen/glsl.h"),
                                     at("engine/eval/device_eval.cpp", "pass/gpu_types.h"),
                                     Include{"engine/pass/gpu_types.h", 4, "shaders/common/types.h", false}};
  EXPECT_TRUE(violations(good).empty()) << joined(violations(good));
  const std::vector<Include> bad = {at("engine/expr/parser.cpp", "cpu/reference.h"),      // upwards
                                    at("engine/vk/context.cpp", "codegen/compiler.h"),    // a peer
                                    at("engine/cpu/reference.h", "render/renderer.h"),    // a peer
                                    at("engine/interval/interval.h", "expr/expr.h"),       // upwards
                                    at("engine/beam/beam.cpp", "util/error.h"),           // a folder without rank
                                    Include{"engine/util/cache.cpp", 3, "app/commands.h", false}};
  std::vector<std::string> v = violations(bad);
  ASSERT_EQ(v.size(), bad.size()) << joined(v);
  EXPECT_EQ(v[0], "engine/expr/parser.cpp:7: expr (rank 3) includes cpu/reference.h of cpu (rank 6): "
                  "a layer includes only lower ranks");
  EXPECT_NE(v[1].find("layers of one rank are independent"), std::string::npos) << v[1];
  EXPECT_NE(v[4].find("'beam' has no rank"), std::string::npos) << v[4];
}

}  // namespace
