// The .vm tape reader (engine/expr/vm.h, docs/spec.md §2 "Models as tapes"):
//  - VmModels: every model of models/ read into a DAG whose point values
//    match an independent line-by-line evaluation of the tape text
//    (tests/tape_oracle.h) at seeded random points, whose interval
//    enclosures hold that value at random points of random boxes, and whose
//    formula text parses back to the same DAG node for node.
//  - VmReader: each op maps onto the op table; each kind of bad tape is a
//    scene error naming the file and the line.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "expr/vm.h"
#include "tests/tape_oracle.h"
#include "util/error.h"

namespace {

using namespace beamcast;
using beamcast::test::TapeOracle;

// Node for node (columns aside: a tape's are lines, a formula's columns).
void expect_same_dag(const Expr& a, const Expr& b, const std::string& what) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size()) << what;
  EXPECT_EQ(a.root, b.root) << what;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const Node &p = a.nodes[i], &q = b.nodes[i];
    const bool same = p.op == q.op && p.a == q.a && p.b == q.b && p.n == q.n && p.lo == q.lo && p.hi == q.hi;
    ASSERT_TRUE(same) << what << ": node " << i << " differs: " << info(p.op).name << " vs " << info(q.op).name;
  }
}

bool close(double got, double want) {
  if (std::isnan(want)) return std::isnan(got);
  return std::fabs(got - want) <= 1e-9 * (1.0 + std::fabs(want));
}

TEST(VmModels, TheRepositoryHoldsTheFiveModels) {
  const auto models = beamcast::test::repository_models();
  EXPECT_GE(models.size(), 5u);
  for (const char* name : {"bear.vm", "colonnade.vm", "prospero.vm", "hi.vm", "quarter.vm"})
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(BC_SOURCE_DIR) / "models" / name)) << name;
}

TEST(VmModels, PointValuesMatchTheTapeReadLineByLine) {
  for (const auto& path : beamcast::test::repository_models()) {
    SCOPED_TRACE(path.string());
    const std::string text = beamcast::test::read_text(path);
    const TapeOracle oracle(text);
    const Tape t = read_tape(text, path.string());
    EXPECT_EQ(static_cast<size_t>(t.instructions), oracle.size());
    std::mt19937_64 rng(1234);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    int defined = 0;
    for (int i = 0; i < 2000; ++i) {
      const double x = u(rng), y = u(rng), z = u(rng);
      const double want = oracle(x, y, z), got = eval_point(t.expr, x, y, z);
      ASSERT_TRUE(close(got, want)) << "at (" << x << ", " << y << ", " << z << "): " << got << " vs " << want;
      defined += !std::isnan(want);
    }
    EXPECT_GT(defined, 1000);  // the comparison is not all NaN
  }
}

TEST(VmModels, IntervalsEncloseTheTapeInsideRandomBoxes) {
  for (const auto& path : beamcast::test::repository_models()) {
    SCOPED_TRACE(path.string());
    const std::string text = beamcast::test::read_text(path);
    const TapeOracle oracle(text);
    const Tape t = read_tape(text, path.string());
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> centre(-1.5, 1.5), exponent(-4.0, 0.0), unit(0.0, 1.0);
    int checked = 0;
    for (int b = 0; b < 60; ++b) {
      Interval box[3];
      for (Interval& i : box) {
        const double c = centre(rng), h = std::pow(10.0, exponent(rng));
        i = {c - h, c + h};
      }
      const Interval r = eval_interval(t.expr, box[0], box[1], box[2]);
      for (int k = 0; k < 20; ++k) {
        double p[3];
        for (int a = 0; a < 3; ++a) p[a] = box[a].lo + unit(rng) * (box[a].hi - box[a].lo);
        const double v = oracle(p[0], p[1], p[2]);
        if (std::isnan(v)) continue;
        const double slack = 1e-9 * (1.0 + std::fabs(v));
        ASSERT_FALSE(r.is_empty()) << "empty over a box where the tape is " << v;
        ASSERT_LE(r.lo, v + slack) << "box " << b << " point " << k;
        ASSERT_GE(r.hi, v - slack) << "box " << b << " point " << k;
        ++checked;
      }
    }
    EXPECT_GT(checked, 500);
  }
}

