// apps/mpi_campaign.hpp: `mpirun -n N accelid evaluate`: the runs of a campaign spread over MPI ranks.
//
// Only the command line knows MPI (the library's RunExecutor interface, evaluate/campaign.hpp, is what it
// implements), and only when the build found MPI (ACCELID_HAVE_MPI). MPI is initialised only when the process
// was started by an MPI launcher (mpirun, srun: its environment names a rank), so a plain `accelid evaluate`
// neither needs nor starts an MPI runtime.
//
// How runs are split: in each Monte Carlo the list of runs still to do (the root's, after the checkpoint) is
// dealt round-robin, entry i to rank i mod N, and each rank computes its share on its own threads (--threads per
// rank; 0: the cores of the node divided by the ranks on it). Each finished run goes to rank 0 as one message
// (its RunResult in the exact binary encoding), where it is stored in the checkpoint at once and reduced in run
// order. So the report does not depend on N or on which rank ran which run, and a rank that dies loses only
// the runs it had not sent yet.
#pragma once

#include <memory>
#include <string>

#include "accelid/evaluate/campaign.hpp"

namespace accelid::cli {

/// The process's place in an MPI job (a job of one when not started by an MPI launcher).
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const noexcept { return active_; }
  int rank() const noexcept { return rank_; }
  int size() const noexcept { return size_; }
  bool is_root() const noexcept { return rank_ == 0; }

  /// The executor for this job: MPI ranks (each with threads) when active, else this process's threads.
  std::unique_ptr<RunExecutor> executor();
  /// Collective: the root's status (exit code, 0 = ok, and message) known to every rank.
  std::pair<int, std::string> share_status(int code, const std::string& message);
  /// In a job of several ranks: prints `message` and ends every rank with `code` (the others may be waiting
  /// for this one). Returns when this is a job of one: the caller reports the error as usual.
  void abort_if_shared(int code, const std::string& message);

 private:
  bool active_ = false;
  int rank_ = 0;
  int size_ = 1;
};

/// True when MPI support was built in.
bool mpi_built() noexcept;

}  // namespace accelid::cli
