// Built instead of mpi_cluster.cpp when SDMVS_WITH_MPI is off: --mpi and mpirun launches get a
// clear error instead of every rank silently redoing the whole job.
#include "sdmvs/dist/cluster.h"

namespace sdmvs {

bool MpiBuilt() { return false; }

std::unique_ptr<Cluster> StartMpiCluster(const ClusterOptions&) {
  throw Error(
      "this sdmvs was built without MPI (SDMVS_WITH_MPI=OFF): install libopenmpi-dev and "
      "rebuild, or run without --mpi / mpirun / srun (--views i:j shards without MPI)");
}

}  // namespace sdmvs
