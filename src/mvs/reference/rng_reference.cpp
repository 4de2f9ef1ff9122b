#include "mvs/reference/rng_reference.h"

namespace sdmvs::reference {

Uint4 Philox4x32(Uint4 c, std::array<uint32_t, 2> key) {
  for (int round = 0; round < 10; ++round) {
    const uint64_t p0 = static_cast<uint64_t>(0xD2511F53u) * c[0];
    const uint64_t p1 = static_cast<uint64_t>(0xCD9E8D57u) * c[2];
    const uint32_t hi0 = static_cast<uint32_t>(p0 >> 32), lo0 = static_cast<uint32_t>(p0);
    const uint32_t hi1 = static_cast<uint32_t>(p1 >> 32), lo1 = static_cast<uint32_t>(p1);
    c = {hi1 ^ c[1] ^ key[0], lo1, hi0 ^ c[3] ^ key[1], lo0};
    key[0] += 0x9E3779B9u;
    key[1] += 0xBB67AE85u;
  }
  return c;
}

float UniformFromBits(uint32_t bits) {
  return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f);
}

RandomStream::RandomStream(uint32_t seed_lo, uint32_t seed_hi, uint32_t view, uint32_t pixel,
                           uint32_t iteration, uint32_t purpose)
    : counter_{pixel, iteration, purpose << 16, view}, key_{seed_lo, seed_hi} {}

float RandomStream::NextUniform() {
  if (used_ == 4) {
    block_ = Philox4x32(counter_, key_);
    counter_[2] += 1u;
    used_ = 0;
  }
  return UniformFromBits(block_[used_++]);
}

}  // namespace sdmvs::reference
