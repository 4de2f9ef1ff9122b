// Device-side boundary distances on buffers that stay on the device (for the PatchMatch atlas):
// enqueues kernels/boundary.cl's two kernels on `labels` (ushort) writing `distances` (uchar4)
// for the width x height tile whose pixel (x, y) is element offset + y * pitch + x of both
// buffers. Elements outside the tile are left untouched. Does not wait for completion.
#pragma once
#include "cl/context.h"

namespace sdmvs {

void EnqueueBoundaryDistances(ocl::ClContext& context, const cl::Buffer& labels,
                              const cl::Buffer& distances, int width, int height, int offset,
                              int pitch);

}  // namespace sdmvs
