// Workspace: what a reconstruction reads (a Model and its per-view Problems) and where it
// writes (COLMAP's stereo/ layout). Input format auto-detection lives here.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/core/model.h"

namespace sdmvs {

struct WorkspaceOptions {
  std::string input_format = "auto";   // auto | colmap | mvsnet | middlebury
  std::string image_path;              // images folder; default <workspace>/images
  std::string sparse_path;             // sparse model folder; default <workspace>/sparse
                                       // (or sparse/0); for middlebury the *_par.txt file
  std::string output_path;             // outputs; default = workspace
  int max_src_images = 10;             // sources per reference view, 1..32
  double min_triangulation_angle = 1;  // degrees: shared points below it do not count
  double depth_min = 0;                // scene units; 0 = from sparse points / cams
  double depth_max = 0;                // scene units; 0 = from sparse points / cams
  int max_image_size = 0;              // pixels, longest side; 0 = full resolution
  // Region of interest "xmin,ymin,zmin,xmax,ymax,zmax" in world units (e.g. Middlebury's
  // published bounding box); "" = none. Sets each view's depth range from the box corners
  // (unless --depth_min/--depth_max are given) and fusion keeps only points inside it.
  std::string bbox;
  // Without --bbox: "sparse" = fusion keeps only points inside the sparse points' box grown by
  // roi_margin on each side (region_of_interest.h; depth ranges stay the sparse points'
  // per-view ones); "none" = keep every fused point. Fewer than 50 sparse points: none.
  std::string roi = "sparse";
  double roi_margin = 0.25;            // fraction of the sparse box's extent, per side
  // With a region of interest (sparse or --bbox): what fusion does with the plane an object
  // stands on (sdmvs/mvs/support_plane.h): auto = remove it when the cameras surround the
  // object, remove = also for other captures, keep = never.
  std::string support_plane = "auto";

  void Check() const;   // throws Error naming the option
  void Print() const;   // to stdout, one "  name = value" line per field
};

// Calls visit(name, field, help) for every field, in declaration order: the CLI flags
// (--<name>), the [general] INI keys and the run report come from this one list. Options is
// WorkspaceOptions or const WorkspaceOptions.
template <typename Options, typename Visitor>
void VisitWorkspaceOptions(Options& o, Visitor&& visit) {
  visit("input_format", o.input_format, "auto | colmap | mvsnet | middlebury");
  visit("image_path", o.image_path, "images folder (default <workspace>/images)");
  visit("sparse_path", o.sparse_path,
        "sparse model folder (default <workspace>/sparse or sparse/0); middlebury: the *_par.txt");
  visit("output_path", o.output_path, "where stereo/ and fused.ply go (default: the workspace)");
  visit("max_image_size", o.max_image_size, "pixels, longest image side; 0 = full resolution");
  visit("max_src_images", o.max_src_images, "source views per reference view, 1..32");
  visit("min_triangulation_angle", o.min_triangulation_angle,
        "degrees: shared sparse points below it do not count for view selection");
  visit("depth_min", o.depth_min, "scene units; 0 = from sparse points / cams");
  visit("depth_max", o.depth_max, "scene units; 0 = from sparse points / cams");
  visit("bbox", o.bbox,
        "region of interest xmin,ymin,zmin,xmax,ymax,zmax: depth ranges from its corners, fused "
        "points outside it dropped");
  visit("roi", o.roi,
        "without --bbox: sparse (fusion keeps points inside the sparse points' box, outermost "
        "0.5 % per axis cut, grown by --roi_margin per side) | none (keep every fused point)");
  visit("roi_margin", o.roi_margin, "--roi sparse: growth per side, fraction of the box's extent");
  visit("support_plane", o.support_plane,
        "with a region of interest: auto (fusion removes the plane the object stands on when the "
        "cameras surround it) | remove (for any capture) | keep");
}

struct Workspace {
  std::string root;               // the workspace folder as given
  std::string output_root;        // where stereo/ and fused.ply go
  std::string format;             // the detected or forced input format
  Model model;                    // cameras at the working resolution (max_image_size)
  std::vector<Camera> input_cameras;  // per view, the camera at its image file's resolution
  std::vector<Problem> problems;  // one per view, same order as model.views
  bool has_roi = false;           // fusion crops to [roi_min, roi_max]
  std::string roi_source;         // "bbox" (--bbox), "sparse" (--roi sparse) or "" (none)
  int roi_points = 0;             // sparse points the "sparse" box came from
  Eigen::Vector3d roi_min = Eigen::Vector3d::Zero(), roi_max = Eigen::Vector3d::Zero();
  std::string support_plane = "auto";  // WorkspaceOptions::support_plane
  // FileBytesDigest (sdmvs/util/digest.h) of each view's image file, same order as
  // model.views: the digest records of the depth maps and the fused cloud name their images
  // by content, so a replaced image is noticed wherever its file lives.
  std::vector<std::string> image_digests;

  std::string DepthMapPath(int view, const std::string& kind) const;   // kind: photometric|geometric
  std::string NormalMapPath(int view, const std::string& kind) const;
  std::string CostMapPath(int view, const std::string& kind) const;
  std::string FusedPath() const;  // <output_root>/fused.ply
  // <output_root>/stereo/intermediate/<name>.<kind>: its digest record ("<...>.digest") is
  // the record of the depth pass that wrote the view's maps of `kind` (photometric or
  // geometric).
  std::string MapsRecordName(int view, const std::string& kind) const;
  // One view as digest records name it: image name and digest, working camera, pose, depth
  // range and source names.
  std::string DescribeViewForDigest(int view) const;
};

// Parses "xmin,ymin,zmin,xmax,ymax,zmax"; throws Error naming --bbox.
void ParseBoundingBox(const std::string& text, Eigen::Vector3d* min, Eigen::Vector3d* max);

// Loads the model, checks every camera, checks each image's header size against its camera
// (without decoding), applies max_image_size to the cameras, selects sources and depth ranges.
// Throws Error naming the file or option for every kind of bad input.
Workspace LoadWorkspace(const std::string& root, const WorkspaceOptions& options);

}  // namespace sdmvs