TEST(VmModels, FormulaTextParsesToTheSameDag) {
  for (const auto& path : beamcast::test::repository_models()) {
    const std::string text = beamcast::test::read_text(path);
    for (const char* prefix : {"_", "__", "_m"}) {
      const Tape t = read_tape(text, path.string(), prefix);
      ASSERT_LE(t.formula().size(), kMaxFormulaLength) << path;
      expect_same_dag(parse(t.formula()), t.expr, path.string() + " with prefix " + prefix);
      EXPECT_EQ(t.expr.formula, t.formula());
    }
  }
}

TEST(VmModels, ConstantsAreInFloatRange) {
  for (const auto& path : beamcast::test::repository_models()) {
    const Tape t = read_tape(beamcast::test::read_text(path), path.string());
    EXPECT_NO_THROW(check_tape_float_constants(t.expr, path.string())) << path;
  }
}

// --- each op ---------------------------------------------------------------

TEST(VmReader, EveryOpMapsOntoTheOpTable) {
  struct Case {
    const char* op;
    Op want;
    int n = 0;
  };
  const Case cases[] = {{"add", Op::Add},   {"sub", Op::Sub},   {"mul", Op::Mul},    {"div", Op::Div},
                        {"min", Op::Min},   {"max", Op::Max},   {"neg", Op::Neg},    {"square", Op::PowI, 2},
                        {"sqrt", Op::Sqrt}, {"abs", Op::Abs},   {"exp", Op::Exp},    {"ln", Op::Log},
                        {"sin", Op::Sin},   {"cos", Op::Cos},   {"tan", Op::Tan},    {"atan", Op::Atan},
                        {"recip", Op::Div}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.op);
    const bool binary = std::string(c.op) == "add" || std::string(c.op) == "sub" || std::string(c.op) == "mul" ||
                        std::string(c.op) == "div" || std::string(c.op) == "min" || std::string(c.op) == "max";
    const std::string text = std::string("a var-x\nb var-z\nr ") + c.op + (binary ? " a b\n" : " a\n");
    const Tape t = read_tape(text, "op.vm");
    const Node& root = t.expr.nodes[t.expr.root];
    EXPECT_EQ(root.op, c.want);
    EXPECT_EQ(root.n, c.n);
    const TapeOracle oracle(text);
    for (double x : {-2.5, -0.5, 0.25, 0.75, 3.0})
      EXPECT_TRUE(close(eval_point(t.expr, x, 0.0, 1.5), oracle(x, 0.0, 1.5))) << "x = " << x;
  }
}

// The one constant node of `e`.
const Node& only_constant(const Expr& e) {
  const Node* c = nullptr;
  for (const Node& n : e.nodes)
    if (n.op == Op::Const) {
      EXPECT_EQ(c, nullptr) << "more than one constant";
      c = &n;
    }
  EXPECT_NE(c, nullptr);
  return *c;
}

TEST(VmReader, ConstantsAreEnclosedAsInFormulas) {
  struct Case {
    const char* tape_constant;
    const char* formula;
  };
  for (const Case& c : {Case{"-0.1", "x + -0.1"}, Case{"+2.5e-1", "x + 0.25"}, Case{"0.1", "x + 0.1"},
                        Case{"1e-30", "x + 1e-30"}, Case{"-7", "x + -7"}, Case{"3.", "x + 3."}}) {
    SCOPED_TRACE(c.tape_constant);
    const Tape t = read_tape(std::string("k const ") + c.tape_constant + "\nx var-x\nr add x k\n", "c.vm");
    const Expr f = parse(c.formula);
    const Node &a = only_constant(t.expr), &b = only_constant(f);
    EXPECT_EQ(a.lo, b.lo);
    EXPECT_EQ(a.hi, b.hi);
  }
  // A decimal that is no double is enclosed by the two doubles around it.
  const Tape t = read_tape("k const 0.1\nx var-x\nr add x k\n", "c.vm");
  const Node& k = only_constant(t.expr);
  EXPECT_EQ(k.hi, std::nextafter(k.lo, 1.0));
}

