// A small command-line reader (positional arguments and --flags with values),
// and the command lines of render, eval and reference parsed into what each
// command needs without doing any of its work, so that a test or the fuzzer
// (fuzz/fuzz_cli.cpp) can run them alone. Every problem is a usage error
// (ErrorKind::Usage, exit 2) that names its flag.
#pragma once
#include <array>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace beamcast::app {

class Args {
 public:
  // `flags`: options that take a value; `switches`: options that don't.
  Args(int argc, char** argv, int first, const std::set<std::string>& flags, const std::set<std::string>& switches);
  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> get(const std::string& flag) const;
  // The same flags with other positional arguments (one scene of a batch).
  Args with_positional(std::vector<std::string> positional) const {
    Args a = *this;
    a.positional_ = std::move(positional);
    return a;
  }
  bool has(const std::string& sw) const { return switches_.count(sw) > 0; }
  // The flag's value as an int from lo to hi, or `fallback` when the flag is absent.
  int get_int(const std::string& flag, int fallback, int lo = -2147483647, int hi = 2147483647) const;
  // The flag's value as a finite number, or `fallback` when the flag is absent.
  double get_number(const std::string& flag, double fallback) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> switches_;
};

// Outputs (flag, path) that name one regular file with another output or
// with an input (what, path): a usage error naming both, before any work
// (the last written would be all that is left of them, or an input would
// be replaced).
void check_distinct_files(const std::vector<std::pair<std::string, std::string>>& outputs,
                          const std::vector<std::pair<std::string, std::string>>& inputs);

// `text` as a finite double, all of it (no leading blanks, no trailing junk);
// otherwise a usage error naming `what`.
double parse_number(const std::string& text, const std::string& what);

// How a scene file named on the command line is read: load_scene, or a
// stand-in that touches no file (the fuzzer).
using SceneLoader = std::function<Scene(const std::string& path)>;

// The scene a command works on: the positional scene file (or the built-in
// default) with --expr or --model (exclusive; read with `read_model`),
// --width, --height and --bpp applied. A bad override is blamed on its flag,
// not on the file. `command` names the command in messages.
Scene scene_from_args(const Args& a, const char* command, const SceneLoader& load = load_scene,
                      const TapeReader& read_model = read_tape_file);

// `beamcast render ...`: the flags, the scene with every flag applied and
// checked (validate_scene), and the evaluator's choices. Several scenes, or a
// folder, make a batch (docs/spec.md §2 "Command line"): then `scene` is
// unset and `batch` lists the scene files in order, each read with
// render_scene when its turn comes (a bad scene fails alone).
struct RenderCommandLine {
  Args args;
  enum class Help { None, Usage, KnobsMarkdown } help = Help::None;
  Scene scene;  // unset when help is asked for, or for a batch
  bool widen_exact = false;
  bool affine = true;
  std::vector<std::string> batch;  // a batch's scene files; empty for one scene
};
RenderCommandLine parse_render_command_line(int argc, char** argv, const SceneLoader& load = load_scene,
                                            const TapeReader& read_model = read_tape_file);
// One scene of `render`: the positional scene file of `a` (or the default)
// with render's flags applied and checked.
Scene render_scene(const Args& a, const SceneLoader& load = load_scene, const TapeReader& read_model = read_tape_file);
// A batch's scene files: each argument a scene file or a folder (its *.toml
// files, not its subfolders, in name order). Usage errors: an empty folder,
// or two scenes of one name (their outputs would clash).
std::vector<std::string> expand_scene_inputs(const std::vector<std::string>& inputs);
// A scene file's output name: its file name without the extension.
std::string scene_output_name(const std::string& scene_file);

// `beamcast eval --expr F|--model M.vm --box ...`: the box's bounds rounded
// outward to the evaluator's precision (docs/spec.md §2 "Command line"): to
// doubles with --cpu, else to floats. The model is not read here.
struct EvalCommandLine {
  Args args;
  std::string formula;
  std::string model;  // --model: the tape's path (then formula is empty)
  bool cpu = false;
  std::array<double, 6> box{};  // x0 x1 y0 y1 z0 z1; each a float unless cpu
};
EvalCommandLine parse_eval_command_line(int argc, char** argv);

// A decimal bound rounded outward: `lower` rounds towards -inf, else towards
// +inf; to a float when `to_float`, else to a double. A bound beyond the
// precision's range is a usage error naming `what`.
double outward_bound(const std::string& text, bool lower, bool to_float, const std::string& what);

// `beamcast reference ...`: the scene, rays per side and worker threads.
inline constexpr int kMaxRaysPerSide = 64;  // 4096 rays per pixel buy nothing a test could see
inline constexpr int kMaxThreads = 256;     // past any machine's cores; each thread costs a stack
struct ReferenceCommandLine {
  Args args;
  Scene scene;
  std::optional<int> rays_per_side;  // unset: the scene's default
  int threads = 0;                   // 0: all cores
};
ReferenceCommandLine parse_reference_command_line(int argc, char** argv, const SceneLoader& load = load_scene,
                                                  const TapeReader& read_model = read_tape_file);

}  // namespace beamcast::app
