// Scalar C++ twins of kernels/refine.cl (DESIGN §3.7, §3.10): the candidate test shared by all
// refinements, ACMMP's five-candidate refinement, Gipuma's six halving rounds and SD-MVS's
// spherical gradient refinement with its pixelwise depth interval. Same random draws (the
// pixel's purpose-2 stream) in the same order as the kernels.
#pragma once
#include <cstdint>
#include <string>

#include "mvs/reference/problem_reference.h"

namespace sdmvs::reference {

constexpr float kRefineDepthPerturbation = 0.02f;  // refine.cl REFINE_DEPTH_PERTURBATION
constexpr int kSphericalRounds = 3;                // SPHERICAL_ROUNDS
constexpr int kGipumaRounds = 6;                   // GIPUMA_ROUNDS

enum class Refinement { kNone, kGipuma, kAcmmp, kSpherical };
Refinement RefinementFromName(const std::string& name);  // --PatchMatch.refine

// A random unit vector perpendicular to the unit vector n (common.cl RandomPerpendicular).
Vec3 RandomPerpendicular(RandomStream* rng, const Vec3& n);

// Scores (n, depth) with the current view weights; keeps it when it faces the camera, its
// depth is in range and it is cheaper.
void TryCandidate(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec3& n,
                  float depth, Vec4* plane, float* cost, const float* weights, float weight_sum,
                  uint32_t* evals, bool* accepted);

void RefineAcmmp(const ProblemView& pb, const RefPatch& patch, int x, int y, Vec4* plane, float* cost,
                 const float* weights, float weight_sum, RandomStream* rng, uint32_t* evals);
void RefineGipuma(const ProblemView& pb, const RefPatch& patch, int x, int y, Vec4* plane, float* cost,
                  const float* weights, float weight_sum, RandomStream* rng, uint32_t* evals);
// [min, max] of the current depths at the level-0 patch samples scaled by 2^level, read at
// pixels of the other colour; `planes` holds 4 floats per pixel.
void PatchDepthInterval(const ProblemView& pb, const RefPatch& patch, const float* planes, int x,
                        int y, int level, float depth, float* lo, float* hi);
void RefineSpherical(const ProblemView& pb, const RefPatch& patch, const float* planes, int x, int y,
                     Vec4* plane, float* cost, const float* weights, float weight_sum,
                     RandomStream* rng, uint32_t* evals);

}  // namespace sdmvs::reference
