// Scalar C++ twins of the portable math in kernels/common.cl (PortableExp, PortableSinCos): the
// same IEEE-754 operations in the same order (this folder is built with -ffp-contract=off), so
// host and device compute identical bits where the device rounds division and sqrt correctly.
#pragma once

namespace sdmvs::reference {

// e^x to ~2 ulps; 0 below -86, +inf above 88, NaN stays NaN.
float PortableExp(float x);

struct SinCos {
  float sin = 0, cos = 1;
};
// sin x and cos x to a few ulps for |x| <= 1000.
SinCos PortableSinCos(float x);

}  // namespace sdmvs::reference