TEST(VmReader, SharedLinesAreOneNode) {
  // Two lines with the same op and arguments are one node, as in formulas.
  const Tape t = read_tape("x var-x\na square x\nb square x\nr add a b\n", "s.vm");
  expect_same_dag(t.expr, parse("x^2 + x^2"), "x^2 + x^2");
}

TEST(VmReader, CommentsBlankLinesAndCarriageReturns) {
  const Tape t = read_tape("# a comment\r\n\r\n  # indented\r\nx var-x\r\n\r\ny neg x\r\n", "c.vm");
  EXPECT_EQ(t.instructions, 2);
  EXPECT_EQ(eval_point(t.expr, 2.0, 0, 0), -2.0);
}

TEST(VmReader, IdsAreAnyWord) {
  // quarter.vm names its lines x, y, out: a tape's IDs are not formula names.
  const Tape t = read_tape("y var-y\nx var-x\nsin add x y\n0x6000 neg sin\n", "ids.vm");
  EXPECT_EQ(eval_point(t.expr, 1.0, 2.0, 0), -3.0);
  expect_same_dag(parse(t.formula()), t.expr, "ids");
}

TEST(VmReader, LongChainsReadWithoutRecursion) {
  std::string text = "_0 var-x\n";
  for (int i = 1; i <= 200000; ++i) text += "_" + std::to_string(i) + " neg _" + std::to_string(i - 1) + "\n";
  const Tape t = read_tape(text, "chain.vm");
  EXPECT_EQ(t.expr.nodes.size(), 200001u);
  EXPECT_EQ(eval_point(t.expr, 1.5, 0, 0), 1.5);
  const Interval r = eval_interval(t.expr, {1.0, 2.0}, {0, 0}, {0, 0});
  EXPECT_EQ(r.lo, 1.0);
  EXPECT_EQ(r.hi, 2.0);
}

// --- bad tapes -------------------------------------------------------------

struct BadTape {
  std::string text;
  int line;
  std::string says;
};

