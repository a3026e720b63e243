#include "mpi_campaign.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <iostream>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "accelid/evaluate/monte_carlo.hpp"

#if ACCELID_HAVE_MPI
#include <mpi.h>
#endif

namespace accelid::cli {

bool mpi_built() noexcept { return ACCELID_HAVE_MPI != 0; }

#if ACCELID_HAVE_MPI
namespace {

/// Started by an MPI launcher: OpenMPI's mpirun, or a PMI/PMIx one (MPICH's hydra, Slurm's srun).
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

/// Threads per rank for --threads 0: the node's cores shared by the ranks on it.
int default_threads_per_rank() {
  const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const int ranks_here = local != nullptr ? std::max(1, std::atoi(local)) : 1;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, cores / ranks_here);
}

/// A rank that cannot go on stops the whole job (the others would wait for its runs for ever).
[[noreturn]] void abort_job(int rank, const char* what) {
  std::cerr << "accelid: rank " << rank << ": " << what << "\n" << std::flush;
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

class MpiExecutor final : public RunExecutor {
 public:
  MpiExecutor(int rank, int size) : rank_(rank), size_(size) {}

  bool is_root() const noexcept override { return rank_ == 0; }

  std::vector<int> share_from_root(std::vector<int> values) override {
    int n = static_cast<int>(values.size());
    MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
    values.resize(static_cast<std::size_t>(n));
    if (n > 0) MPI_Bcast(values.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
    return values;
  }

  void execute(const std::vector<int>& todo, int threads, const RunCompute& compute,
               const RunFinished& finished) override {
    // Each call has its own tag: a rank already sending the next sweep point's runs cannot be mistaken
    // for one still sending this point's (MPI keeps order per sender and tag only).
    const int tag = 1 + (call_++ % 30000);
    std::vector<int> mine;
    for (std::size_t i = static_cast<std::size_t>(rank_); i < todo.size();
         i += static_cast<std::size_t>(size_)) {
      mine.push_back(todo[i]);
    }
    const int workers = resolve_thread_count(threads > 0 ? threads : default_threads_per_rank(),
                                             static_cast<int>(mine.size()));
    std::mutex mutex;
    std::condition_variable ready_cv;
    std::deque<std::pair<int, RunResult>> ready;
    std::exception_ptr error;
    std::atomic<std::size_t> next{0};
    std::atomic<bool> stop{false};
    const auto worker = [&] {
      try {
        for (std::size_t i = next++; i < mine.size() && !stop; i = next++) {
          RunResult result = compute(mine[i]);
          const std::lock_guard<std::mutex> lock(mutex);
          ready.emplace_back(mine[i], std::move(result));
          ready_cv.notify_one();
        }
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        ready_cv.notify_one();
      }
    };
    std::vector<std::thread> pool;
    if (!mine.empty()) {
      for (int i = 0; i < workers; ++i) pool.emplace_back(worker);
    }
    // Only this (the main) thread calls MPI: MPI_THREAD_FUNNELED is enough.
    const auto take_ready = [&](bool wait) {
      std::unique_lock<std::mutex> lock(mutex);
      // A bounded wait, so the root also looks at the network: the workers keep the cores, no spinning.
      if (wait)
        ready_cv.wait_for(lock, std::chrono::milliseconds(1), [&] { return !ready.empty() || error; });
      if (error) {
        stop = true;
        lock.unlock();
        for (auto& t : pool) t.join();
        try {
          std::rethrow_exception(error);
        } catch (const std::exception& e) { abort_job(rank_, e.what()); } catch (...) {
          abort_job(rank_, "unknown error");
        }
      }
      std::deque<std::pair<int, RunResult>> out;
      out.swap(ready);
      return out;
    };
    // The root's reduction or checkpoint failing (e.g. a full disk) must stop the ranks still sending.
    const auto deliver = [&](int r, RunResult&& result) {
      try {
        finished(r, std::move(result));
      } catch (const std::exception& e) { abort_job(rank_, e.what()); }
    };
    if (rank_ == 0) {
      std::size_t local_left = mine.size(), remote_left = todo.size() - mine.size();
      std::string buffer;
      while (local_left + remote_left > 0) {
        bool progressed = false;
        for (auto& [r, result] : take_ready(false)) {
          deliver(r, std::move(result));
          --local_left;
          progressed = true;
        }
        int flag = 0;
        MPI_Status status;
        if (remote_left > 0) MPI_Iprobe(MPI_ANY_SOURCE, tag, MPI_COMM_WORLD, &flag, &status);
        if (flag != 0) {
          int bytes = 0;
          MPI_Get_count(&status, MPI_BYTE, &bytes);
          buffer.resize(static_cast<std::size_t>(bytes));
          MPI_Recv(buffer.data(), bytes, MPI_BYTE, status.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
          int r = 0;
          if (buffer.size() < sizeof r) abort_job(rank_, "short run message");
          std::memcpy(&r, buffer.data(), sizeof r);
          RunResult result;
          try {
            result = decode_run_binary(std::string_view(buffer).substr(sizeof r));
          } catch (const std::exception& e) { abort_job(rank_, e.what()); }
          deliver(r, std::move(result));
          --remote_left;
          progressed = true;
        }
        if (!progressed && local_left + remote_left > 0) {
          for (auto& [r, result] : take_ready(local_left > 0)) {
            deliver(r, std::move(result));
            --local_left;
          }
          // Only runs of other ranks are left: poll the network gently.
          if (local_left == 0 && remote_left > 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
      }
    } else {
      std::size_t left = mine.size();
      while (left > 0) {
        for (auto& [r, result] : take_ready(true)) {
          std::string message(sizeof r, '\0');
          std::memcpy(message.data(), &r, sizeof r);
          message += encode_run_binary(result);
          // A blocking MPI_Send of a large message busy-waits until rank 0 takes it, stealing a core from
          // this rank's workers: send without blocking and look back every 100 us instead.
          MPI_Request request;
          MPI_Isend(message.data(), static_cast<int>(message.size()), MPI_BYTE, 0, tag, MPI_COMM_WORLD,
                    &request);
          for (int sent = 0;;) {
            MPI_Test(&request, &sent, MPI_STATUS_IGNORE);
            if (sent != 0) break;
            std::this_thread::sleep_for(std::chrono::microseconds(100));
          }
          --left;
        }
      }
    }
    for (auto& t : pool) t.join();
  }

 private:
  int rank_, size_;
  int call_ = 0;
};

}  // namespace

MpiSession::MpiSession() {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  active_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  if (active_) MPI_Finalize();
}

std::unique_ptr<RunExecutor> MpiSession::executor() {
  if (active_ && size_ > 1) return std::make_unique<MpiExecutor>(rank_, size_);
  return std::make_unique<ThreadExecutor>();
}

std::pair<int, std::string> MpiSession::share_status(int code, const std::string& message) {
  if (!active_ || size_ == 1) return {code, message};
  int header[2] = {code, static_cast<int>(message.size())};
  MPI_Bcast(header, 2, MPI_INT, 0, MPI_COMM_WORLD);
  std::string text = message;
  text.resize(static_cast<std::size_t>(header[1]));
  if (header[1] > 0) MPI_Bcast(text.data(), header[1], MPI_CHAR, 0, MPI_COMM_WORLD);
  return {header[0], text};
}

void MpiSession::abort_if_shared(int code, const std::string& message) {
  if (!active_ || size_ == 1) return;
  std::cerr << "accelid: " << message << "\n" << std::flush;
  MPI_Abort(MPI_COMM_WORLD, code);
}

#else  // without MPI: always a job of one

void MpiSession::abort_if_shared(int, const std::string&) {}

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;
std::unique_ptr<RunExecutor> MpiSession::executor() { return std::make_unique<ThreadExecutor>(); }
std::pair<int, std::string> MpiSession::share_status(int code, const std::string& message) {
  return {code, message};
}

#endif

}  // namespace accelid::cli
