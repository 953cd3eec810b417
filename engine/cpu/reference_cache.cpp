// The on-disk cache of CPU reference frames (see reference_cache.h).
#include "cpu/reference_cache.h"

#include <cstdio>
#include <filesystem>

#include "util/cache.h"
#include "util/error.h"

namespace beamcast {
namespace fs = std::filesystem;
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);  // 17 digits round-trip any double
  return buf;
}

std::string vec(const double* v, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? "," : "") + num(v[i]);
  return s;
}

}  // namespace

std::string reference_cache_key(const Scene& s, const ReferenceOptions& o) {
  const Camera& c = s.camera;
  // Name every field so two keys can be read side by side; the formula is
  // last and length-prefixed, so no formula text can imitate another field.
  std::string k = "beamcast-reference v" + std::to_string(kReferenceCacheVersion);
  k += " image=" + std::to_string(s.image.width) + "x" + std::to_string(s.image.height);
  k += " rays=" + std::to_string(o.rays_per_side) + " depth_tol=" + num(o.depth_tol) +
       " budget=" + std::to_string(o.budget) + " depth_rays=" + std::to_string(o.depth_rays_per_side);
  k += " bounds=" + vec(s.bounds.data(), 6);
  k += " eye=" + vec(c.eye.data(), 3) + " target=" + vec(c.target.data(), 3) + " up=" + vec(c.up.data(), 3);
  if (c.projection == Projection::Orthographic) k += " ortho height=" + num(c.height);
  else k += " perspective fovy=" + num(c.fovy_deg);
  k += " near=" + num(c.near);
  for (const auto& [name, value] : s.params) k += " param " + name + "=" + num(value);  // std::map: sorted
  k += " f[" + std::to_string(s.formula.size()) + "]=" + s.formula;
  return k;
}

std::string reference_cache_path(const std::string& cache_root, const Scene& scene, const ReferenceOptions& opts) {
  const std::string key = reference_cache_key(scene, opts);
  return (fs::path(cache_root) / "reference" / (hex64(fnv1a(key.data(), key.size())) + ".entry")).string();
}

Frame cached_reference(const Scene& scene, const ReferenceOptions& opts, const std::string& cache_root,
                       const std::function<void(double)>& progress, bool* from_cache) {
  if (from_cache) *from_cache = false;
  if (cache_root.empty()) return render_reference(scene, opts, {}, progress);
  const std::string key = reference_cache_key(scene, opts);
  const std::string path = reference_cache_path(cache_root, scene, opts);

  // Use the entry only if it is whole (length and checksum) and was made for
  // this very key; anything else is recomputed and replaced below.
  const CacheEntry e = read_cache_entry(path, key);
  if (e.status == CacheStatus::Hit) {
    try {
      Frame f = decode_exr(e.payload, path);
      if (f.width == scene.image.width && f.height == scene.image.height) {
        if (from_cache) *from_cache = true;
        return f;
      }
    } catch (const Error&) {
      // A whole entry that is not a frame (written by another version): recompute.
    }
  }

  Frame f = render_reference(scene, opts, {}, progress);
  // Whole or absent; an unwritable cache only costs the next run a recompute.
  write_cache_entry(path, key, encode_exr(f));
  return f;
}

}  // namespace beamcast
