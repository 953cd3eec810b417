// Outputs are whole or absent, and caches heal (docs/spec.md §7 "Outputs and
// caches"): util/atomic_file.h under short writes (the write-limit hook, a
// full disk without one), the cache entry format of util/cache.h under every
// truncation and flipped byte, the SPIR-V cache after damage of each kind, and
// the command line's outputs (render, reference, compare, bench) checked
// before the work and replaced all together or not at all.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "codegen/compiler.h"
#include "image/image_io.h"
#include "util/atomic_file.h"
#include "util/cache.h"
#include "util/error.h"
#include "io_error.h"

namespace beamcast {
namespace {

namespace fs = std::filesystem;
using test::slurp;

bool contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

void put(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes; }

// The names in a folder (temporaries included: they start with '.').
std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) out.insert(e.path().filename().string());
  return out;
}

// A fresh folder per test, and the write limit lifted after it.
class Outputs : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "beamcast-outputs-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
  }
  void TearDown() override {
    set_write_limit_for_testing(-1);
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// --- util/atomic_file.h ----------------------------------------------------------

TEST_F(Outputs, WritesTheBytesAndLeavesNoTemporary) {
  const fs::path p = dir_ / "sub" / "a.txt";  // a missing folder is created
  write_file_atomically(p.string(), "first");
  EXPECT_EQ(slurp(p), "first");
  write_file_atomically(p.string(), "second, longer");
  EXPECT_EQ(slurp(p), "second, longer");
  write_file_atomically(p.string(), "");
  EXPECT_EQ(slurp(p), "");
  EXPECT_EQ(names_in(dir_ / "sub"), std::set<std::string>{"a.txt"});
}

TEST_F(Outputs, AShortWriteAtAnyPointKeepsTheOldFile) {
  const fs::path p = dir_ / "a.bin";
  put(p, "the old contents");
  const std::string big(100000, 'x');
  for (int64_t limit : {0, 1, 4095, 4096, 65537, 99999}) {
    SCOPED_TRACE("limit " + std::to_string(limit));
    set_write_limit_for_testing(limit);
    const std::string msg = test::io_error_message([&] { write_file_atomically(p.string(), big); });
    EXPECT_EQ(msg.rfind(p.string() + ": ", 0), 0u) << msg;
    EXPECT_TRUE(contains(msg, std::strerror(ENOSPC))) << msg;
    EXPECT_EQ(slurp(p), "the old contents");
    EXPECT_EQ(names_in(dir_), std::set<std::string>{"a.bin"});
  }
  set_write_limit_for_testing(static_cast<int64_t>(big.size()));  // exactly enough
  write_file_atomically(p.string(), big);
  EXPECT_EQ(slurp(p), big);
}

TEST_F(Outputs, AFailedNewFileLeavesNothing) {
  set_write_limit_for_testing(3);
  test::io_error_message([&] { write_file_atomically((dir_ / "new.txt").string(), "four or more bytes"); });
  EXPECT_TRUE(names_in(dir_).empty());
}

TEST_F(Outputs, ASetIsReplacedWhollyOrNotAtAll) {
  const fs::path a = dir_ / "a.png", b = dir_ / "b.exr", c = dir_ / "out" / "c.json";
  fs::create_directories(c.parent_path());
  put(a, "old a");
  put(b, "old b");
  put(c, "old c");
  // Room for a and b but not c: neither a nor b is replaced.
  set_write_limit_for_testing(2000 + 3000 + 10);
  {
    OutputFiles set;
    set.stage(a.string(), std::string(2000, 'a'));
    set.stage(b.string(), std::string(3000, 'b'));
    const std::string msg = test::io_error_message([&] { set.stage(c.string(), std::string(500, 'c')); });
    EXPECT_EQ(msg.rfind(c.string() + ": ", 0), 0u) << msg;
  }
  EXPECT_EQ(slurp(a), "old a");
  EXPECT_EQ(slurp(b), "old b");
  EXPECT_EQ(slurp(c), "old c");
  EXPECT_EQ(names_in(dir_), (std::set<std::string>{"a.png", "b.exr", "out"}));
  EXPECT_EQ(names_in(c.parent_path()), std::set<std::string>{"c.json"});
  // A set destroyed before its commit replaces nothing either.
  set_write_limit_for_testing(-1);
  {
    OutputFiles set;
    set.stage(a.string(), "new a");
  }
  EXPECT_EQ(slurp(a), "old a");
  EXPECT_EQ(names_in(dir_).size(), 3u);
  OutputFiles set;
  set.stage(a.string(), "new a");
  set.stage(c.string(), "new c");
  set.commit();
  EXPECT_EQ(slurp(a), "new a");
  EXPECT_EQ(slurp(b), "old b");
  EXPECT_EQ(slurp(c), "new c");
  EXPECT_EQ(names_in(dir_).size(), 3u);
}

TEST_F(Outputs, AFullDiskIsSeenWithoutTheHook) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const fs::path a = dir_ / "a.txt";
  put(a, "old");
  // /dev/full is a stream (written in place, never renamed over) whose
  // every write fails with ENOSPC, as a full disk's does.
  OutputFiles set;
  set.stage(a.string(), "new");
  set.stage("/dev/full", "anything");
  const std::string msg = test::io_error_message([&] { set.commit(); });
  EXPECT_EQ(msg.rfind("/dev/full: ", 0), 0u) << msg;
  EXPECT_TRUE(contains(msg, std::strerror(ENOSPC))) << msg;
  EXPECT_EQ(slurp(a), "old");  // streams are written before any rename
}

