// Scalar C++ twin of the counter-based RNG in kernels/common.cl (Philox4x32-10 and the
// per-(view, pixel, iteration, purpose) stream). Bit-exact with the kernel on every device.
#pragma once
#include <array>
#include <cstdint>

namespace sdmvs::reference {

using Uint4 = std::array<uint32_t, 4>;

Uint4 Philox4x32(Uint4 counter, std::array<uint32_t, 2> key);
float UniformFromBits(uint32_t bits);

class RandomStream {
 public:
  RandomStream(uint32_t seed_lo, uint32_t seed_hi, uint32_t view, uint32_t pixel,
               uint32_t iteration, uint32_t purpose);
  float NextUniform();

 private:
  Uint4 counter_;
  std::array<uint32_t, 2> key_;
  Uint4 block_{};
  int used_ = 4;
};

}  // namespace sdmvs::reference
