// Every flag of every command with a bad value, with no value, and next to
// an unknown flag: a usage error (exit 2) whose message names the flag
// (docs/spec.md §7 "Command line"), before any work. Table-driven, from the
// commands' flag lists and the knob table (scene/knobs.def), so a flag added
// without a check shows here. Runs the built binary (tests/cli_fixture.h).
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "scene/knobs.h"

namespace {

namespace fs = std::filesystem;
using beamcast::test::CliOutcome;

const std::string kScenes = std::string(BC_SOURCE_DIR) + "/scenes";

// A command's flags: the arguments every case starts with (what the command
// needs besides the flag), the flags that take a value with a bad value
// each (empty: only an empty value is bad, as for a path), and its switches.
struct Flag {
  std::string name, bad;
};
struct Command {
  std::vector<std::string> base;
  std::vector<Flag> flags;
  std::vector<std::string> switches;
};

std::vector<Command> commands() {
  Command render{{"render"},
                 {{"-o", ""},
                  {"--exr", ""},
                  {"--stats", ""},
                  {"--width", "abc"},
                  {"--height", "0"},
                  {"--bpp", "3"},
                  {"--method", "foo"},
                  {"--expr", ""},
                  {"--widen", "slow"},
                  {"--form", "taylor"},
                  {"--device", "no-such-gpu"}},
                 {"--validate"}};
  for (const beamcast::KnobInfo& k : beamcast::kKnobs)
    if (!k.flag.empty()) render.flags.push_back({std::string(k.flag), k.type == beamcast::KnobType::Bool ? "maybe" : "abc"});
  Command eval{{"eval", "--expr", "x", "--box", "0,1,0,1,0,1"}, {{"--expr", ""}, {"--box", "0,1,2"}, {"--device", "no-such-gpu"}}, {"--cpu", "--validate"}};
  Command reference{{"reference"},
                    {{"-o", ""},
                     {"--rays", "abc"},
                     {"--width", "-1"},
                     {"--height", "1.5"},
                     {"--bpp", "2"},
                     {"--expr", ""},
                     {"--threads", "257"}},
                    {"--no-cache"}};
  Command compare{{"compare", "a.exr", "b.exr"}, {{"--json", ""}, {"--csv", ""}, {"--temporal", ""}}, {}};
  Command bench{{"bench", "--scenes", kScenes},
                {{"--suite", "fastest"},
                 {"--frames", "0"},
                 {"--width", "abc"},
                 {"--out", ""},
                 {"--device", "no-such-gpu"}},
                {}};
  Command bench_suite{{"bench", "--suite", "tiny", "--scenes", kScenes},
                      {{"--sizes", "0"},
                       {"--bpp", "2"},
                       {"--only", "no-such-scene"},
                       {"--frames", "many"},
                       {"--save-images", ""},
                       {"--results-md", ""},
                       {"--charts", ""},
                       {"--reference-limit", "soon"},
                       {"--device", "no-such-gpu"}},
                      {"--no-charts", "--no-cache", "--defaults-only"}};
  Command bench_eval{{"bench-eval"}, {{"--boxes", "0"}, {"--repeat", "x"}, {"--out", ""}, {"--device", "no-such-gpu"}}, {}};
  Command devices{{"devices"}, {}, {}};
  return {render, eval, reference, compare, bench, bench_suite, bench_eval, devices};
}

class CliFlags : public beamcast::test::TempDirTest {
 protected:
  // `args` must fail as a usage error whose message names `flag`, and write nothing.
  void expect_blamed(std::vector<std::string> args, const std::string& flag) {
    std::string line;
    for (const auto& a : args) line += (line.empty() ? "" : " ") + (a.empty() ? std::string("''") : a);
    SCOPED_TRACE(line);
    CliOutcome r = beamcast::test::run_beamcast(dir_, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}});
    EXPECT_EQ(r.code, 2) << r.describe();
    EXPECT_EQ(r.err.rfind("beamcast: ", 0), 0u) << r.describe();
    EXPECT_NE(r.err.find(flag), std::string::npos) << "the message does not name " << flag << "\n" << r.describe();
    EXPECT_EQ(r.out.find("wrote"), std::string::npos) << r.describe();
  }
};

TEST_F(CliFlags, BadValuesNameTheFlag) {
  int n = 0;
  for (const Command& c : commands())
    for (const Flag& f : c.flags) {
      std::vector<std::string> args = c.base;
      args.insert(args.end(), {f.name, f.bad});
      expect_blamed(args, f.name);
      ++n;
    }
  EXPECT_GE(n, 40);
}

TEST_F(CliFlags, EmptyValuesNameTheFlag) {
  for (const Command& c : commands())
    for (const Flag& f : c.flags) {
      std::vector<std::string> args = c.base;
      args.push_back(f.name + "=");
      expect_blamed(args, f.name);
    }
}

TEST_F(CliFlags, MissingValuesNameTheFlag) {
  for (const Command& c : commands())
    for (const Flag& f : c.flags) {
      std::vector<std::string> args = c.base;
      args.push_back(f.name);  // last: no value follows
      expect_blamed(args, f.name);
      // Followed by another of the command's options: a forgotten value.
      std::vector<std::string> forgot = c.base;
      forgot.insert(forgot.end(), {f.name, c.flags.front().name == f.name ? c.flags.back().name : c.flags.front().name, "x"});
      if (c.flags.size() > 1) expect_blamed(forgot, f.name);
    }
}

TEST_F(CliFlags, SwitchesTakeNoValue) {
  for (const Command& c : commands())
    for (const std::string& s : c.switches) {
      std::vector<std::string> args = c.base;
      args.push_back(s + "=1");
      expect_blamed(args, s);
    }
}

TEST_F(CliFlags, UnknownFlagsAreNamed) {
  for (const Command& c : commands()) {
    std::vector<std::string> args = c.base;
    args.push_back("--frobnicate");
    expect_blamed(args, "--frobnicate");
    args.back() = "--frobnicate=3";
    expect_blamed(args, "--frobnicate");
  }
}

}  // namespace
