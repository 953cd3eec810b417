#pragma once
#include <string>

#include "scene/scene.h"

namespace beamcast::app {
class Args;
// The scene a command works on: the positional scene file (or the built-in
// default) with --expr, --width, --height and --bpp applied. A bad override
// is blamed on its flag, not on the file. `command` names the command in
// messages.
Scene scene_from_args(const Args& a, const char* command);
// "[--samples N] [--depth-tol T] ...": the knob flags of `render`, from
// scene/knobs.def, for the top-level usage.
std::string knob_flags_usage();

int cmd_render(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_devices(int argc, char** argv);
int cmd_bench_eval(int argc, char** argv);
int cmd_bench(int argc, char** argv);
int cmd_bench_accuracy(int argc, char** argv);  // app/bench_accuracy.cpp: --suite quick|gallery|full|stress|tiny
}  // namespace beamcast::app
