// The one table of knobs (engine/scene/knobs.def): the options structs hold
// its defaults, every way in (scene key, options set in code) goes through
// its range check, and the README's table is the one it generates.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "scene/knobs.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast {
namespace {

// A value in range other than the default.
double other_value(const KnobInfo& k) {
  if (k.type == KnobType::Bool) return k.def != 0.0 ? 0.0 : 1.0;
  return k.def != k.hi ? k.hi : k.lo;
}

// Values just outside the range (none for a bool). `fields`: only those the
// options' fields can hold (no negative value for an integer knob that has
// none in range: its field may be unsigned).
std::vector<double> outside(const KnobInfo& k, bool fields = false) {
  if (k.type == KnobType::Bool) return {};
  const double step = k.type == KnobType::Int ? 1.0 : k.hi;
  std::vector<double> v;
  if (!(fields && k.type == KnobType::Int && k.lo - step < 0.0 && k.lo >= 0.0)) v.push_back(k.lo - step);
  v.push_back(k.hi + step);
  return v;
}

TEST(Knobs, OptionsHoldTheTablesDefaults) {
  const RenderOptions o;
  for (const KnobInfo& k : kKnobs) EXPECT_EQ(knob_value(o, k.knob), k.def) << k.name;
  // The fields keep their names (the table generates them).
  EXPECT_EQ(o.samples, 256u);
  EXPECT_EQ(o.budget, 1u << 14);
  EXPECT_EQ(o.depth_tol, 1.0 / 65536);
  EXPECT_FALSE(o.work_map);
  EXPECT_EQ(o.beam.tile, 16u);
  EXPECT_EQ(o.beam.precision, 1.0f);
  EXPECT_EQ(o.beam.coarse_precision, 0.5f);
  EXPECT_EQ(o.beam.window, 32.0f);
  EXPECT_EQ(o.beam.mean_value_max_side, 4.0f);
  EXPECT_EQ(o.beam.probe_side, 2u);
  EXPECT_EQ(o.beam.probe_steps, 16.0f);
  EXPECT_EQ(o.beam.cast_groups, -1);
}

TEST(Knobs, SetAndReadEveryKnobByItsRow) {
  for (const KnobInfo& k : kKnobs) {
    RenderOptions o;
    const double v = other_value(k);
    ASSERT_NE(v, k.def) << k.name;
    set_knob(o, k.knob, v);
    EXPECT_EQ(knob_value(o, k.knob), v) << k.name;
    for (const KnobInfo& j : kKnobs)
      if (j.knob != k.knob) {
        EXPECT_EQ(knob_value(o, j.knob), j.def) << k.name << " moved " << j.name;
      }
    EXPECT_NO_THROW(validate(o)) << k.name;
  }
}

TEST(Knobs, TheRangeCheckSaysWhatIsWrong) {
  EXPECT_EQ(knob_problem(knob_info(Knob::samples), 0), "must be between 2 and 65536, got 0");
  EXPECT_EQ(knob_problem(knob_info(Knob::tile), 12), "must be a power of two from 1 to 1024, got 12");
  EXPECT_EQ(knob_problem(knob_info(Knob::tile), 2048), "must be a power of two from 1 to 1024, got 2048");
  EXPECT_EQ(knob_problem(knob_info(Knob::precision), 0), "must be between 0.015625 and 64, got 0");
  EXPECT_NE(knob_problem(knob_info(Knob::precision), std::nan("")), "");
  EXPECT_EQ(knob_problem(knob_info(Knob::tile), 1024), "");
  for (const KnobInfo& k : kKnobs) {
    EXPECT_EQ(knob_problem(k, k.lo), "") << k.name;
    EXPECT_EQ(knob_problem(k, k.hi), "") << k.name;
    EXPECT_EQ(knob_problem(k, k.def), "") << k.name;
  }
}

// Options set in code go through the same check as flags and keys, naming the knob.
TEST(Knobs, ValidateRejectsEveryKnobOutOfRange) {
  for (const KnobInfo& k : kKnobs)
    for (double v : outside(k, true)) {
      RenderOptions o;
      set_knob(o, k.knob, v);
      ASSERT_EQ(knob_value(o, k.knob), v) << k.name;
      try {
        validate(o);
        ADD_FAILURE() << k.name << " = " << v << " accepted";
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Usage);
        EXPECT_NE(std::string(e.what()).find(std::string(k.name) + ": must be"), std::string::npos) << e.what();
      }
      if (k.owner == KnobOwner::Beam) {
        EXPECT_THROW(validate(o.beam), Error) << k.name;
      }
    }
}

