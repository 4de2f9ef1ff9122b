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
// refine.cl SphericalMove: n rotated about e1 by theta1, the result about e2 by theta2,
// renormalised.
Vec3 SphericalMove(const Vec3& n, const Vec3& e1, const Vec3& e2, float theta1, float theta2);
// refine.cl NextDirections: after the accepted move n -> n2, e1 along the move and e2 = n2 x e1
// (rotating about e2 by a positive angle carries the normal further along e1). False, with
// e1 and e2 left, when the move is too short to give a direction.
bool NextDirections(const Vec3& n, const Vec3& n2, Vec3* e1, Vec3* e2);
// [min, max] of the current depths at the samples of the level-`level` patch (deformed by the
// level's boundary distances), offsets scaled by 2^level, read at pixels of the other colour;
// `planes` holds 4 floats per pixel.
void PatchDepthInterval(const ProblemView& pb, const RefPatch& patch, const float* planes, int x,
                        int y, int level, float depth, float* lo, float* hi);
void RefineSpherical(const ProblemView& pb, const RefPatch& patch, const float* planes, int x, int y,
                     Vec4* plane, float* cost, const float* weights, float weight_sum,
                     RandomStream* rng, uint32_t* evals);

}  // namespace sdmvs::reference
