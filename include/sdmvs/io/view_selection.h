// Source-view selection and depth range from sparse points (DESIGN §2): per pair of views,
// shared points whose triangulation angle >= min angle, scored like MVSNet (theta0 = 5 deg,
// sigma1 = 1, sigma2 = 10); the top max_src_images are kept. Depth range per view: the 1st and
// 99th percentile of its points' depths times 0.75 and 1.25.
#pragma once
#include <vector>

#include "sdmvs/core/model.h"

namespace sdmvs {

struct ViewSelectionOptions {
  int max_src_images = 10;             // sources kept per view, 1..32
  double min_triangulation_angle = 1;  // degrees
  double theta0 = 5;                   // degrees, MVSNet score centre
  double sigma1 = 1;                   // degrees, below theta0
  double sigma2 = 10;                  // degrees, above theta0
};

// MVSNet-style pair score of views a and b over their shared sparse points.
double PairScore(const Model& model, int a, int b, const ViewSelectionOptions& options);

// One Problem per view. Uses model.pairs when present; else the scores above. Views with no
// scored source fall back to the nearest views by camera-centre distance with a viewing-
// direction angle below 90 degrees. Depth range from model.depth_min/max when given, else
// from the points; throws Error naming the view when neither exists.
std::vector<Problem> SelectViews(const Model& model, const ViewSelectionOptions& options);

}  // namespace sdmvs