TEST_F(Outputs, StreamsAreWrittenInPlace) {
  write_file_atomically("/dev/null", "discarded");
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null was replaced";
  // One of our own descriptors, by /dev/fd/N: a pipe here.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  write_file_atomically("/dev/fd/" + std::to_string(fds[1]), "through the pipe");
  char buf[64] = {};
  EXPECT_EQ(::read(fds[0], buf, sizeof buf - 1), 16);
  EXPECT_STREQ(buf, "through the pipe");
  const std::string read_end = "/dev/fd/" + std::to_string(fds[0]);
  EXPECT_TRUE(contains(test::io_error_message([&] { check_output_path(read_end); }), "not open for writing"));
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST_F(Outputs, ALinkIsFollowedAndPermissionsKept) {
  const fs::path real = dir_ / "real.txt", link = dir_ / "link.txt";
  put(real, "old");
  fs::permissions(real, fs::perms::owner_read | fs::perms::owner_write);
  fs::create_symlink(real, link);
  write_file_atomically(link.string(), "new");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(real), "new");
  EXPECT_EQ(fs::status(real).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
}

TEST_F(Outputs, CheckOutputPathNamesWhatIsWrong) {
  const fs::path blocker = dir_ / "blocker";
  put(blocker, "a file where a folder is needed");
  fs::create_directories(dir_ / "folder");
  struct Case {
    std::string path, words;
  };
  const std::vector<Case> bad = {
      {"", "empty"},
      {(dir_ / "folder").string(), "is a folder"},
      {(dir_ / "folder").string() + "/", "names a folder"},
      {(dir_ / "folder" / "..").string(), "names a folder"},
      {(blocker / "a.png").string(), "is not a folder"},
      {(blocker / "deeper" / "a.png").string(), "is not a folder"},
      {"/proc/nope/a.png", "cannot create files in /proc"},
      {(dir_ / std::string(300, 'n')).string(), "longer than 255"},
  };
  for (const Case& c : bad) {
    SCOPED_TRACE(c.path);
    const std::string msg = test::io_error_message([&] { check_output_path(c.path); });
    EXPECT_TRUE(contains(msg, c.words)) << msg;
    if (!c.path.empty()) {
      EXPECT_EQ(msg.rfind(c.path + ": ", 0), 0u) << msg;
    }
  }
  // Good paths; nothing is created by the check.
  for (const fs::path& p : {dir_ / "a.png", dir_ / "new" / "deep" / "a.png", blocker, fs::path("relative.png")})
    EXPECT_NO_THROW(check_output_path(p.string())) << p;
  EXPECT_EQ(names_in(dir_), (std::set<std::string>{"blocker", "folder"}));
  EXPECT_FALSE(fs::exists("relative.png"));
  if (::geteuid() != 0) {  // permissions do not bind root
    fs::permissions(blocker, fs::perms::owner_read);
    EXPECT_TRUE(contains(test::io_error_message([&] { check_output_path(blocker.string()); }), "not writable"));
    fs::permissions(dir_ / "folder", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_TRUE(contains(test::io_error_message([&] { check_output_path((dir_ / "folder" / "a.png").string()); }),
                         "cannot create files in"));
  }
}

// --- cache entries (util/cache.h) ---------------------------------------------------

TEST(CacheEntry, RoundTripAndAnotherKey) {
  const std::string entry = encode_cache_entry("the key", std::string("pay\0load", 8));
  CacheEntry e = decode_cache_entry(entry, "the key");
  EXPECT_EQ(e.status, CacheStatus::Hit);
  EXPECT_EQ(e.payload, std::string("pay\0load", 8));
  EXPECT_EQ(decode_cache_entry(entry, "the kez").status, CacheStatus::OtherKey);
  EXPECT_EQ(decode_cache_entry(encode_cache_entry("", ""), "").status, CacheStatus::Hit);
}

TEST(CacheEntry, EveryTruncationEveryFlippedByteAndEveryExtensionIsDamaged) {
  const std::string entry = encode_cache_entry("key text", "some payload bytes");
  for (size_t n = 0; n < entry.size(); ++n)
    EXPECT_EQ(decode_cache_entry(entry.substr(0, n), "key text").status, CacheStatus::Damaged) << "cut at " << n;
  for (size_t i = 0; i < entry.size(); ++i)
    for (unsigned char bit : {0x01, 0x80}) {
      std::string d = entry;
      d[i] = static_cast<char>(d[i] ^ bit);
      EXPECT_EQ(decode_cache_entry(d, "key text").status, CacheStatus::Damaged) << "byte " << i;
    }
  EXPECT_EQ(decode_cache_entry(entry + "x", "key text").status, CacheStatus::Damaged);
  // A length that claims more than the file holds is refused, not allocated.
  std::string huge = entry;
  huge[8 + 7] = static_cast<char>(0x7f);
  EXPECT_EQ(decode_cache_entry(huge, "key text").status, CacheStatus::Damaged);
}

// Ways to damage a cache entry on disk. Each must read as Damaged (never an
// error, a hang or a crash) and be replaced by the next write.
std::map<std::string, std::function<void(const fs::path&)>> damages() {
  auto bytes_of = [](const fs::path& p) { return slurp(p); };
  return {
      {"truncated to half", [=](const fs::path& p) { fs::resize_file(p, fs::file_size(p) / 2 / 4 * 4); }},
      {"truncated by 4 bytes", [=](const fs::path& p) { fs::resize_file(p, fs::file_size(p) - 4); }},
      {"zero length", [=](const fs::path& p) { fs::resize_file(p, 0); }},
      {"a flipped byte", [=](const fs::path& p) {
         std::string b = bytes_of(p);
         b[b.size() / 2] = static_cast<char>(b[b.size() / 2] ^ 0x10);
         put(p, b);
       }},
      {"garbage", [=](const fs::path& p) { put(p, "garbage!"); }},
      {"a folder in its place", [=](const fs::path& p) {
         fs::remove(p);
         fs::create_directories(p / "inside");
       }},
      {"a pipe in its place", [=](const fs::path& p) {
         fs::remove(p);
         ASSERT_EQ(::mkfifo(p.c_str(), 0644), 0) << std::strerror(errno);
       }},
      {"unreadable", [=](const fs::path& p) {  // as root still readable, and then garbage
         put(p, "garbage that cannot be read");
         fs::permissions(p, fs::perms::none);
       }},
  };
}

TEST_F(Outputs, CacheEntriesOnDiskHeal) {
  const fs::path p = dir_ / "e" / "0123.entry";
  EXPECT_EQ(read_cache_entry(p.string(), "k").status, CacheStatus::Missing);
  for (const auto& [what, damage] : damages()) {
    SCOPED_TRACE(what);
    ASSERT_TRUE(write_cache_entry(p.string(), "k", std::string(1000, 'p')));
    ASSERT_EQ(read_cache_entry(p.string(), "k").status, CacheStatus::Hit);
    damage(p);
    EXPECT_EQ(read_cache_entry(p.string(), "k").status, CacheStatus::Damaged);
    EXPECT_TRUE(write_cache_entry(p.string(), "k", std::string(1000, 'q')));
    const CacheEntry e = read_cache_entry(p.string(), "k");
    EXPECT_EQ(e.status, CacheStatus::Hit);
    EXPECT_EQ(e.payload, std::string(1000, 'q'));
    EXPECT_EQ(names_in(p.parent_path()), std::set<std::string>{"0123.entry"});
  }
  // A write that fails (a full disk) keeps the old entry and leaves no temporary.
  set_write_limit_for_testing(100);
  EXPECT_FALSE(write_cache_entry(p.string(), "k", std::string(1000, 'r')));
  EXPECT_EQ(read_cache_entry(p.string(), "k").payload, std::string(1000, 'q'));
  EXPECT_EQ(names_in(p.parent_path()), std::set<std::string>{"0123.entry"});
}

// --- the SPIR-V cache (codegen/compiler.cpp) ------------------------------------------

class SpirvCache : public Outputs {
 protected:
  void SetUp() override {
    Outputs::SetUp();
    const char* old = std::getenv("BEAMCAST_CACHE_DIR");
    had_ = old != nullptr;
    if (old) old_ = old;
    setenv("BEAMCAST_CACHE_DIR", dir_.c_str(), 1);
  }
  void TearDown() override {
    if (had_) setenv("BEAMCAST_CACHE_DIR", old_.c_str(), 1);
    else unsetenv("BEAMCAST_CACHE_DIR");
    Outputs::TearDown();
  }
  std::vector<fs::path> entries() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_ / "spirv")) out.push_back(e.path());
    return out;
  }
  bool had_ = false;
  std::string old_;
};

