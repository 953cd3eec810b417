#pragma once
#include <memory>
#include <string>

#include "scene/scene.h"

namespace beamcast::vk {
class Context;
}

namespace beamcast::app {
// The Vulkan device `device` names (--device; empty: the default), with
// validation if asked: a name no device matches is a usage error naming
// --device.
std::unique_ptr<vk::Context> open_device(const std::string& device, bool validate);

// scene_from_args and the parsing of each command line: app/args.h.
// "[--samples N] [--depth-tol T] ...": the knob flags of `render`, from
// scene/knobs.def, for the top-level usage.
std::string knob_flags_usage();

int cmd_render(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_devices(int argc, char** argv);
int cmd_bench_eval(int argc, char** argv);
int cmd_bench(int argc, char** argv);
int cmd_bench_accuracy(int argc, char** argv);
int cmd_bench_edit(int argc, char** argv);  // app/bench_edit.cpp: --suite edit  // app/bench_accuracy.cpp: --suite quick|gallery|full|stress|tiny
}  // namespace beamcast::app