// Every knob with a key: read from [render], both ends accepted, outside
// them a scene error naming file and key, and carried into the options.
TEST(Knobs, SceneKeysFromTheTable) {
  int keys = 0;
  for (const KnobInfo& k : kKnobs) {
    if (k.key.empty()) continue;
    ++keys;
    const std::string key(k.key);
    auto scene = [&](double v) {
      return parse_scene("[surface]\nf = \"x\"\n[render]\n" + key + " = " + knob_text(k, v) + "\n", "k.toml");
    };
    for (double v : {k.lo, k.hi, other_value(k)}) {
      const Scene s = scene(v);
      EXPECT_EQ(knob_value(render_options(s), k.knob), v) << key << " = " << v;
    }
    for (double v : outside(k)) {
      try {
        scene(v);
        ADD_FAILURE() << key << " = " << v << " accepted";
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::Scene);
        EXPECT_NE(std::string(e.what()).find("k.toml: render." + key + ": must be"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GE(keys, 5);
}

// A flag is its key with - for _, as render --help promises.
TEST(Knobs, FlagsAreTheirKeys) {
  for (const KnobInfo& k : kKnobs) {
    if (k.flag.empty() || k.key.empty()) continue;
    std::string key(k.flag.substr(2));
    for (char& c : key)
      if (c == '-') c = '_';
    EXPECT_EQ(key, k.key) << k.flag;
  }
}

std::string readme_section(const std::string& path) {
  std::ifstream in(path);
  std::string line, section;
  int state = 0;  // 0 before the begin marker, 1 inside, 2 after the end marker
  while (std::getline(in, line)) {
    if (state == 0 && line == "<!-- knobs:begin -->") state = 1;
    else if (state == 1 && line == "<!-- knobs:end -->") state = 2;
    else if (state == 1) section += line + "\n";
  }
  return state == 2 ? section : "(markers <!-- knobs:begin --> ... <!-- knobs:end --> not found)";
}

// The README's table of knobs is the table's. To regenerate it after a change
// to scene/knobs.def, replace the lines between the markers with the output of
// `beamcast render --help-knobs-markdown`.
TEST(Knobs, ReadmeTableIsGenerated) {
  EXPECT_EQ(readme_section(std::string(BC_SOURCE_DIR) + "/README.md"), knobs_markdown())
      << "README.md's knob table is stale: put `beamcast render --help-knobs-markdown` between its markers";
  const std::string md = knobs_markdown();
  for (const KnobInfo& k : kKnobs)
    if (knob_exposed(k)) {
      EXPECT_NE(md.find("`" + std::string(k.key) + "`"), std::string::npos) << k.name;
    }
}

TEST(Knobs, HelpListsEveryFlag) {
  const std::string help = knobs_help();
  for (const KnobInfo& k : kKnobs)
    if (!k.flag.empty()) {
      EXPECT_NE(help.find(std::string(k.flag) + " " + std::string(k.metavar)), std::string::npos) << k.flag;
    }
  EXPECT_NE(help.find("--depth-tol T"), std::string::npos);
  EXPECT_NE(help.find("default 2^-16"), std::string::npos) << help;
}

}  // namespace
}  // namespace beamcast