const char* const kShader =
    "#version 450\nlayout(local_size_x = 1) in;\nlayout(std430, binding = 0) buffer B { float v[]; };\n"
    "void main() { v[gl_GlobalInvocationID.x] = sqrt(v[gl_GlobalInvocationID.x]); }\n";

TEST_F(SpirvCache, ADamagedEntryIsRecompiledAndRepaired) {
  const CompileResult first = compile_compute(kShader, "t.comp");
  ASSERT_FALSE(first.from_cache);
  ASSERT_EQ(entries().size(), 1u);
  const fs::path entry = entries()[0];
  EXPECT_EQ(entry.extension(), ".entry");
  ASSERT_TRUE(compile_compute(kShader, "t.comp").from_cache);
  for (const auto& [what, damage] : damages()) {
    SCOPED_TRACE(what);
    damage(entry);
    const CompileResult again = compile_compute(kShader, "t.comp");
    EXPECT_FALSE(again.from_cache);
    EXPECT_EQ(again.spirv, first.spirv);
    const CompileResult healed = compile_compute(kShader, "t.comp");
    EXPECT_TRUE(healed.from_cache);
    EXPECT_EQ(healed.spirv, first.spirv);
    EXPECT_EQ(entries(), std::vector<fs::path>{entry});
  }
}

