// Scalar C++ twin of kernels/terms.cl ExportCostTerms (DESIGN §3.8): the unweighted C_ms, C_rp
// (geometric passes, else 0) and C_pc of one pixel's hypothesis, each the mean over its selected
// sources (all sources when none is selected), for the EM M-step.
#pragma once
#include <array>
#include <cstdint>

#include "mvs/reference/problem_reference.h"

namespace sdmvs::reference {

std::array<float, 3> CostTermsAt(const ProblemView& pb, int x, int y, const Vec4& plane, uint32_t selected);

}  // namespace sdmvs::reference
