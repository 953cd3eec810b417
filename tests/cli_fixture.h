// Runs the built `beamcast` binary as a user would, for the CLI tests: a
// subprocess (fork/exec) in a given folder, stdin from /dev/null, stdout and
// stderr captured separately (stderr is a file, not a terminal, so progress
// bars stay silent), extra environment variables, an optional limit on its
// address space, and an alarm so a hung child fails its test instead of the
// whole suite's timeout.
#pragma once
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace beamcast::test {

inline const char* const kBeamcastBinary = BC_BINARY_DIR "/beamcast";

struct CliOutcome {
  int code = -1;    // exit status, or -1 if the child did not exit normally
  int status = 0;   // as from waitpid
  std::string out, err;
  std::string describe() const {
    return "exit " + std::to_string(code) + "\n--- stdout ---\n" + out + "--- stderr ---\n" + err;
  }
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The CSV as rows of column name -> text.
inline std::vector<std::map<std::string, std::string>> read_csv(const std::filesystem::path& p) {
  std::istringstream in(slurp(p));
  std::vector<std::map<std::string, std::string>> rows;
  std::vector<std::string> header;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (header.empty()) {
      header = cells;
      continue;
    }
    EXPECT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

// `beamcast ARGS...` with the working directory `dir` (which must exist; the
// captured output goes to files there). `address_limit` bytes, if not 0:
// the child's address space (RLIMIT_AS, which binds root too), a way to make
// thread creation fail.
inline CliOutcome run_beamcast(const std::filesystem::path& dir, std::vector<std::string> args,
                               const std::map<std::string, std::string>& env = {}, unsigned timeout_s = 120,
                               rlim_t address_limit = 0) {
  CliOutcome r;
  const std::filesystem::path out = dir / ".stdout.txt", err = dir / ".stderr.txt";
  args.insert(args.begin(), kBeamcastBinary);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  pid_t pid = fork();
  if (pid < 0) return r;
  if (pid == 0) {
    int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int in = open("/dev/null", O_RDONLY);
    if (o < 0 || e < 0 || in < 0 || chdir(dir.c_str()) != 0) _exit(120);
    dup2(in, 0);
    dup2(o, 1);
    dup2(e, 2);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    if (address_limit != 0) {
      rlimit lim{address_limit, address_limit};
      if (setrlimit(RLIMIT_AS, &lim) != 0) _exit(121);
    }
    alarm(timeout_s);  // survives execv
    execv(kBeamcastBinary, argv.data());
    _exit(122);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  r.status = st;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A fixture with a fresh temporary folder per test (`dir_`, named after
// `prefix`), removed after it: the CLI tests' working directory.
class TempDirTest : public ::testing::Test {
 protected:
  explicit TempDirTest(const char* prefix = "beamcast-cli") : prefix_(prefix) {}
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / (prefix_ + "-XXXXXX")).string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace beamcast::test