TEST_F(SpirvCache, AFailedCacheWriteIsNotAnError) {
  set_write_limit_for_testing(10);
  const CompileResult a = compile_compute(kShader, "t.comp");
  EXPECT_FALSE(a.from_cache);
  EXPECT_TRUE(entries().empty());  // no temporary, no partial entry
  set_write_limit_for_testing(-1);
  EXPECT_FALSE(compile_compute(kShader, "t.comp").from_cache);
  EXPECT_TRUE(compile_compute(kShader, "t.comp").from_cache);
}

// --- the command line ---------------------------------------------------------------

class CliOutputs : public Outputs {
 protected:
  test::CliOutcome run(std::vector<std::string> args, std::map<std::string, std::string> env = {}) {
    env.emplace("BEAMCAST_CACHE_DIR", (dir_ / "cache").string());
    return test::run_beamcast(dir_, std::move(args), env);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // The folder without the fixture's captured output and the cache.
  std::set<std::string> outputs() const {
    std::set<std::string> s = names_in(dir_);
    for (const char* n : {".stdout.txt", ".stderr.txt", "cache"}) s.erase(n);
    return s;
  }
  static void expect_io_error(const test::CliOutcome& r, const std::string& path) {
    EXPECT_EQ(r.code, 5) << r.describe();
    EXPECT_EQ(r.err.rfind("beamcast: ", 0), 0u) << r.describe();
    EXPECT_TRUE(contains(r.err, path)) << "the message does not name " << path << "\n" << r.describe();
    EXPECT_FALSE(contains(r.out, "wrote")) << r.describe();
  }
};

std::vector<std::string> render_args(int side, const std::vector<std::string>& outs) {
  std::vector<std::string> a = {"render", "--width", std::to_string(side), "--height", std::to_string(side),
                                "--validate"};
  a.insert(a.end(), outs.begin(), outs.end());
  return a;
}

TEST_F(CliOutputs, AShortWriteOfAnyRenderOutputReplacesNone) {
  const std::string png = path("a.png"), exr = path("a.exr"), json = path("a.json");
  const std::vector<std::string> outs = {"-o", png, "--exr", exr, "--stats", json};
  ASSERT_EQ(run(render_args(16, outs)).code, 0);
  const std::string old_png = slurp(png), old_exr = slurp(exr), old_json = slurp(json);
  // The new outputs' sizes, from a run elsewhere that also fills the caches
  // (so that the runs below write only the outputs).
  fs::create_directories(dir_ / "sizes");
  ASSERT_EQ(run(render_args(24, {"-o", path("sizes/a.png"), "--exr", path("sizes/a.exr"), "--stats",
                                 path("sizes/a.json")}))
                .code,
            0);
  const auto png_size = static_cast<int64_t>(fs::file_size(dir_ / "sizes" / "a.png"));
  const auto exr_size = static_cast<int64_t>(fs::file_size(dir_ / "sizes" / "a.exr"));
  fs::remove_all(dir_ / "sizes");
  const std::set<std::string> before = outputs();

  struct Case {
    int64_t limit;
    std::string fails;
  };
  for (const Case& c : {Case{0, png}, Case{png_size / 2, png}, Case{png_size + 10, exr},
                        Case{png_size + exr_size - 1, exr}, Case{png_size + exr_size + 5, json}}) {
    SCOPED_TRACE("limit " + std::to_string(c.limit));
    const test::CliOutcome r = run(render_args(24, outs), {{"BEAMCAST_TEST_WRITE_LIMIT", std::to_string(c.limit)}});
    expect_io_error(r, c.fails);
    EXPECT_TRUE(contains(r.err, std::strerror(ENOSPC))) << r.describe();
    EXPECT_TRUE(slurp(png) == old_png) << "the PNG changed";
    EXPECT_TRUE(slurp(exr) == old_exr) << "the EXR changed";
    EXPECT_TRUE(slurp(json) == old_json) << "the statistics changed";
    EXPECT_EQ(outputs(), before);  // no temporaries left behind
  }
  // With room for all three, all three are replaced.
  const test::CliOutcome ok = run(render_args(24, outs), {{"BEAMCAST_TEST_WRITE_LIMIT", "100000000"}});
  ASSERT_EQ(ok.code, 0) << ok.describe();
  EXPECT_FALSE(slurp(png) == old_png);
  EXPECT_FALSE(slurp(exr) == old_exr);
  EXPECT_FALSE(slurp(json) == old_json);
}

TEST_F(CliOutputs, EveryRenderOutputIsCheckedBeforeTheRender) {
  put(dir_ / "blocker", "a file");
  fs::create_directories(dir_ / "folder");
  const std::string png = path("new.png");
  struct Case {
    std::vector<std::string> outs;
    std::string named;
  };
  const std::vector<Case> cases = {
      {{"-o", png, "--stats", "/proc/nope/s.json"}, "/proc/nope/s.json"},
      {{"-o", png, "--exr", path("folder")}, path("folder")},
      {{"-o", png, "--exr", path("blocker/a.exr")}, path("blocker/a.exr")},
      {{"-o", path("folder") + "/"}, path("folder") + "/"},
      {{"-o", path("a.exr"), "--stats", path("blocker/x/s.json")}, path("blocker/x/s.json")},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.named);
    expect_io_error(run(render_args(16, c.outs)), c.named);
    // Nothing rendered, so nothing written: not even the outputs that could be.
    EXPECT_EQ(outputs(), (std::set<std::string>{"blocker", "folder"}));
  }
  const test::CliOutcome same = run(render_args(16, {"-o", path("x.png"), "--stats", "./x.png"}));
  EXPECT_EQ(same.code, 2) << same.describe();
  EXPECT_TRUE(contains(same.err, "same file")) << same.describe();
  const test::CliOutcome discard = run(render_args(16, {"-o", path("x.png"), "--exr", "/dev/null", "--stats", "/dev/null"}));
  EXPECT_EQ(discard.code, 0) << discard.describe();
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST_F(CliOutputs, StatsToStdoutFollowTheRedirection) {
  const test::CliOutcome r = run(render_args(16, {"-o", path("a.png"), "--stats", "/dev/stdout"}));
  ASSERT_EQ(r.code, 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "\"device_ms\"")) << r.describe();
  EXPECT_TRUE(contains(r.out, "wrote")) << r.describe();
  EXPECT_EQ(r.out.rfind("{", 0), 0u) << "the statistics come first, then the summary\n" << r.describe();
}

