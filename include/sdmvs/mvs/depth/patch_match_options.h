// PatchMatchOptions: every knob of the per-view depth estimation (DESIGN §3), mirrored 1:1 by
// the CLI as --PatchMatch.<field>. Named values are strings checked against their lists.
#pragma once
#include <cstdint>
#include <string>

namespace sdmvs {

struct PatchMatchOptions {
  // Matching cost (§3.3).
  int window_radius = 5;             // pixels: patch side L = 2 * radius + 1
  int window_step = 2;               // pixels between samples (every other row and column)
  float sigma_spatial = 5.0f;        // pixels, bilateral spatial scale
  float sigma_color = 3.0f;          // gray levels (0..255), bilateral colour scale
  std::string cost_patch = "square";  // square | deformed (by the instance masks, §3.3)
  int cost_scales = 1;               // pyramid levels of the multi-scale cost C_ms, 1..3
  // gray levels: a pixel whose level-0 reference window has at least this bilateral-weighted
  // standard deviation uses level 0 alone (C_ms = c_0); flatter windows average all
  // cost_scales levels. 0 = every pixel averages all levels (DESIGN §3.3).
  float multiscale_max_texture = 0.0f;
  // pixels: shortest side of a deformed cost patch, 3..4L. DESIGN clips at 3; since
  // L_h + L_v = 2L before clipping, an elongated instance then gets a 3-pixel sliver whose
  // normal is unconstrained across it. Clipping at L (a patch never thinner than the square
  // one, only longer and shifted into the instance) against clipping at 3, measured at 320 px,
  // seed 0: walnut F1 at 1 mm .914 against .878, temple normals agreeing within 10 deg between
  // neighbour views .365 against .341, synthetic textured 92.3 % against 91.5 % within 1 %,
  // textureless 88.3 % against 89.1 %.
  float deformed_min_side = 11.0f;
  // Centre offset of a deformed cost patch: "paper" (DESIGN 3.3: ((d_r - d_l) / (d_l + d_r))
  // L_h / 2 towards the interior, however far the boundary is), "minimal" (the smallest shift
  // that keeps the patch inside the instance; none where it already fits; the instance's
  // midpoint where it is narrower) or "auto": RunDepthStage makes it "paper" when the masks
  // come from files (--segmentation sam, or auto with every mask present) and "minimal" for a
  // built-in segmentation, whose boundaries are often not depth edges; a PatchMatch given
  // "auto" directly uses "minimal". Measured at 320 px, --method sdmvs, seed 0 (within 1 % /
  // temple points in the box + 5 mm / walnut F1 at 1 mm), minimal against paper: synthetic
  // textured with its exact masks 91.60 % against 92.29 %, with graph segmentation 89.45 %
  // against 88.12 %; textureless with graph segmentation 83.12 % against 86.79 %; temple
  // (graph) 44,231 against 40,789; walnut (graph) .916 against .914. Mixed, so the default is
  // the paper's.
  std::string deformed_offset = "paper";
  // Which pixels get a deformed cost patch: "crossing" (the paper, §3.2: the patch is deformed
  // where the square window W intersects another instance, min(d_l, d_r, d_u, d_d) < radius;
  // elsewhere it stays square) or "everywhere" (every pixel's window follows its instance's
  // extent, so mid-instance windows stretch along the instance).
  std::string deformed_where = "everywhere";
  // Windows flatter than half a gray level at every cost level (8-bit quantization noise alone
  // has a standard deviation of 0.29) are not matched: they carry no signal. On the temple
  // that is about 9 % of the pixels beyond the exactly flat 37 % (unweighted 11 x 11 windows).
  // Measured for the full method, 0.5 against 0: temple `sdmvs run` 183.3 s against 208.9 s,
  // 169,999 against 169,798 points inside the box + 5 mm, walnut F1 within 0.0006; 0.75 takes
  // 2.5 points off the weakly textured scene and 0.3 off Art.
  float min_texture = 0.5f;          // gray levels: weighted std of the reference window below
                                     // which a pixel is not matched (0 = only exactly flat)
  // A pixel not matched (its window flatter than min_texture at every cost level) has
  // C_ms = 2 for every plane, so its cost is at least 2 weight_ms: above max_output_cost, it
  // is never written, whatever plane it holds. With skip_unmatched it keeps its plane, cost
  // and views through propagation and refinement instead of being searched by C_rp and C_pc
  // alone (SkipsUnmatchedPixels says when it applies: not with the planar prior, which gives
  // such pixels an output cost). Its plane still serves its neighbours as a candidate and the
  // other views as a source depth.
  // Measured for the full method, skipped against searched: temple `sdmvs run` 144.2 s
  // against 180.0 s, 169,412 against 169,999 points inside the box + 5 mm, walnut, Art, Aloe
  // and the synthetic scenes within 0.05 points. For the baseline, min_texture 0.5 with this
  // against min_texture 0: temple 99.8 s against 144.6 s with 95.86 % against 95.83 % of the
  // points inside the box; `--preset fast` 34.5 s against 44.7 s; walnut at 640 px F1 at 1 mm
  // .9827 against .9815; Art, Aloe and the synthetic scenes within 0.1 points.
  bool skip_unmatched = true;        // true | false
  // Schedule (§3.8): random init, photometric pass, then geometric passes.
  int num_iterations = 3;            // red+black sweeps of the photometric pass
  int num_geom_passes = 2;           // geometric passes after the photometric one
  int num_geom_iterations = 2;       // sweeps per geometric pass
  // Coarse to fine (ACMMP's multi-scale schedule): with photometric_scale s > 1 (2 or 4; 1 =
  // off) the photometric pass runs on images 1/s the working size, and the first of the
  // num_geom_passes passes after it matches photometrically at the working size, starting from
  // the coarse planes carried up by UpsamplePlaneMaps (num_geom_iterations sweeps); only the
  // passes after that add the reprojection term. (Started geometric, the coarse maps of the
  // sources lock their errors in: Middlebury Art within 1 % fell from 62 % to 42 %.) Needs
  // num_geom_passes >= 1. The coarse pass costs ~1/s^2 of a working-size one.
  // "auto" (ResolvePhotometricScale, include/sdmvs/mvs/depth_stage.h): 2 when the largest
  // working image has at least kCoarseToFineMinPixels pixels and num_geom_passes >= 2 (so a
  // geometric pass still follows), else 1. Measured: the full-size walnut (1280x1024) gains F1
  // and takes ~0.7x the time at 2; the 640x480 temple keeps 4 % fewer points inside its box.
  std::string photometric_scale = "auto";  // auto | 1 | 2 | 4
  // ACMP's planar prior (include/sdmvs/mvs/planar_prior.h): the photometric pass runs twice,
  // the second time (and every geometric pass) with a per-pixel plane prior triangulated from
  // the first run's reliable pixels, so that textureless areas inherit their neighbours' planes.
  bool planar_prior = false;         // true | false
  // Aggregated cost C_ag = w_ms C_ms + w_rp C_rp + w_pc C_pc (§3.5); w_rp only acts in
  // geometric passes. (1, 0.2, 0) is the ACMMP baseline; SD-MVS starts from (1, 0.2, 0.2).
  float weight_ms = 1.0f;            // weight of the (multi-scale) bilateral NCC cost
  float weight_rp = 0.2f;            // weight of the reprojection term, lambda in ACMMP
  float weight_pc = 0.0f;            // weight of the truncated Laplacian difference C_pc
  float geom_max_cost = 3.0f;        // pixels, cap of the reprojection term
  // Which matching parts the geometric passes use: "same" (those above, in every pass) or
  // "baseline" (the ACMMP baseline's: square cost patch at one cost scale, ACMMP propagation at
  // one scale, ACMMP's refinement; the instance masks, the coarse levels and the refinement
  // chosen above then shape the photometric pass only, while EM, the weights and the planar
  // prior stay as set). The geometric passes start from the photometric pass's planes and
  // judge them by how well the views agree; there the masks of a built-in segmentation
  // (boundaries that are texture, not depth edges) and the coarse level's blur cost more than
  // they bring (measured in docs/method.md, "What the geometric passes use").
  std::string geom_parts = "same";
  // View selection (§3.4).
  int num_view_samples = 15;         // Monte-Carlo draws of view weights per pixel
  // Propagation (§3.6) and refinement (§3.10).
  std::string propagation = "acmmp";  // acmmp | deformed (by the instance masks, §3.6)
  int prop_scales = 1;               // pyramid levels the domains gather candidates from, 1..3
  // auto | balanced (work-group reduction) | serial (one work-item per pixel). auto picks
  // serial on CPU devices, where PoCL runs barrier-heavy kernels ~10x slower (measured by
  // bench_domains), and balanced elsewhere.
  std::string domain_search = "auto";
  std::string refine = "acmmp";       // none | gipuma | acmmp | spherical (§3.7)
  // EM weight optimisation (§3.8): an M-step on SIFT-verified pixels before every geometric
  // pass splits weight_rp + weight_pc anew between the two terms (weight_ms stays; see
  // em_weights.h for why); the weights above are the initial ones.
  std::string em = "off";            // off | on
  float em_eta = 0.1f;               // lower bound of weight_rp and weight_pc after an M-step
  // Median filter after each pass (§3.10).
  bool filter = true;                // checkerboard median filter after every pass
  float filter_min_cost = 0.001f;    // NCC cost below which a pixel is left unfiltered
  // Output.
  float max_output_cost = 1.2f;      // aggregated cost above which the depth is written as 0
  // The geometric maps (the last pass, when it is geometric) are also judged by the sources:
  // a source agrees with a pixel when the pixel's depth, projected into it, lands on a source
  // pixel whose latest depth projects back within agree_max_reproj_error pixels and
  // agree_max_depth_diff (relative) of it (fusion's test without the normal; source_agreement.h).
  // A pixel above max_output_cost is written all the same when at least rescue_min_agreeing
  // sources agree: where the window is flat, the photometric cost says nothing, and a planar
  // prior's plane (or a propagated one) that two other views' maps confirm is kept (synthetic
  // textured scene with --method sdmvs --PatchMatch.planar_prior true: 95.32 % within 1 %
  // against 93.17 % without the rescue; the defaults 89.38 % against 88.93 %; Art and Aloe
  // within 0.03 points).
  int rescue_min_agreeing = 2;       // sources; 0 = never rescue
  float agree_max_reproj_error = 1.0f;  // pixels, forward-backward
  float agree_max_depth_diff = 0.01f;   // relative depth
  uint64_t seed = 0;                 // RNG key: same seed => identical maps on one device

