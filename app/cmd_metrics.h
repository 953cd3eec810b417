// The accuracy commands: `beamcast reference` (the CPU reference frame, cached)
// and `beamcast compare` (docs/spec.md §4 metrics of one EXR against another).
#pragma once
namespace beamcast::app {
int cmd_reference(int argc, char** argv);  // app/cmd_reference.cpp
int cmd_compare(int argc, char** argv);    // app/cmd_compare.cpp
}  // namespace beamcast::app
