#pragma once
// Dynamic work distribution without a dedicated coordinator: a shared counter in rank 0's memory
// (MPI-3 one-sided), advanced with an atomic fetch-and-add by whichever rank group is free. Cheap
// and costly samples mix without any rank waiting for another. The same window counts finished
// and failed samples so rank 0 can report progress.
#include <mpi.h>

#include <cstdint>

namespace softdeca::mpi {

class WorkQueue {
 public:
  /// Collective over `comm`. Positions 0 .. total-1 are handed out once each.
  WorkQueue(MPI_Comm comm, std::int64_t total);
  ~WorkQueue();  ///< collective (frees the window)
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  /// Next position (>= total once everything is handed out or stop() was called). Atomic.
  std::int64_t next();
  /// Make every later next() return >= total (the sweep stops after the current samples).
  void stop();
  /// Count one finished sample (failed or not).
  void count_finished(bool failed);
  struct Progress {
    std::int64_t handed_out = 0, finished = 0, failed = 0;
  };
  Progress progress();
  std::int64_t total() const { return total_; }

 private:
  MPI_Win win_ = MPI_WIN_NULL;
  std::int64_t* base_ = nullptr;
  std::int64_t total_ = 0;
};

}  // namespace softdeca::mpi
