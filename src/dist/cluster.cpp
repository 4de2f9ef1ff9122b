// The parts of the cluster that need no MPI: the single-process schedule, launcher detection
// from the environment and the per-rank device choice.
#include "sdmvs/dist/cluster.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace sdmvs {
namespace {

// A non-negative decimal environment variable, -1 when unset or not a number.
int EnvInt(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return -1;
  char* end = nullptr;
  const long parsed = std::strtol(value, &end, 10);
  if (*end != '\0' || parsed < 0 || parsed > 1000000) return -1;
  return static_cast<int>(parsed);
}

class SingleProcessCluster final : public Cluster {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  int local_rank() const override { return 0; }
  int local_size() const override { return 1; }
  std::string host() const override {
    char name[256] = {};
    if (gethostname(name, sizeof(name) - 1) != 0) return "localhost";
    return name;
  }

  void RunTasks(const std::vector<ClusterTask>& tasks, const TaskFunction& run,
                const ResultFunction& on_result) override {
    for (const ClusterTask& task : tasks) on_result(task.id, 0, run(task.id));
  }
  std::string Broadcast(const std::string& text) override { return text; }
  std::vector<std::string> Gather(const std::string& text) override { return {text}; }
  [[noreturn]] void Abort(int code) override { std::exit(code); }
};

}  // namespace

void ClusterOptions::Check() const {
  std::ostringstream value;
  value << timeout_seconds;
  Require(std::isfinite(timeout_seconds) && timeout_seconds >= 1 && timeout_seconds <= 86400,
          "--mpi_timeout " + value.str() + ": must be 1..86400 seconds");
}

void RunOnRoot(Cluster& cluster, const std::function<void()>& work) {
  if (cluster.size() == 1) {
    work();
    return;
  }
  std::string error;
  if (cluster.IsRoot()) {
    try {
      work();
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "unknown error on rank 0";
    }
  }
  error = cluster.Broadcast(error);
  if (!error.empty()) throw JobError(error);
}

void RunOnEveryRank(Cluster& cluster, const std::function<void()>& work) {
  if (cluster.size() == 1) {
    work();
    return;
  }
  std::string error;
  try {
    work();
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "unknown error";
  }
  std::string first;
  const std::vector<std::string> errors = cluster.Gather(error);
  for (size_t r = 0; r < errors.size() && first.empty(); ++r) {
    if (!errors[r].empty()) first = (r == 0 ? "" : "rank " + std::to_string(r) + ": ") + errors[r];
  }
  first = cluster.Broadcast(first);
  if (!first.empty()) throw JobError(first);
}

std::unique_ptr<Cluster> MakeSingleProcessCluster() {
  return std::make_unique<SingleProcessCluster>();
}

int LaunchedRanks() {
  // mpirun sets OMPI_COMM_WORLD_SIZE even for -np 1: the user asked for MPI.
  const int ompi = EnvInt("OMPI_COMM_WORLD_SIZE");
  if (ompi >= 1) return ompi;
  const int pmi = EnvInt("PMI_SIZE");
  if (pmi >= 1) return pmi;
  // A batch script's own shell has SLURM_PROCID too, so only a step of several tasks counts.
  const int slurm = EnvInt("SLURM_STEP_NUM_TASKS");
  if (slurm > 1) return slurm;
  if (EnvInt("PMIX_RANK") >= 0) return std::max(1, EnvInt("PMIX_SIZE"));
  return 0;
}

int LaunchedRank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK", "SLURM_PROCID"}) {
    const int rank = EnvInt(name);
    if (rank >= 0) return rank;
  }
  return 0;
}

std::string DeviceSpecForRank(const std::string& device_list, int local_rank) {
  std::vector<std::string> specs;
  std::stringstream list(device_list);
  std::string spec;
  while (std::getline(list, spec, ',')) {
    if (!spec.empty()) specs.push_back(spec);
  }
  if (specs.empty()) return device_list;
  return specs[static_cast<size_t>(std::max(0, local_rank)) % specs.size()];
}

}  // namespace sdmvs
