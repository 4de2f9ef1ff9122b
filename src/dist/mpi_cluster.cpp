// The MPI cluster (built with SDMVS_WITH_MPI): a master-worker protocol over point-to-point
// messages on a duplicate of MPI_COMM_WORLD.
//
//   worker -> rank 0   READY                 first request of a phase
//                      DONE   <pos><record>  the task at position pos finished; next, please
//                      FAILED <pos><what>    it threw; next, please
//                      HEARTBEAT             every timeout/8 s while a task runs
//   rank 0 -> worker   ASSIGN {pos, id}      the next task, or pos = -1: nothing left
//
// Rank 0 computes tasks too (with one rank per device, a master-only rank 0 would leave its
// device idle or need N+1 ranks for N devices); its dispatcher is a second thread that polls
// with MPI_Iprobe so that it can also watch the heartbeats. At most one thread calls MPI at any
// time (the compute threads never do), which MPI_THREAD_SERIALIZED allows. A phase ends with a
// broadcast of its outcome from rank 0, which also is the barrier the geometric passes need.
// An MPI library without MPI_THREAD_SERIALIZED (rare) gets a rank 0 that only dispatches, and
// no heartbeats (so no silence timeout).
//
// Faults: a rank that dies makes mpirun (and srun --kill-on-bad-exit) end the job with SIGTERM;
// rank 0 then prints one line saying so. Under a launcher that lets the job run on, rank 0
// notices that the rank fell silent (no heartbeat for --mpi_timeout seconds), names it and
// aborts the job. Nothing is lost either way: every output file is renamed into place only
// when complete, and a rerun skips the view passes that are done.
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <thread>

#include "sdmvs/dist/cluster.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;

enum Tag : int { kTagReady = 1, kTagDone = 2, kTagFailed = 3, kTagHeartbeat = 4, kTagAssign = 5 };

void Check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING] = {};
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(std::string("MPI: ") + what + " failed: " + std::string(text, length));
}

// Rank 0's SIGTERM handler: mpirun and srun stop the remaining ranks with SIGTERM when one rank
// dies; without this line the user would only see the launcher's banner.
void OnTerminate(int) {
  static const char kMessage[] =
      "error: sdmvs rank 0: the job was stopped from outside (SIGTERM: mpirun / srun end the whole "
      "job when a rank dies or on Ctrl-C); rerun the same command to resume from the view passes "
      "already written\n";
  ssize_t ignored = write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  (void)ignored;
  _exit(1);
}

std::string WithPosition(int32_t pos, const std::string& body) {
  std::string message(sizeof(pos), '\0');
  std::memcpy(message.data(), &pos, sizeof(pos));
  return message + body;
}

