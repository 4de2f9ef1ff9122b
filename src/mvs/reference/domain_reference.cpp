#include "mvs/reference/domain_reference.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdlib>

#include "mvs/reference/cost_reference.h"

namespace sdmvs::reference {

namespace {

const int kAcmmpNearUp[7][2] = {{0, -1}, {-1, -2}, {1, -2}, {-2, -3}, {2, -3}, {-3, -4}, {3, -4}};

Int2 AcmmpOffset(int d, int k) {
  int a, b;
  if (d < 4) {
    a = kAcmmpNearUp[k][0];
    b = kAcmmpNearUp[k][1];
  } else {
    a = 0;
    b = -(3 + 2 * k);
  }
  switch (d & 3) {
    case 0: return {a, b};
    case 1: return {a, -b};
    case 2: return {b, a};
    default: return {-b, a};
  }
}

float Length(Float2 e) { return std::sqrt(e.x * e.x + e.y * e.y); }

}  // namespace

int BranchCount(Float2 e) {
  const float major = std::fmax(std::fabs(e.x), std::fabs(e.y));
  return major >= 1.0f ? static_cast<int>((major + 1.0f) * 0.5f) : 0;
}

Int2 BranchOffset(Float2 e, int i) {
  const float m = static_cast<float>(2 * i + 1);
  if (std::fabs(e.x) >= std::fabs(e.y)) {
    const int minor = static_cast<int>(std::rint(m * e.y / std::fabs(e.x)));
    return {e.x < 0.0f ? -(2 * i + 1) : 2 * i + 1, minor};
  }
  const int minor = static_cast<int>(std::rint(m * e.x / std::fabs(e.y)));
  return {minor, e.y < 0.0f ? -(2 * i + 1) : 2 * i + 1};
}

Int2 ToLevelZero(Int2 o, int level) {
  Int2 q{o.x * (1 << level), o.y * (1 << level)};
  if (((q.x + q.y) & 1) == 0) {
    if (std::abs(q.x) >= std::abs(q.y)) {
      q.x += q.x < 0 ? -1 : 1;
    } else {
      q.y += q.y < 0 ? -1 : 1;
    }
  }
  return q;
}

std::array<Float2, 8> BranchEnds(const std::array<uint8_t, 4>& b, int patch_side) {
  const float dl = b[0], dr = b[1], du = b[2], dd = b[3];
  const float sum = dl + dr + du + dd;
  const float L = static_cast<float>(patch_side);
  float Lh = L, Lv = L;
  if (sum > 0.0f) {
    const std::array<float, 2> sides = DeformedSides(b, L, 3.0f);
    Lh = sides[0];
    Lv = sides[1];
  }
  const float ll = dl + dr > 0.0f ? dl / (dl + dr) * Lh : 0.5f * Lh;
  const float lr = Lh - ll;
  const float lu = du + dd > 0.0f ? du / (du + dd) * Lv : 0.5f * Lv;
  const float ld = Lv - lu;
  return {Float2{0.0f, -lu}, Float2{0.0f, ld}, Float2{-ll, 0.0f}, Float2{lr, 0.0f},
          Float2{-ll, -lu}, Float2{lr, ld},   Float2{lr, -lu},  Float2{-ll, ld}};
}

int CandidatesWithin(Float2 e, float shift) {
  const float len = Length(e);
  const float major = std::fmax(std::fabs(e.x), std::fabs(e.y));
  if (!(len > 0.0f) || !(shift > 0.0f)) return 0;
  const int j = static_cast<int>(std::floor((shift * major / len - 1.0f) * 0.5f)) + 1;
  return std::clamp(j, 0, BranchCount(e));
}

DomainPart MakeDomainPart(const std::array<Float2, 8>& ends, int d, int level, bool deformed) {
  DomainPart part;
  part.level = level;
  if (!deformed) {
    part.own_start = d;
    part.own_n = d < 4 ? 7 : 11;
    return part;
  }
  const int opp = d ^ 1;
  const float a = Length(ends[d]), b = Length(ends[opp]);
  part.own_end = ends[d];
  part.opp_end = ends[opp];
  part.own_n = BranchCount(ends[d]);
  part.own_start = a > b ? CandidatesWithin(ends[d], 0.5f * (a - b)) : 0;
  part.opp_take = b > a ? CandidatesWithin(ends[opp], 0.5f * (b - a)) : 0;
  return part;
}

int DomainPartCount(const DomainPart& part, bool deformed) {
  return deformed ? part.own_n - part.own_start + part.opp_take : part.own_n;
}

Int2 DomainPartOffset(const DomainPart& part, int k, bool deformed) {
  if (!deformed) return ToLevelZero(AcmmpOffset(part.own_start, k), part.level);
  const int own = part.own_n - part.own_start;
  const Int2 o = k < own ? BranchOffset(part.own_end, part.own_start + k)
                         : BranchOffset(part.opp_end, k - own);
  return ToLevelZero(o, part.level);
}

std::vector<int> DomainArgmin(const std::vector<float>& costs, int width, int height,
                              const std::vector<uint16_t>& labels, const DomainLevels& levels,
                              const DomainSettings& settings, int color,
                              const std::vector<uint32_t>* evaluations) {
  std::vector<int> winners(static_cast<size_t>(width) * height * 8, -2);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (((x + y) & 1) != color) continue;
      const int center = y * width + x;
      if (evaluations && (*evaluations)[center] == 0) {
        std::fill(winners.begin() + 8 * center, winners.begin() + 8 * center + 8, -1);
        continue;
      }
      std::vector<DomainPart> parts;
      for (int level = 0; level < settings.scales; ++level) {
        std::array<Float2, 8> ends{};
        if (settings.deformed) {
          const int lx = std::min(x >> level, levels.width[level] - 1);
          const int ly = std::min(y >> level, levels.height[level] - 1);
          ends = BranchEnds(levels.boundaries[level][ly * levels.width[level] + lx], settings.patch_side);
        }
        for (int d = 0; d < 8; ++d) parts.push_back(MakeDomainPart(ends, d, level, settings.deformed));
      }
      for (int d = 0; d < 8; ++d) {
        int best = -1;
        float best_cost = FLT_MAX;
        for (int level = 0; level < settings.scales; ++level) {
          const DomainPart& part = parts[level * 8 + d];
          const int n = DomainPartCount(part, settings.deformed);
          for (int k = 0; k < n; ++k) {
            const Int2 o = DomainPartOffset(part, k, settings.deformed);
            const int xx = x + o.x, yy = y + o.y;
            if (xx < 0 || xx >= width || yy < 0 || yy >= height) continue;
            const int c = yy * width + xx;
            if (settings.deformed && labels[c] != labels[center]) continue;
            if (costs[c] < best_cost) {
              best_cost = costs[c];
              best = c;
            }
          }
        }
        winners[8 * center + d] = best;
      }
    }
  }
  return winners;
}

}  // namespace sdmvs::reference
