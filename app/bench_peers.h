// What `beamcast bench --suite models` (app/bench_models.cpp) runs besides
// beamcast: a child process under a time limit with its peak memory, the
// peer renderers of ../shared/peers/ (fidget's CLI, libfive through our
// driver bench/peers/lf_vm.cpp) and the tape a peer reads for a scene.
#pragma once
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "expr/expr.h"

namespace beamcast::app {

struct ChildRun {
  bool started = false, timed_out = false;
  int exit_code = -1;  // -1: ended by a signal, or not started
  double wall_ms = 0;
  double peak_rss_mb = 0;  // the child's own peak resident set (wait4's ru_maxrss)
  std::string output;      // its standard output and error, together
  std::string error;       // why it did not start
};

// Runs argv (argv[0] a path) with `env` added to this process's environment,
// its output to `log_path`; after `limit_s` seconds (0: none) kills its
// process group (it is made a group of its own, so its children go too).
ChildRun run_child(const std::vector<std::string>& argv, const std::vector<std::pair<std::string, std::string>>& env,
                   const std::string& log_path, double limit_s);

// fidget's tape text for `e`, in the ops fidget reads (integer powers as
// squares and products); Error(Usage) naming an op it lacks (a real power).
// For a scene whose surface is a formula over a model: the peers take a file.
std::string expr_to_vm(const Expr& e);

// fidget-cli's "Rendered N× at X ms/frame" (its in-process mean over -N frames).
std::optional<double> fidget_ms_per_frame(const std::string& log);
// lf_vm's "lf_vm: ... median X ms ..." line.
std::optional<double> libfive_median_ms(const std::string& log);

struct Peer {
  std::string name, exe, commit;
  std::string absent;  // why it is not run (empty: it is)
};
// The peers under `dir` (build.sh's PEERS_DIR; empty: none given).
Peer find_fidget(const std::string& dir);
Peer find_libfive(const std::string& dir);

}  // namespace beamcast::app
