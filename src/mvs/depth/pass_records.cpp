#include "mvs/depth/pass_records.h"

namespace sdmvs {

PassRecords::PassRecords(const Workspace& ws, const PatchMatchOptions& options,
                         const SegmentationOptions& segmentation) {
  const int num_views = static_cast<int>(ws.model.views.size());
  const int num_passes = options.num_geom_passes + 1;
  const bool masks = options.UsesInstanceMasks() || options.ForPass(true).UsesInstanceMasks();
  std::string mask_method;
  if (masks) mask_method = ResolveSegmentationMethod(ws.root, ws.model.views, segmentation);
  std::vector<std::string> views(num_views);
  for (int v = 0; v < num_views; ++v) views[v] = ws.DescribeViewForDigest(v);

  records_.assign(num_views, std::vector<DigestRecord>(num_passes));
  for (int pass = 0; pass < num_passes; ++pass) {
    for (int v = 0; v < num_views; ++v) {
      DigestRecord& r = records_[v][pass];
      r = DigestRecord::ForOutput("depth pass " + std::to_string(pass) + " of " + ws.model.views[v].name);
      r.Add("view", views[v]);
      const std::vector<int>& srcs = ws.problems[v].srcs;
      for (size_t k = 0; k < srcs.size(); ++k) r.Add("source " + std::to_string(k), views[srcs[k]]);
      // Left out: num_geom_passes (a pass is the same computation whichever pass is last, which
      // lets shards run one pass per round: README "Sharding"; the pass index is in "output"),
      // domain_search (both searches give identical winners: tests/kernels/domains_test) and the
      // sweep count of the other kind of pass: pass 0 runs num_iterations sweeps, every later
      // pass num_geom_iterations (PatchMatchSteps); pass 0's count reaches the later passes
      // through the previous pass's record.
      r.AddOptions("PatchMatch", options,
                   [](const auto& o, auto&& visit) { VisitPatchMatchOptions(o, visit); },
                   {"num_geom_passes", "domain_search",
                    pass == 0 ? "num_geom_iterations" : "num_iterations"});
      if (masks) {
        r.Add("segmentation", mask_method);
        if (mask_method == "sam") {
          const std::string mask = FindInstanceMask(ws.root, ws.model.views[v].name);
          r.Add("mask", mask.empty() ? std::string("none") : FileBytesDigest(mask));
        } else {
          r.AddOptions("Segmentation", segmentation,
                       [](const auto& o, auto&& visit) { VisitSegmentationOptions(o, visit); });
        }
      }
      if (pass > 0) {
        r.Add("previous " + ws.model.views[v].name, records_[v][pass - 1].Digest());
        for (int s : srcs) r.Add("previous " + ws.model.views[s].name, records_[s][pass - 1].Digest());
      }
    }
  }
}

}  // namespace sdmvs
