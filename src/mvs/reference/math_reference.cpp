#include "mvs/reference/math_reference.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace sdmvs::reference {

float PortableExp(float x) {
  if (!(x >= -86.0f)) return x < -86.0f ? 0.0f : x;
  if (x > 88.0f) return std::numeric_limits<float>::infinity();
  const float n = std::rint(x * 1.44269502f);
  const float r = (x - n * 0.693115234375f) - n * 3.19461833e-05f;
  float p = 1.98412701e-04f;  // 1/7!
  p = p * r + 1.38888892e-03f;
  p = p * r + 8.33333377e-03f;
  p = p * r + 4.16666679e-02f;
  p = p * r + 1.66666672e-01f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const uint32_t bits = static_cast<uint32_t>(static_cast<int>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  return p * scale;
}

SinCos PortableSinCos(float x) {
  const float k = std::rint(x * 0.636619747f);
  const float r = ((x - k * 1.5703125f) - k * 4.83751297e-04f) - k * 7.54979013e-08f;
  const float r2 = r * r;
  float s = 2.75573188e-06f;  // 1/9!
  s = s * r2 - 1.98412701e-04f;
  s = s * r2 + 8.33333377e-03f;
  s = s * r2 - 1.66666672e-01f;
  s = s * r2 * r + r;
  float c = -2.75573200e-07f;  // -1/10!
  c = c * r2 + 2.48015876e-05f;
  c = c * r2 - 1.38888892e-03f;
  c = c * r2 + 4.16666679e-02f;
  c = c * r2 - 0.5f;
  c = c * r2 + 1.0f;
  switch (static_cast<int>(k) & 3) {
    case 0: return {s, c};
    case 1: return {c, -s};
    case 2: return {-s, -c};
    default: return {-c, s};
  }
}

}  // namespace sdmvs::reference
