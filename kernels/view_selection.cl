// view_selection.cl — multi-hypothesis joint view selection (ACMH/ACMMP, DESIGN §3.4).
//
// What it computes: from the photometric costs of the 8 propagated candidates against every
// source (cost[c * NUM_SOURCES + j]) and a prior from the neighbours' selected-view bits, a
// sampling probability per source; NUM_VIEW_SAMPLES Monte-Carlo draws from it give integer
// view weights. C++ twin: src/mvs/reference/view_selection_reference.{h,cpp}.
//
// Defines: NUM_SOURCES (sources of the problem, 1..32), NUM_VIEW_SAMPLES (draws, e.g. 15).

#define NUM_CANDIDATES 8
// A candidate costing more than this against a source is a bad match there; a source with
// RULED_OUT_BAD_MATCHES bad candidates gets probability 0.
#define BAD_MATCH_COST 1.2f
#define RULED_OUT_BAD_MATCHES 3

// tau(it) = 0.8 exp(-it^2 / 90): the "good match" threshold tightens with the iteration.
inline float GoodCostThreshold(int iteration) {
  return 0.8f * PortableExp(-(float)(iteration * iteration) / 90.0f);
}

// Writes weights[NUM_SOURCES]; returns their sum (0 when every source looks bad).
inline float ViewWeights(const float* cost, const float* prior, int iteration, RandomStream* rng,
                         float* weights) {
  const float tau = GoodCostThreshold(iteration);
  float prob[NUM_SOURCES];
  float total = 0.0f;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    int good = 0, bad = 0;
    float acc = 0.0f;
    for (int c = 0; c < NUM_CANDIDATES; ++c) {
      const float v = cost[c * NUM_SOURCES + j];
      if (v < tau) {
        acc += PortableExp(-v * v / 0.18f);
        ++good;
      }
      if (v > BAD_MATCH_COST) ++bad;
    }
    float p = 0.0f;
    if (good > 2 && bad < RULED_OUT_BAD_MATCHES) {
      p = acc / (float)good;
    } else if (bad < RULED_OUT_BAD_MATCHES) {
      p = PortableExp(-tau * tau / 0.32f);
    }
    prob[j] = p * prior[j];
    total += prob[j];
    weights[j] = 0.0f;
  }
  if (!(total > 0.0f)) return 0.0f;
  // Inverse-CDF draws; the running sum is compared unnormalised so no rounding can leave the
  // last bin short of 1.
  for (int draw = 0; draw < NUM_VIEW_SAMPLES; ++draw) {
    const float r = NextUniform(rng) * total;
    float cdf = 0.0f;
    int chosen = -1;
    for (int j = 0; j < NUM_SOURCES; ++j) {
      cdf += prob[j];
      if (prob[j] > 0.0f && r < cdf) {
        chosen = j;
        break;
      }
    }
    if (chosen < 0) {  // r landed on the rounding gap at the top: take the last non-zero bin
      for (int j = NUM_SOURCES - 1; j >= 0; --j) {
        if (prob[j] > 0.0f) { chosen = j; break; }
      }
    }
    weights[chosen] += 1.0f;
  }
  float sum = 0.0f;
  for (int j = 0; j < NUM_SOURCES; ++j) sum += weights[j];
  return sum;
}

// Prior per source from the 4-neighbours' selected-view bit masks: +0.9 per neighbour that
// selected it, +0.1 per neighbour that did not (neighbours outside the image add nothing).
inline void ViewPrior(__global const uint* selected, int width, int height, int x, int y,
                      float* prior) {
  for (int j = 0; j < NUM_SOURCES; ++j) prior[j] = 0.0f;
  const int nx[4] = {x, x, x - 1, x + 1};
  const int ny[4] = {y - 1, y + 1, y, y};
  for (int k = 0; k < 4; ++k) {
    if (nx[k] < 0 || nx[k] >= width || ny[k] < 0 || ny[k] >= height) continue;
    const uint bits = selected[ny[k] * width + nx[k]];
    for (int j = 0; j < NUM_SOURCES; ++j) prior[j] += ((bits >> j) & 1u) ? 0.9f : 0.1f;
  }
}
