// The beam caster's knobs (`--method beam`): the rows of scene/knobs.def
// owned by Beam, each a field with the table's default. Every one but
// `pruning` (compiled into the casts) is a uniform or the host's schedule,
// so changing one needs no new pipeline.
#pragma once
#include <cstdint>

#include "scene/knobs.h"

namespace beamcast {

// tile, precision, coarse_precision, window, mean_value_max_side,
// probe_side, probe_steps, cast_groups: see their rows for what each means.
struct BeamOptions {
#define BC_KNOB(name, owner, type, def, ...) BC_KNOB_FIELD_Beam_##owner(type, name, def)
#include "scene/knobs.def"
#undef BC_KNOB
};

// Throws Usage when a knob is out of its range (knob_problem).
void validate(const BeamOptions& bo);

}  // namespace beamcast
