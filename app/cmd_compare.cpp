// `beamcast compare IMAGE.exr REFERENCE.exr [--json out.json] [--csv out.csv]
// [--temporal IMAGE2.exr] [--bpp 1|4]`: the accuracy metrics of docs/spec.md
// §4 of IMAGE against REFERENCE (engine/metrics/metrics.h); --bpp is the
// render's beams per pixel, which the conservative score is taken at. With --temporal, IMAGE2 is
// the same method rendered with the camera turned by 0.01°, and the fraction
// of pixels whose hit status changed is reported too.
#include <cstdio>

#include "app/args.h"
#include "app/bench_common.h"
#include "app/cmd_metrics.h"
#include "metrics/metrics.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace beamcast::app {

int cmd_compare(int argc, char** argv) {
  Args a(argc, argv, 2, {"--json", "--csv", "--temporal", "--bpp"}, {});
  if (a.positional().size() != 2) throw Error(ErrorKind::Usage, "compare takes two EXR files: IMAGE REFERENCE");
  const std::string& image_path = a.positional()[0];
  const std::string& ref_path = a.positional()[1];
  const auto json = a.get("--json"), csv = a.get("--csv");
  for (const auto& p : {json, csv})
    if (p) check_output_path(*p);
  std::vector<std::pair<std::string, std::string>> outs, ins{{"IMAGE", image_path}, {"REFERENCE", ref_path}};
  if (json) outs.emplace_back("--json", *json);
  if (csv) outs.emplace_back("--csv", *csv);
  if (auto t = a.get("--temporal")) ins.emplace_back("--temporal's image", *t);
  check_distinct_files(outs, ins);
  Frame image = read_exr(image_path), ref = read_exr(ref_path);
  MetricsOptions mo;
  mo.samples_per_pixel = a.get_int("--bpp", 1, 1, 4);
  if (mo.samples_per_pixel != 1 && mo.samples_per_pixel != 4) throw Error(ErrorKind::Usage, "--bpp must be 1 or 4");
  Metrics m = compare(image, ref, mo);
  if (auto t = a.get("--temporal")) m.temporal_instability = temporal_instability(image, read_exr(*t));

  std::printf("%s against %s (%dx%d)\n", image_path.c_str(), ref_path.c_str(), m.width, m.height);
  std::printf("  missed %llu, false hits %llu (%llu more within a pixel of the reference), NaN pixels %llu\n",
              static_cast<unsigned long long>(m.missed), static_cast<unsigned long long>(m.false_hits),
              static_cast<unsigned long long>(m.fattened), static_cast<unsigned long long>(m.nan_pixels));
  std::printf("  coverage error %.6g (hits: image %llu, reference %llu); %.3g x an exactly conservative method's\n",
              m.coverage_error, static_cast<unsigned long long>(m.method_hits),
              static_cast<unsigned long long>(m.reference_hits), m.coverage_error_ratio);
  std::printf("  depth error median %.3g, p99 %.3g; normal error median %.3g deg, p99 %.3g deg (%llu full pixels)\n",
              m.depth_error_median, m.depth_error_p99, m.normal_error_median_deg, m.normal_error_p99_deg,
              static_cast<unsigned long long>(m.full_both));
  if (m.z_inconsistent)
    std::printf("  warning: %llu pixels whose Z disagrees with A (finite Z without coverage or the reverse)\n",
                static_cast<unsigned long long>(m.z_inconsistent));
  if (a.get("--temporal")) std::printf("  temporal instability %.6g\n", m.temporal_instability);
  std::vector<std::pair<std::string, std::string>> files;  // replaced together
  if (json) files.emplace_back(*json, to_json(m));
  if (csv) files.emplace_back(*csv, metrics_csv_header() + "\n" + to_csv_row(m) + "\n");
  write_text_files(files);
  return 0;
}

}  // namespace beamcast::app
