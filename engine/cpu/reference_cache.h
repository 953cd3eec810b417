// CPU reference frames cached on disk, so the benchmark and the tests do not
// recompute a reference they already have (a 512² reference at 8x8 rays per
// pixel is 16.8 M first-root searches: seconds to minutes on this machine).
//
// The key is everything that determines the reference image and nothing
// else: formula, params, bounds, camera, image width and height, and the
// ReferenceOptions rays_per_side, depth_tol, budget and depth_rays_per_side,
// plus kReferenceCacheVersion. Not in the key: beams_per_pixel (the reference
// casts n x n rays per pixel whatever it is; it matters only through
// depth_rays_per_side, see reference_options_for), shading (it draws no colour), the
// render method and its knobs, and the thread count (the result does not
// depend on it). Doubles enter the key in round-trip form (%.17g).
//
// An entry is <cache>/reference/<FNV-1a 64 of the key, hex>.entry, in the
// format of util/cache.h: the full key text, the frame as EXR bytes, their
// lengths and a checksum. On a read the key text must match, so a hash
// collision or a stale file is recomputed, never used; a truncated, damaged
// or unreadable entry is recomputed and replaced. Entries are written to a
// temporary name and renamed into place, so concurrent runs never see half a
// file.
#pragma once
#include <functional>
#include <string>

#include "cpu/reference.h"

namespace beamcast {

// Bump whenever render_reference's algorithm or output changes, so old files
// are no longer matched.
inline constexpr int kReferenceCacheVersion = 2;

// The canonical key text (one line; also stored in the cached file).
std::string reference_cache_key(const Scene& scene, const ReferenceOptions& opts);

// Where a reference for this key lives under `cache_root` (as from
// cache_dir() of util/cache.h).
std::string reference_cache_path(const std::string& cache_root, const Scene& scene, const ReferenceOptions& opts);

// render_reference(scene, opts, {}, progress), through the cache under
// `cache_root` (normally cache_dir(); empty: no caching). On a hit `progress`
// is not called. Failure to write the cache is not an error (the frame is
// still returned); `from_cache`, if given, tells whether the file was used.
Frame cached_reference(const Scene& scene, const ReferenceOptions& opts, const std::string& cache_root,
                       const std::function<void(double)>& progress = {}, bool* from_cache = nullptr);

}  // namespace beamcast