const std::vector<BadTape>& bad_tapes() {
  static const std::vector<BadTape> cases = {
      {"", 1, "the tape is empty"},
      {"# only a comment\n\n   \n", 1, "the tape is empty"},
      {"_0 var-x\n_1 foo _0\n", 2, "unknown op 'foo' (expected one of var-x"},
      {"_0 var-x\n_1 floor _0\n", 2, "op 'floor' (a fidget op) has no counterpart"},
      {"_0 var-x\n_1 atan2 _0 _0\n", 2, "op 'atan2' (a fidget op)"},
      {"_0 var-x\n_1 ADD _0 _0\n", 2, "unknown op 'ADD'"},
      {"_0\n", 1, "expected an op after the ID '_0'"},
      {"_0 var-x\n_1 add _0 _9\n", 2, "'_9' is not defined"},
      {"_0 var-x\n_1 add _0 _2\n_2 var-y\n", 2, "'_2' is used before its definition (line 3)"},
      {"_0 var-x\n_1 add _1 _0\n", 2, "'_1' is used in its own definition"},
      {"_0 var-x\n_1 var-y\n_0 var-z\n", 3, "'_0' is already defined (line 1)"},
      {"_0 var-x\n_1 add _0\n", 2, "'add' takes 2 arguments, got 1"},
      {"_0 var-x\n_1 add _0 _0 _0\n", 2, "'add' takes 2 arguments, got 3"},
      {"_0 var-x\n_1 neg _0 _0\n", 2, "'neg' takes 1 argument, got 2"},
      {"_0 var-x 1\n", 1, "'var-x' takes 0 arguments, got 1"},
      {"_0 var-x\n_1 const\n", 2, "'const' takes 1 argument, got 0"},
      {"_0 var-x\n_1 const 1 2\n", 2, "'const' takes 1 argument, got 2"},
      {"_0 const 1.2.3\n", 1, "malformed constant '1.2.3'"},
      {"_0 const abc\n", 1, "malformed constant 'abc'"},
      {"_0 const inf\n", 1, "malformed constant 'inf'"},
      {"_0 const nan\n", 1, "malformed constant 'nan'"},
      {"_0 const .e5\n", 1, "malformed constant '.e5'"},
      {"_0 const 1e\n", 1, "malformed constant '1e'"},
      {"_0 const 0x10\n", 1, "malformed constant '0x10'"},
      {"_0 const --1\n", 1, "malformed constant '--1'"},
      {"_0 const -\n", 1, "malformed constant '-'"},
      {"_0 var-x\n_1 const 1e999\n", 2, "constant '1e999' is out of range"},
      {"_0 var-x\n_1 const -1\n_2 sqrt _1\n_3 add _0 _2\n", 3, "'sqrt': 'sqrt' is undefined for these constant"},
      {"_0 var-x\n_1 const 0\n_2 ln _1\n", 3, "'ln': 'log' is undefined"},
      {"_0 const 1\n_1 const 2\n_2 add _0 _1\n", 3, "the tape's root does not depend on x, y or z"},
      {"x var-x\ny const 0\nr mul x y\nz const 3\n", 4, "does not depend on x, y or z"},
      {"# comment\n\n_0 var-x\n  # indented comment\n_1 bogus _0\n", 5, "unknown op 'bogus'"},
      {"_0 var-x\n_1 \xff\xfe _0\n", 2, "unknown op '?" "?'"},
  };
  return cases;
}

TEST(VmReader, EveryBadTapeIsASceneErrorNamingTheLine) {
  for (const BadTape& c : bad_tapes()) {
    SCOPED_TRACE("tape:\n" + c.text);
    try {
      read_tape(c.text, "bad.vm");
      ADD_FAILURE() << "accepted";
    } catch (const ParseError& e) {
      ADD_FAILURE() << "a ParseError, not a scene error: " << e.what();
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Scene);
      EXPECT_EQ(e.exit_code(), 4);
      const std::string what = e.what(), head = "bad.vm:" + std::to_string(c.line) + ": ";
      EXPECT_EQ(what.rfind(head, 0), 0u) << what;
      EXPECT_NE(what.find(c.says), std::string::npos) << what;
    }
  }
}

TEST(VmReader, ConstantsBeyondFloatNameTheirLine) {
  const Tape t = read_tape("_0 var-x\n_1 const 1e39\n_2 add _0 _1\n", "f.vm");
  EXPECT_NO_THROW(eval_point(t.expr, 0, 0, 0));  // double takes it
  try {
    check_tape_float_constants(t.expr, "f.vm");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Scene);
    EXPECT_EQ(std::string(e.what()).rfind("f.vm:2: the constant 1e+39 is outside float range", 0), 0u) << e.what();
  }
  // A folded constant is blamed on the line that folds it.
  const Tape f = read_tape("_0 var-x\n_1 const 1e30\n_2 mul _1 _1\n_3 add _0 _2\n", "f.vm");
  try {
    check_tape_float_constants(f.expr, "f.vm");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("f.vm:3: ", 0), 0u) << e.what();
  }
}

TEST(VmReader, FilesThatCannotBeRead) {
  auto kind = [](const std::string& path) {
    try {
      read_tape_file(path);
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      return e.kind();
    }
    return ErrorKind::Internal;
  };
  EXPECT_EQ(kind("/nonexistent/model.vm"), ErrorKind::Io);
  EXPECT_EQ(kind(BC_SOURCE_DIR "/models"), ErrorKind::Io);
  EXPECT_EQ(kind("/dev/zero"), ErrorKind::Scene);  // past kMaxTapeBytes
}

}  // namespace
