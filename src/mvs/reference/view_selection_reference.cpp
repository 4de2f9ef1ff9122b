#include "mvs/reference/view_selection_reference.h"

#include <algorithm>
#include <cmath>

#include "mvs/reference/math_reference.h"

namespace sdmvs::reference {

float GoodCostThreshold(int iteration) {
  return 0.8f * PortableExp(-static_cast<float>(iteration * iteration) / 90.0f);
}

float ViewWeights(const std::vector<float>& cost, const std::vector<float>& prior,
                  int num_sources, int num_draws, int iteration, RandomStream* rng,
                  std::vector<float>* weights) {
  const float tau = GoodCostThreshold(iteration);
  std::vector<float> prob(num_sources, 0.0f);
  weights->assign(num_sources, 0.0f);
  float total = 0.0f;
  for (int j = 0; j < num_sources; ++j) {
    int good = 0, bad = 0;
    float acc = 0.0f;
    for (int c = 0; c < kNumCandidates; ++c) {
      const float v = cost[c * num_sources + j];
      if (v < tau) {
        acc += PortableExp(-v * v / 0.18f);
        ++good;
      }
      if (v > kBadMatchCost) ++bad;
    }
    float p = 0.0f;
    if (good > 2 && bad < kRuledOutBadMatches) {
      p = acc / static_cast<float>(good);
    } else if (bad < kRuledOutBadMatches) {
      p = PortableExp(-tau * tau / 0.32f);
    }
    prob[j] = p * prior[j];
    total += prob[j];
  }
  if (!(total > 0.0f)) return 0.0f;
  for (int draw = 0; draw < num_draws; ++draw) {
    const float r = rng->NextUniform() * total;
    float cdf = 0.0f;
    int chosen = -1;
    for (int j = 0; j < num_sources; ++j) {
      cdf += prob[j];
      if (prob[j] > 0.0f && r < cdf) {
        chosen = j;
        break;
      }
    }
    if (chosen < 0) {
      for (int j = num_sources - 1; j >= 0; --j) {
        if (prob[j] > 0.0f) {
          chosen = j;
          break;
        }
      }
    }
    (*weights)[chosen] += 1.0f;
  }
  float sum = 0.0f;
  for (float w : *weights) sum += w;
  return sum;
}

std::vector<float> ViewPrior(const uint32_t* selected, int width, int height, int x, int y,
                             int num_sources) {
  std::vector<float> prior(num_sources, 0.0f);
  const int nx[4] = {x, x, x - 1, x + 1};
  const int ny[4] = {y - 1, y + 1, y, y};
  for (int k = 0; k < 4; ++k) {
    if (nx[k] < 0 || nx[k] >= width || ny[k] < 0 || ny[k] >= height) continue;
    const uint32_t bits = selected[ny[k] * width + nx[k]];
    for (int j = 0; j < num_sources; ++j) prior[j] += ((bits >> j) & 1u) ? 0.9f : 0.1f;
  }
  return prior;
}

float CheckerboardMedian(const std::vector<float>& values) {
  std::vector<float> v = values;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return (n & 1) ? v[n / 2] : 0.5f * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace sdmvs::reference
