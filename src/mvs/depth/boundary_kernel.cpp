// ComputeBoundaryDistances / EnqueueBoundaryDistances: kernels/boundary.cl on a ClContext.
#include <algorithm>
#include <string>

#include "sdmvs/core/error.h"
#include "sdmvs/seg/boundary_distances.h"
#include "mvs/depth/boundary_kernel.h"

namespace sdmvs {
namespace {

// One work-item per row / column; rows are few, so small groups keep every compute unit busy.
size_t LocalSize(ocl::ClContext& context, cl::Kernel& kernel) {
  const size_t kernel_max = kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(context.device());
  return std::max<size_t>(1, std::min<size_t>(64, kernel_max));
}

size_t RoundUp(size_t value, size_t multiple) { return (value + multiple - 1) / multiple * multiple; }

}  // namespace

void EnqueueBoundaryDistances(ocl::ClContext& context, const cl::Buffer& labels,
                              const cl::Buffer& distances, int width, int height, int offset,
                              int pitch) {
  Require(width > 0 && height > 0 && offset >= 0 && pitch >= width,
          "boundary distances: bad tile " + std::to_string(width) + "x" + std::to_string(height) +
              " at offset " + std::to_string(offset) + ", pitch " + std::to_string(pitch));
  cl::Program& program = context.Program({"boundary.cl"}, "-cl-std=CL1.2");
  cl::Kernel rows = context.Kernel(program, "BoundaryDistancesRows");
  cl::Kernel columns = context.Kernel(program, "BoundaryDistancesColumns");
  size_t local_rows = 1, local_columns = 1;
  try {
    for (cl::Kernel* kernel : {&rows, &columns}) {
      kernel->setArg(0, labels);
      kernel->setArg(1, distances);
      kernel->setArg(2, width);
      kernel->setArg(3, height);
      kernel->setArg(4, offset);
      kernel->setArg(5, pitch);
    }
    local_rows = LocalSize(context, rows);
    local_columns = LocalSize(context, columns);
  } catch (const cl::Error& e) {
    context.Fail(e, "setting up the boundary distance kernels");
  }
  context.Launch(rows, cl::NDRange(RoundUp(height, local_rows)), cl::NDRange(local_rows));
  context.Launch(columns, cl::NDRange(RoundUp(width, local_columns)), cl::NDRange(local_columns));
}

BoundaryDistanceMap ComputeBoundaryDistances(ocl::ClContext& context, const LabelMap& map) {
  const size_t n = static_cast<size_t>(map.width) * map.height;
  Require(map.width > 0 && map.height > 0 && map.labels.size() == n,
          "boundary distances: label map of " + std::to_string(map.width) + "x" +
              std::to_string(map.height) + " with " + std::to_string(map.labels.size()) + " labels");
  const size_t label_bytes = n * sizeof(cl_ushort);
  const size_t distance_bytes = n * sizeof(cl_uchar4);
  cl::Buffer labels = context.Allocate(label_bytes, "instance labels", CL_MEM_READ_ONLY);
  cl::Buffer distances = context.Allocate(distance_bytes, "boundary distances", CL_MEM_READ_WRITE);
  struct ReleaseGuard {
    ocl::ClContext& context;
    size_t bytes;
    ~ReleaseGuard() { context.Release(bytes); }
  } guard{context, label_bytes + distance_bytes};

  BoundaryDistanceMap result(n);
  try {
    context.queue().enqueueWriteBuffer(labels, CL_FALSE, 0, label_bytes, map.labels.data());
    EnqueueBoundaryDistances(context, labels, distances, map.width, map.height, 0, map.width);
    context.queue().enqueueReadBuffer(distances, CL_TRUE, 0, distance_bytes, result.front().data());
  } catch (const cl::Error& e) {
    context.Fail(e, "boundary distances of a " + std::to_string(map.width) + "x" +
                        std::to_string(map.height) + " label map");
  }
  return result;
}

}  // namespace sdmvs