  // True when the instance masks shape the patch or the propagation (in any pass: the
  // photometric pass uses every part, see geom_parts).
  bool UsesInstanceMasks() const { return cost_patch == "deformed" || propagation == "deformed"; }
  // skip_unmatched where it changes no output: without the planar prior and with the
  // unmatched cost 2 weight_ms above max_output_cost.
  bool SkipsUnmatchedPixels() const {
    return skip_unmatched && !planar_prior && 2.0f * weight_ms > max_output_cost;
  }
  // photometric_scale as a number (1, 2 or 4); throws Error when it is still "auto", which
  // only a workspace resolves (ResolvePhotometricScale).
  int PhotometricScale() const;
  // Passes 0..num_geom_passes run photometric ones first (pass 0; with photometric_scale > 1
  // also pass 1, at the working size), then geometric ones (the reprojection term).
  int NumPhotometricPasses() const { return PhotometricScale() > 1 ? 2 : 1; }
  bool IsGeometricPass(int pass) const { return pass >= NumPhotometricPasses(); }
  // Whether the last pass (num_geom_passes) is geometric, i.e. geometric maps are written;
  // also for photometric_scale auto, which never takes away the last geometric pass.
  // (Any string: the CLI asks before Check.)
  bool LastPassIsGeometric() const {
    const bool coarse = photometric_scale == "2" || photometric_scale == "4";
    return num_geom_passes >= (coarse ? 2 : 1);
  }
  // The options one pass runs with: these for the photometric pass (geometric = false); for a
  // geometric pass with geom_parts "baseline", these with the baseline's matching parts.
  PatchMatchOptions ForPass(bool geometric) const;
  void Check() const;   // throws Error("--PatchMatch.<field> ...") for an invalid value
  void Print() const;
};

// Calls visit(name, field, help) for every field, in declaration order: the CLI flags
// (--PatchMatch.<name>), the INI keys and the JSON report all come from this one list.
// Options is PatchMatchOptions or const PatchMatchOptions.
template <typename Options, typename Visitor>
void VisitPatchMatchOptions(Options& o, Visitor&& visit) {
  visit("window_radius", o.window_radius, "pixels: patch side L = 2 * radius + 1 (1..15)");
  visit("window_step", o.window_step, "pixels between patch samples (1..4)");
  visit("sigma_spatial", o.sigma_spatial, "pixels, bilateral spatial scale");
  visit("sigma_color", o.sigma_color, "gray levels (0..255), bilateral colour scale");
  visit("cost_patch", o.cost_patch, "matching patch: square | deformed (by the instance masks)");
  visit("cost_scales", o.cost_scales, "pyramid levels averaged into the matching cost (1..3)");
  visit("multiscale_max_texture", o.multiscale_max_texture,
        "gray levels: pixels whose level-0 window has at least this weighted std use level 0 "
        "alone; flatter ones average all cost_scales levels (0 = all pixels average)");
  visit("deformed_min_side", o.deformed_min_side,
        "pixels: shortest side of a deformed cost patch; thinner instances get a patch that "
        "reaches past their boundary (3..4L; DESIGN's value is 3)");
  visit("deformed_offset", o.deformed_offset,
        "centre offset of a deformed cost patch: auto (paper with mask files, minimal with a "
        "built-in segmentation) | paper | minimal (smallest shift that keeps it inside the "
        "instance)");
  visit("deformed_where", o.deformed_where,
        "pixels with a deformed cost patch: crossing (only where the square window crosses "
        "the instance boundary, the paper) | everywhere");
  visit("min_texture", o.min_texture,
        "gray levels: weighted std of the reference window below which a pixel is not matched");
  visit("skip_unmatched", o.skip_unmatched,
        "pixels not matched (min_texture) keep their plane through propagation and refinement "
        "(never output either way; not with planar_prior) (true | false)");
  visit("num_iterations", o.num_iterations, "red+black sweeps of the photometric pass");
  visit("num_geom_passes", o.num_geom_passes, "geometric passes after the photometric one (0..5)");
  visit("num_geom_iterations", o.num_geom_iterations, "sweeps per geometric pass");
  visit("photometric_scale", o.photometric_scale,
        "image side divisor of the photometric pass: auto (2 for working images of at least "
        "1 megapixel when num_geom_passes >= 2, else 1) | 1 | 2 | 4: coarse to fine, the first "
        "pass after it matches photometrically at the working size from its planes, the later "
        "ones geometrically (needs num_geom_passes >= 1)");
  visit("planar_prior", o.planar_prior,
        "ACMP planar prior: photometric pass twice, the 2nd and the geometric passes with plane "
        "priors triangulated from reliable pixels (true | false)");
  visit("weight_ms", o.weight_ms, "w_ms: weight of the bilateral NCC cost C_ms");
  visit("weight_rp", o.weight_rp, "w_rp: weight of the reprojection term (geometric passes)");
  visit("weight_pc", o.weight_pc, "w_pc: weight of the truncated Laplacian difference C_pc");
  visit("geom_max_cost", o.geom_max_cost, "pixels, cap of the reprojection term");
  visit("geom_parts", o.geom_parts,
        "matching parts of the geometric passes: same (as the photometric pass) | baseline "
        "(square patch, 1 cost scale, ACMMP propagation at 1 scale, ACMMP refinement)");
  visit("num_view_samples", o.num_view_samples, "Monte-Carlo draws of view weights (1..64)");
  visit("propagation", o.propagation, "propagation domains: acmmp | deformed (by the instance masks)");
  visit("prop_scales", o.prop_scales, "pyramid levels the propagation domains gather from (1..3)");
  visit("domain_search", o.domain_search,
        "domain argmin: auto (serial on CPUs, balanced elsewhere) | balanced (work-group reduction) | serial");
  visit("refine", o.refine, "refinement: none | gipuma | acmmp | spherical");
  visit("em", o.em, "EM weight optimisation before every geometric pass: off | on");
  visit("em_eta", o.em_eta, "lower bound of weight_rp and weight_pc after an M-step, which keeps weight_ms and splits weight_rp + weight_pc between them (0..(weight_rp + weight_pc)/2)");
  visit("filter", o.filter, "checkerboard median filter after every pass (true | false)");
  visit("filter_min_cost", o.filter_min_cost, "cost below which a pixel is left unfiltered");
  visit("max_output_cost", o.max_output_cost, "cost above which a depth is written as 0");
  visit("rescue_min_agreeing", o.rescue_min_agreeing,
        "geometric maps: a depth above max_output_cost is written when this many sources' maps "
        "agree with it (0 = never)");
  visit("agree_max_reproj_error", o.agree_max_reproj_error,
        "pixels: forward-backward reprojection error of an agreeing source");
  visit("agree_max_depth_diff", o.agree_max_depth_diff, "relative depth difference of an agreeing source");
  visit("seed", o.seed, "RNG key: the same seed gives identical maps on one device");
}

}  // namespace sdmvs
