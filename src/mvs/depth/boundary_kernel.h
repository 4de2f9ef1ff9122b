// Boundary distances (DESIGN §3.2) on an OpenCL device: kernels/boundary.cl's two kernels
// (BoundaryDistancesRows / BoundaryDistancesColumns). The scalar twin is
// sdmvs/seg/boundary_distances.h.
#pragma once
#include "cl/context.h"
#include "sdmvs/seg/boundary_distances.h"

namespace sdmvs {

// Enqueues the kernels on `labels` (ushort) writing `distances` (uchar4) for the width x height
// tile whose pixel (x, y) is element offset + y * pitch + x of both buffers (the PatchMatch
// atlas keeps them on the device). Elements outside the tile are left untouched. Does not wait
// for completion.
void EnqueueBoundaryDistances(ocl::ClContext& context, const cl::Buffer& labels,
                              const cl::Buffer& distances, int width, int height, int offset,
                              int pitch);

// The whole map on the device of `context`, bit-identical to BoundaryDistancesReference. Throws
// Error for an empty or inconsistent map and for OpenCL failures (naming the kernel).
BoundaryDistanceMap ComputeBoundaryDistances(ocl::ClContext& context, const LabelMap& map);

}  // namespace sdmvs