// The crash of the issue: entries cut at a multiple of 4 passed the old
// checks and handed the driver half a module.
TEST_F(CliOutputs, ARenderAfterTheSpirvCacheWasDamagedSucceedsAndRepairsIt) {
  ASSERT_EQ(run(render_args(16, {"-o", path("a.png")})).code, 0);
  const auto all = damages();  // a few kinds: SpirvCache above tries them all
  for (const char* what : {"truncated to half", "a flipped byte", "a folder in its place"}) {
    SCOPED_TRACE(what);
    const auto& damage = all.at(what);
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(dir_ / "cache" / "spirv")) entries.push_back(e.path());
    ASSERT_FALSE(entries.empty());
    for (const fs::path& e : entries) damage(e);
    const test::CliOutcome r = run(render_args(16, {"-o", path("a.png")}));
    ASSERT_EQ(r.code, 0) << r.describe();
    EXPECT_FALSE(contains(r.out, "SPIR-V from cache")) << r.describe();
    const test::CliOutcome healed = run(render_args(16, {"-o", path("a.png")}));
    ASSERT_EQ(healed.code, 0) << healed.describe();
    EXPECT_TRUE(contains(healed.out, "SPIR-V from cache")) << healed.describe();
  }
}

// The device's pipeline cache (vk/context.cpp) is an entry of the same
// format: a folder in its place was an internal error on every run.
TEST_F(CliOutputs, ARenderAfterThePipelineCacheWasDamagedSucceedsAndRepairsIt) {
  ASSERT_EQ(run(render_args(16, {"-o", path("a.png")})).code, 0);
  std::vector<fs::path> caches;
  for (const auto& e : fs::directory_iterator(dir_ / "cache"))
    if (e.path().filename().string().rfind("pipelines-", 0) == 0) caches.push_back(e.path());
  ASSERT_EQ(caches.size(), 1u);
  const auto all = damages();
  for (const char* what : {"a flipped byte", "a folder in its place", "a pipe in its place"}) {
    SCOPED_TRACE(what);
    all.at(what)(caches[0]);
    const test::CliOutcome r = run(render_args(16, {"-o", path("a.png")}));
    ASSERT_EQ(r.code, 0) << r.describe();
    EXPECT_TRUE(fs::is_regular_file(caches[0]));
    EXPECT_EQ(read_cache_entry(caches[0].string(), "").status, CacheStatus::OtherKey);  // whole again
  }
}

