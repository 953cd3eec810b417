// lf_vm: times libfive's Heightmap::render on a fidget .vm tape, for
// `beamcast bench --suite models` (app/bench_models.cpp). Not part of the
// build: bench/peers/build_lf_vm.sh compiles it against a libfive built by
// ../shared/peers/build.sh.
//
//   lf_vm TAPE.vm SIZE THREADS RUNS
//
// The view is fidget's default, as the suite's scenes: the box [-1, 1]^3,
// SIZE voxels a side, seen down -z (libfive's heightmap is the largest z
// per column). Prints one line:
//   lf_vm: RUNS runs, median X ms, runs a,b,...; tree T ms; hits H
// where the runs time Heightmap::render alone (the tree is built before).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "libfive/render/discrete/heightmap.hpp"
#include "libfive/render/discrete/voxels.hpp"
#include "libfive/tree/tree.hpp"

using libfive::Tree;
namespace Opcode = libfive::Opcode;

namespace {

// One tape line `ID OP ARG...` into a tree; false on an op libfive lacks here.
bool apply(const std::string& op, const std::vector<Tree>& a, const std::string& constant, Tree& out) {
  static const std::map<std::string, Opcode::Opcode> unary = {
      {"neg", Opcode::OP_NEG}, {"square", Opcode::OP_SQUARE}, {"sqrt", Opcode::OP_SQRT}, {"abs", Opcode::OP_ABS},
      {"exp", Opcode::OP_EXP}, {"ln", Opcode::OP_LOG},        {"sin", Opcode::OP_SIN},   {"cos", Opcode::OP_COS},
      {"tan", Opcode::OP_TAN}, {"atan", Opcode::OP_ATAN},     {"recip", Opcode::OP_RECIP}};
  static const std::map<std::string, Opcode::Opcode> binary = {
      {"add", Opcode::OP_ADD}, {"sub", Opcode::OP_SUB}, {"mul", Opcode::OP_MUL},
      {"div", Opcode::OP_DIV}, {"min", Opcode::OP_MIN}, {"max", Opcode::OP_MAX}};
  if (op == "var-x") out = Tree::X();
  else if (op == "var-y") out = Tree::Y();
  else if (op == "var-z") out = Tree::Z();
  else if (op == "const") out = Tree(std::strtod(constant.c_str(), nullptr));
  else if (unary.count(op) && a.size() == 1) out = Tree::unary(unary.at(op), a[0]);
  else if (binary.count(op) && a.size() == 2) out = Tree::binary(binary.at(op), a[0], a[1]);
  else return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s TAPE.vm SIZE THREADS RUNS\n", argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[2]), threads = std::atoi(argv[3]), runs = std::atoi(argv[4]);
  if (n < 1 || threads < 1 || runs < 1) {
    std::fprintf(stderr, "lf_vm: SIZE, THREADS and RUNS must be positive\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "lf_vm: cannot read %s\n", argv[1]);
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::string, Tree> ids;
  Tree root = Tree::X();
  int lineno = 0;
  for (std::string line; std::getline(in, line);) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string id, op, word;
    ls >> id >> op;
    std::vector<Tree> args;
    std::string constant;
    while (ls >> word) {
      if (op == "const") {
        constant = word;
        continue;
      }
      auto it = ids.find(word);
      if (it == ids.end()) {
        std::fprintf(stderr, "lf_vm: %s:%d: unknown id %s\n", argv[1], lineno, word.c_str());
        return 1;
      }
      args.push_back(it->second);
    }
    Tree t = Tree::X();
    if (!apply(op, args, constant, t)) {
      std::fprintf(stderr, "lf_vm: %s:%d: op %s\n", argv[1], lineno, op.c_str());
      return 1;
    }
    ids.insert_or_assign(id, t);
    root = t;
  }
  const double tree_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  // Voxels rounds each axis up to whole voxels at `res` per unit: step res
  // down until the 2-unit box is exactly n voxels.
  float res = n / 2.0f;
  while (std::ceil(res * 2.0f) > n) res = std::nextafter(res, 0.0f);
  const libfive::Voxels vox({-1, -1, -1}, {1, 1, 1}, res);
  std::atomic_bool abort_flag(false);
  std::vector<double> ms;
  std::unique_ptr<libfive::Heightmap> hm;
  for (int k = 0; k < runs; ++k) {
    const auto a = std::chrono::steady_clock::now();
    hm = libfive::Heightmap::render(root, vox, abort_flag, threads);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  std::vector<double> s = ms;
  std::sort(s.begin(), s.end());
  const double med = s.size() % 2 ? s[s.size() / 2] : 0.5 * (s[s.size() / 2 - 1] + s[s.size() / 2]);
  long hits = 0;
  for (int j = 0; j < hm->depth.rows(); ++j)
    for (int i = 0; i < hm->depth.cols(); ++i) hits += std::isfinite(hm->depth(j, i));
  std::printf("lf_vm: %d runs, median %.3f ms, runs ", runs, med);
  for (size_t k = 0; k < ms.size(); ++k) std::printf("%s%.3f", k ? "," : "", ms[k]);
  std::printf("; tree %.1f ms; voxels %zux%zux%zu; hits %ld\n", tree_ms, vox.pts[0].size(), vox.pts[1].size(),
              vox.pts[2].size(), hits);
  return 0;
}
