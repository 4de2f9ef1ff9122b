// The output folder as a COLMAP dense workspace: what `colmap stereo_fusion`,
// `colmap poisson_mesher` and `colmap delaunay_mesher` read besides the depth and normal maps.
// COLMAP's stereo_fusion reads <ws>/stereo/fusion.cfg (one image name per line), the model in
// <ws>/sparse/ (its points pick each image's overlapping images), the images from
// <ws>/images/<name> and the maps <ws>/stereo/{depth,normal}_maps/<name>.<input_type>.bin;
// delaunay_mesher (--input_type dense) reads <ws>/sparse/, fused.ply and fused.ply.vis, whose
// image indices are the model's image order.
#pragma once
#include <string>

#include "sdmvs/io/workspace.h"

namespace sdmvs {

struct ColmapWorkspaceReport {
  std::string fusion_cfg;        // <output>/stereo/fusion.cfg
  std::string patch_match_cfg;   // <output>/stereo/patch-match.cfg
  // What <output>/sparse and <output>/images are: "written", "linked to <folder>", "kept (the
  // input workspace's own)" or why neither is there.
  std::string sparse, images;
  bool complete = false;         // sparse/ and images/ both usable by COLMAP

  std::string Describe() const;  // one line for the terminal
};

// Writes <output>/stereo/fusion.cfg and patch-match.cfg (every view with sources, its sources
// by name), and, where the output folder is not the input workspace, <output>/sparse/ (the
// model in COLMAP's binary layout, cameras at the image files' resolution, image ids in view
// order so that fused.ply.vis indices name the same images) and <output>/images, a symbolic
// link to the images folder. In place, a COLMAP workspace keeps its own sparse/ and images/
// (sparse/ is written only when the model lives in sparse/0/ or another subfolder); MVSNet and
// Middlebury inputs get the .cfg files only, so that their folder keeps being read as what it
// is. Every file is written atomically; the link is replaced by a rename. Throws Error naming
// the file that cannot be written.
ColmapWorkspaceReport WriteColmapDenseWorkspace(const Workspace& workspace);

}  // namespace sdmvs