const std::string kSphere = std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml";

std::vector<std::string> reference_args(const std::string& out) {
  return {"reference", kSphere, "--width", "12", "--height", "12", "--rays", "2", "-o", out};
}

TEST_F(CliOutputs, ReferenceChecksItsOutputFirstAndKeepsTheOldOneOnAShortWrite) {
  const test::CliOutcome bad = run(reference_args("/proc/nope/r.exr"));
  expect_io_error(bad, "/proc/nope/r.exr");
  EXPECT_TRUE(names_in(dir_ / "cache" / "reference").empty()) << "the reference was computed before the check";

  const std::string ref = path("r.exr");
  ASSERT_EQ(run(reference_args(ref)).code, 0);
  const Frame computed = read_exr(ref);
  put(ref, "an old file");  // the cache answers the next run: only the output is written
  const std::set<std::string> before = outputs();
  for (const char* limit : {"0", "100"}) {
    expect_io_error(run(reference_args(ref), {{"BEAMCAST_TEST_WRITE_LIMIT", limit}}), ref);
    EXPECT_EQ(slurp(ref), "an old file");
    EXPECT_EQ(outputs(), before);
  }
  ASSERT_EQ(run(reference_args(ref)).code, 0);
  const Frame again = read_exr(ref);  // the same frame, from the cache
  EXPECT_TRUE(again.rgba == computed.rgba && again.depth == computed.depth && again.normal == computed.normal);
}