class MpiCluster final : public Cluster {
 public:
  explicit MpiCluster(const ClusterOptions& options) : options_(options) {
    options_.Check();
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (initialized) throw Error("MPI: already initialised in this process");
    int provided = MPI_THREAD_SINGLE;
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS) {
      throw Error("MPI: MPI_Init_thread failed (is this process started by mpirun or srun?)");
    }
    threaded_ = provided >= MPI_THREAD_SERIALIZED;
    // A private communicator: errors come back as codes (thrown as Error, the CLI then aborts
    // the job with a message) instead of Open MPI's default abort without one.
    Check(MPI_Comm_dup(MPI_COMM_WORLD, &comm_), "MPI_Comm_dup");
    Check(MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN), "MPI_Comm_set_errhandler");
    Check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
    Check(MPI_Comm_size(comm_, &size_), "MPI_Comm_size");
    Check(MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node_),
          "MPI_Comm_split_type");
    Check(MPI_Comm_rank(node_, &local_rank_), "MPI_Comm_rank(node)");
    Check(MPI_Comm_size(node_, &local_size_), "MPI_Comm_size(node)");
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int length = 0;
    Check(MPI_Get_processor_name(name, &length), "MPI_Get_processor_name");
    host_.assign(name, length);
    if (rank_ == 0) previous_sigterm_ = std::signal(SIGTERM, OnTerminate);
  }

  ~MpiCluster() override {
    if (rank_ == 0 && previous_sigterm_ != SIG_ERR) std::signal(SIGTERM, previous_sigterm_);
    MPI_Comm_free(&node_);
    MPI_Comm_free(&comm_);
    MPI_Finalize();
  }

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local_rank() const override { return local_rank_; }
  int local_size() const override { return local_size_; }
  std::string host() const override { return host_; }

  void RunTasks(const std::vector<ClusterTask>& tasks, const TaskFunction& run,
                const ResultFunction& on_result) override {
    std::string error;
    if (rank_ == 0) {
      error = RunAsRoot(tasks, run, on_result);
    } else {
      RunAsWorker(run);
    }
    error = Broadcast(error);
    if (!error.empty()) throw JobError(error);
  }

  std::string Broadcast(const std::string& text) override {
    unsigned long long length = text.size();
    Check(MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_), "MPI_Bcast");
    std::string result = rank_ == 0 ? text : std::string(length, '\0');
    if (length > 0) {
      Require(length <= static_cast<unsigned long long>(INT_MAX), "MPI: broadcast too large");
      Check(MPI_Bcast(result.data(), static_cast<int>(length), MPI_CHAR, 0, comm_), "MPI_Bcast");
    }
    return result;
  }

  std::vector<std::string> Gather(const std::string& text) override {
    Require(text.size() <= static_cast<size_t>(INT_MAX), "MPI: gather too large");
    int length = static_cast<int>(text.size());
    std::vector<int> lengths(rank_ == 0 ? size_ : 0);
    Check(MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, comm_), "MPI_Gather");
    std::vector<int> offsets(lengths.size());
    long long total = 0;
    for (size_t r = 0; r < lengths.size(); ++r) {
      offsets[r] = static_cast<int>(total);
      total += lengths[r];
    }
    Require(total <= INT_MAX, "MPI: gather too large");
    std::string all(static_cast<size_t>(total), '\0');
    Check(MPI_Gatherv(text.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(),
                      MPI_CHAR, 0, comm_),
          "MPI_Gatherv");
    std::vector<std::string> result;
    for (size_t r = 0; r < lengths.size(); ++r)
      result.push_back(all.substr(offsets[r], lengths[r]));
    return result;
  }

  [[noreturn]] void Abort(int code) override {
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
  }

 private:
  // What rank 0's two threads share during a phase; on_result runs under the same lock.
  struct Phase {
    std::mutex mutex;
    size_t next = 0;
    bool stop = false;
    size_t error_pos = SIZE_MAX;  // the failed task earliest in the plan wins: deterministic
    std::string error;
  };

  // Rank 0's view of one worker during a phase.
  struct Worker {
    bool asked = false;  // sent READY this phase
    int pos = -1;        // position of the task it is running, -1 when idle
    Clock::time_point last_heard;
  };

  double HeartbeatSeconds() const { return std::max(0.05, options_.timeout_seconds / 8.0); }

  std::string Where(int rank) const {
    return size_ > 1 ? " on rank " + std::to_string(rank) : std::string();
  }

  std::string RunAsRoot(const std::vector<ClusterTask>& tasks, const TaskFunction& run,
                        const ResultFunction& on_result) {
    Phase phase;
    auto pop = [&]() -> int {
      std::lock_guard<std::mutex> lock(phase.mutex);
      if (phase.stop || phase.next >= tasks.size()) return -1;
      return static_cast<int>(phase.next++);
    };
    auto fail = [&](size_t pos, int rank, const std::string& what) {
      phase.stop = true;
      if (pos < phase.error_pos) {
        phase.error_pos = pos;
        phase.error = size_ > 1 ? tasks[pos].label + Where(rank) + ": " + what : what;
      }
    };
    auto deliver = [&](size_t pos, int rank, const std::string& record) {
      std::lock_guard<std::mutex> lock(phase.mutex);
      try {
        on_result(tasks[pos].id, rank, record);
      } catch (const std::exception& e) {
        fail(pos, rank, e.what());
      }
    };
    auto fail_locked = [&](size_t pos, int rank, const std::string& what) {
      std::lock_guard<std::mutex> lock(phase.mutex);
      fail(pos, rank, what);
    };

    std::thread dispatcher;
    if (size_ > 1) {
      auto dispatch = [&]() {
        try {
          Dispatch(tasks, pop, deliver, fail_locked);
        } catch (const std::exception& e) {
          // An MPI failure of the protocol itself: the workers cannot be released cleanly.
          std::fprintf(stderr, "error: sdmvs rank 0: %s\n", e.what());
          Abort(1);
        }
      };
      if (threaded_) {
        dispatcher = std::thread(dispatch);
      } else {
        dispatch();  // without thread support rank 0 only dispatches
      }
    }
    if (threaded_ || size_ == 1) {
      for (int pos = pop(); pos >= 0; pos = pop()) {
        std::string record;
        try {
          record = run(tasks[pos].id);
        } catch (const std::exception& e) {
          fail_locked(pos, 0, e.what());
          continue;
        }
        deliver(pos, 0, record);
      }
    }
    if (dispatcher.joinable()) dispatcher.join();
    return phase.error;
  }

  template <typename Pop, typename Deliver, typename Fail>
  void Dispatch(const std::vector<ClusterTask>& tasks, Pop& pop, Deliver& deliver, Fail& fail) {
    const Clock::time_point start = Clock::now();
    std::vector<Worker> workers(size_);
    for (Worker& w : workers) w.last_heard = start;
    int active = size_ - 1;
    auto pause = std::chrono::microseconds(100);
    while (active > 0) {
      int flag = 0;
      MPI_Status status;
      Check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm_, &flag, &status), "MPI_Iprobe");
      if (!flag) {
        if (threaded_) CheckSilence(tasks, workers);  // without threads there are no heartbeats
        std::this_thread::sleep_for(pause);
        pause = std::min(pause * 2, std::chrono::microseconds(10000));
        continue;
      }
      pause = std::chrono::microseconds(100);
      int count = 0;
      Check(MPI_Get_count(&status, MPI_CHAR, &count), "MPI_Get_count");
      std::string body(static_cast<size_t>(count), '\0');
      Check(MPI_Recv(body.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, comm_,
                     MPI_STATUS_IGNORE),
            "MPI_Recv");
      const int from = status.MPI_SOURCE;
      Worker& worker = workers[from];
      worker.last_heard = Clock::now();
      if (status.MPI_TAG == kTagHeartbeat) continue;
      if (status.MPI_TAG == kTagReady) {
        worker.asked = true;
      } else if (status.MPI_TAG == kTagDone || status.MPI_TAG == kTagFailed) {
        int32_t pos = -1;
        Require(body.size() >= sizeof(pos), "MPI: short message from rank " + std::to_string(from));
        std::memcpy(&pos, body.data(), sizeof(pos));
        Require(pos >= 0 && static_cast<size_t>(pos) < tasks.size() && pos == worker.pos,
                "MPI: rank " + std::to_string(from) + " reported a task it was not given");
        const std::string payload = body.substr(sizeof(pos));
        if (status.MPI_TAG == kTagDone) {
          deliver(static_cast<size_t>(pos), from, payload);
        } else {
          fail(static_cast<size_t>(pos), from, payload);
        }
      } else {
        throw Error("MPI: unexpected message tag " + std::to_string(status.MPI_TAG) +
                    " from rank " + std::to_string(from));
      }
      const int next = pop();
      int assignment[2] = {next, next >= 0 ? tasks[next].id : -1};
      Check(MPI_Send(assignment, 2, MPI_INT, from, kTagAssign, comm_), "MPI_Send");
      worker.pos = next;
      if (next < 0) --active;
    }
  }

  // A worker that is running a task and has not been heard from for the timeout is dead or
  // hung; so is one that never asked for work in a phase. Either way the job cannot finish.
  void CheckSilence(const std::vector<ClusterTask>& tasks, const std::vector<Worker>& workers) {
    const Clock::time_point now = Clock::now();
    for (int r = 1; r < size_; ++r) {
      const auto& w = workers[r];
      const bool waiting_for_it = w.pos >= 0 || !w.asked;
      if (!waiting_for_it) continue;
      const double silent = std::chrono::duration<double>(now - w.last_heard).count();
      if (silent <= options_.timeout_seconds) continue;
      const std::string doing = w.pos >= 0 ? "while computing " + tasks[w.pos].label
                                           : std::string("before asking for work");
      std::fprintf(stderr,
                   "error: sdmvs rank %d sent nothing for %.0f s %s (--mpi_timeout %.0f): it died "
                   "or hangs; rerun the same command to resume from the view passes already "
                   "written\n",
                   r, silent, doing.c_str(), options_.timeout_seconds);
      Abort(1);
    }
  }

  void Send(int tag, const std::string& body) {
    Require(body.size() <= static_cast<size_t>(INT_MAX), "MPI: message too large");
    Check(MPI_Send(body.data(), static_cast<int>(body.size()), MPI_CHAR, 0, tag, comm_),
          "MPI_Send");
  }

  // Sends HEARTBEAT every HeartbeatSeconds() while it lives (i.e. while a task runs). The
  // worker's main thread makes no MPI call in that time.
  class Heartbeat {
   public:
    explicit Heartbeat(MpiCluster* cluster) : cluster_(cluster) {
      thread_ = std::thread([this] {
        const auto period = std::chrono::duration<double>(cluster_->HeartbeatSeconds());
        std::unique_lock<std::mutex> lock(mutex_);
        while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
          try {
            cluster_->Send(kTagHeartbeat, std::string());
          } catch (const std::exception&) {
            return;  // rank 0 will notice the silence
          }
        }
      });
    }
    ~Heartbeat() {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
      }
      wake_.notify_one();
      thread_.join();
    }

   private:
    MpiCluster* cluster_;
    std::mutex mutex_;
    std::condition_variable wake_;
    bool stop_ = false;
    std::thread thread_;
  };

  void RunAsWorker(const TaskFunction& run) {
    Send(kTagReady, std::string());
    for (;;) {
      int assignment[2] = {-1, -1};
      Check(MPI_Recv(assignment, 2, MPI_INT, 0, kTagAssign, comm_, MPI_STATUS_IGNORE), "MPI_Recv");
      if (assignment[0] < 0) return;
      std::string record, what;
      bool ok = true;
      {
        std::unique_ptr<Heartbeat> heartbeat;
        if (threaded_) heartbeat = std::make_unique<Heartbeat>(this);
        try {
          record = run(assignment[1]);
        } catch (const std::exception& e) {
          ok = false;
          what = e.what();
        }
      }
      Send(ok ? kTagDone : kTagFailed, WithPosition(assignment[0], ok ? record : what));
    }
  }

  ClusterOptions options_;
  bool threaded_ = false;
  MPI_Comm comm_ = MPI_COMM_NULL;
  MPI_Comm node_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1, local_rank_ = 0, local_size_ = 1;
  std::string host_;
  void (*previous_sigterm_)(int) = SIG_ERR;
};

}  // namespace

bool MpiBuilt() { return true; }

std::unique_ptr<Cluster> StartMpiCluster(const ClusterOptions& options) {
  return std::make_unique<MpiCluster>(options);
}

}  // namespace sdmvs
