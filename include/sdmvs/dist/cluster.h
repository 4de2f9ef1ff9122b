// Cluster: the processes of one job and how the depth stage and fusion spread work over them.
// A single-process cluster runs every task itself, in order (a plain `sdmvs run`). The MPI
// cluster (src/dist/mpi_cluster.cpp, built with SDMVS_WITH_MPI) hands tasks out from rank 0
// one at a time to whichever rank asks next, so a slow view does not stall the others; rank 0
// computes too, its dispatcher runs on a second thread. No MPI header appears here: code
// outside src/dist/ builds the same with and without MPI.
//
// Results never depend on which rank ran what: every task reads only files that the previous
// phase finished (the shared workspace is the data plane), and the RNG is keyed by seed, view,
// pixel, iteration and purpose.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sdmvs/core/error.h"

namespace sdmvs {

struct ClusterOptions {
  // Seconds a busy rank may stay silent (no heartbeat, no result) before rank 0 declares it
  // dead or hung and ends the job. Busy ranks send a heartbeat every timeout / 8 seconds.
  double timeout_seconds = 120.0;

  void Check() const;  // throws Error("--mpi_timeout ...")
};

// One unit of work of a phase: `id` is what the task function receives (a view index); the
// label names it in messages ("view_03.png (geometric 1)").
struct ClusterTask {
  int id = 0;
  std::string label;
};

// An error every rank of the job throws together, after rank 0 told them: rank 0 reports it,
// the others exit quietly, and MPI shuts down cleanly (no abort).
class JobError : public Error {
 public:
  using Error::Error;
};

class Cluster {
 public:
  virtual ~Cluster() = default;

  virtual int rank() const = 0;        // 0 plans, prints, merges and writes the reports
  virtual int size() const = 0;        // ranks in the job
  virtual int local_rank() const = 0;  // rank among the ranks on this node: picks the device
  virtual int local_size() const = 0;
  virtual std::string host() const = 0;
  bool IsRoot() const { return rank() == 0; }

  // run(id) computes one task on the rank that got it and returns a record (any bytes) for
  // rank 0. on_result(id, rank, record) is called on rank 0 only, one call at a time, as
  // records arrive (completion order). Returns on every rank once every task is done
  // everywhere: a barrier. `tasks` is read on rank 0 only. If a task throws, no further task
  // is handed out, the running ones finish, and every rank throws the same JobError (a
  // single-process cluster rethrows the original exception unchanged).
  using TaskFunction = std::function<std::string(int id)>;
  using ResultFunction = std::function<void(int id, int rank, const std::string& record)>;
  virtual void RunTasks(const std::vector<ClusterTask>& tasks, const TaskFunction& run,
                        const ResultFunction& on_result) = 0;

  // Rank 0's `text` on every rank.
  virtual std::string Broadcast(const std::string& text) = 0;
  // On rank 0: every rank's `text`, by rank; elsewhere: empty.
  virtual std::vector<std::string> Gather(const std::string& text) = 0;
  // Ends the whole job at once with exit code `code` after an error that only this rank saw
  // (the others may be waiting for it). Does not return.
  [[noreturn]] virtual void Abort(int code) = 0;
};

// Runs `work` on rank 0 only; the others wait. If it throws, every rank throws: the original
// exception in a single process, a JobError with its message on every rank of an MPI job.
void RunOnRoot(Cluster& cluster, const std::function<void()>& work);

// Runs `work` on every rank. If it throws on any rank, every rank throws: the original
// exception in a single process, else a JobError with the lowest failing rank's message. For
// steps every rank does alike (loading the workspace, choosing the device): a failure then ends
// the job with one message and a clean MPI shutdown instead of an abort.
void RunOnEveryRank(Cluster& cluster, const std::function<void()>& work);

// Every task on this process, in the given order.
std::unique_ptr<Cluster> MakeSingleProcessCluster();

// True when this sdmvs was built with SDMVS_WITH_MPI.
bool MpiBuilt();

// True when the environment says an MPI launcher started this process: OMPI_COMM_WORLD_SIZE
// (mpirun), PMI_SIZE or PMIX_RANK (srun --mpi=pmi2|pmix, other PMI launchers) or
// SLURM_STEP_NUM_TASKS > 1 (an srun step of several tasks). 0 when none says so.
int LaunchedRanks();
// This process's rank according to the launcher's environment, 0 when there is none; used
// before MPI is started (e.g. to print a usage error once, not once per rank).
int LaunchedRank();

// Starts MPI (MPI_Init_thread) and returns the world as a Cluster; MPI shuts down when it is
// destroyed. Throws Error when sdmvs was built without MPI or MPI cannot start.
std::unique_ptr<Cluster> StartMpiCluster(const ClusterOptions& options);

// `--device` may list devices, comma-separated ("gpu:0,gpu:1", "0:0,0:1", "cpu"): rank r of
// a node takes entry r mod count, so one rank per device with one rank per GPU.
std::string DeviceSpecForRank(const std::string& device_list, int local_rank);

}  // namespace sdmvs