TEST_F(CliOutputs, CompareWritesItsJsonAndCsvTogether) {
  const std::string ref = path("r.exr"), json = path("m.json"), csv = path("m.csv");
  ASSERT_EQ(run(reference_args(ref)).code, 0);
  put(dir_ / "blocker", "a file");
  expect_io_error(run({"compare", ref, ref, "--json", json, "--csv", path("blocker/m.csv")}), path("blocker/m.csv"));
  EXPECT_FALSE(fs::exists(json));
  ASSERT_EQ(run({"compare", ref, ref, "--json", json, "--csv", csv}).code, 0);
  const auto json_size = static_cast<int64_t>(fs::file_size(json)), csv_size = static_cast<int64_t>(fs::file_size(csv));
  put(json, "old json");
  put(csv, "old csv");
  const std::set<std::string> before = outputs();
  // Room for the JSON, not the CSV: neither is replaced.
  const test::CliOutcome r = run({"compare", ref, ref, "--json", json, "--csv", csv},
                                 {{"BEAMCAST_TEST_WRITE_LIMIT", std::to_string(json_size + csv_size / 2)}});
  expect_io_error(r, csv);
  EXPECT_EQ(slurp(json), "old json");
  EXPECT_EQ(slurp(csv), "old csv");
  EXPECT_EQ(outputs(), before);
  ASSERT_EQ(run({"compare", ref, ref, "--json", json, "--csv", csv}).code, 0);
  EXPECT_TRUE(contains(slurp(json), "coverage_error"));
  EXPECT_TRUE(contains(slurp(csv), "coverage_error"));
}

TEST_F(CliOutputs, BenchmarksCheckTheirOutputsBeforeMeasuring) {
  expect_io_error(run({"bench-eval", "--boxes", "64", "--repeat", "1", "--out", "/proc/nope/e.json"}),
                  "/proc/nope/e.json");
  put(dir_ / "blocker", "a file");
  expect_io_error(run({"bench", "--suite", "tiny", "--scenes", std::string(BC_SOURCE_DIR) + "/scenes", "--out",
                       path("blocker")}),
                  path("blocker"));
  expect_io_error(run({"bench", "--suite", "tiny", "--scenes", std::string(BC_SOURCE_DIR) + "/scenes", "--out",
                       path("ok"), "--results-md", "/proc/nope/r.md"}),
                  "/proc/nope/r.md");
  EXPECT_FALSE(fs::exists(dir_ / "ok"));
  expect_io_error(run({"bench", "--suite", "methods", "--scenes", std::string(BC_SOURCE_DIR) + "/scenes", "--out",
                       path("blocker")}),
                  path("blocker"));
}

}  // namespace
}  // namespace beamcast
