// Scalar C++ twin of kernels/domains.cl: ACMMP's fixed domains and SD-MVS's deformed,
// midpoint-split, multi-level domains, and the serial per-pixel argmin over them.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace sdmvs::reference {

struct Float2 {
  float x = 0, y = 0;
};
struct Int2 {
  int x = 0, y = 0;
};

struct DomainPart {
  Float2 own_end, opp_end;
  int own_start = 0, own_n = 0, opp_take = 0, level = 0;
};

struct DomainSettings {
  bool deformed = false;     // PROPAGATION_DEFORMED (else ACMMP's fixed domains)
  int scales = 1;            // PROP_SCALES
  int patch_side = 47;       // PROP_PATCH_SIDE, pixels
};

// Boundary distances (d_l, d_r, d_u, d_d) of every level, level 0 first.
struct DomainLevels {
  std::vector<int> width, height;
  std::vector<std::vector<std::array<uint8_t, 4>>> boundaries;
};

int BranchCount(Float2 e);
Int2 BranchOffset(Float2 e, int i);
Int2 ToLevelZero(Int2 o, int level);
std::array<Float2, 8> BranchEnds(const std::array<uint8_t, 4>& b, int patch_side);
int CandidatesWithin(Float2 e, float shift);
DomainPart MakeDomainPart(const std::array<Float2, 8>& ends, int d, int level, bool deformed);
int DomainPartCount(const DomainPart& part, bool deformed);
Int2 DomainPartOffset(const DomainPart& part, int k, bool deformed);

// winners[8 * p + d] for every pixel p of `color` (other entries left at -2). With
// `evaluations` (SKIP_UNMATCHED), a pixel whose counter is 0 is not searched: winners -1.
std::vector<int> DomainArgmin(const std::vector<float>& costs, int width, int height,
                              const std::vector<uint16_t>& labels, const DomainLevels& levels,
                              const DomainSettings& settings, int color,
                              const std::vector<uint32_t>* evaluations = nullptr);

}  // namespace sdmvs::reference
