#include "mpi/work_queue.hpp"

namespace softdeca::mpi {
namespace {
enum Slot : int { kNext = 0, kFinished = 1, kFailed = 2, kSlots = 3 };
}

WorkQueue::WorkQueue(MPI_Comm comm, std::int64_t total) : total_(total) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const MPI_Aint bytes = rank == 0 ? kSlots * sizeof(std::int64_t) : 0;
  MPI_Win_allocate(bytes, sizeof(std::int64_t), MPI_INFO_NULL, comm, &base_, &win_);
  if (rank == 0)
    for (int k = 0; k < kSlots; ++k) base_[k] = 0;
  MPI_Barrier(comm);
  // One passive-target epoch for the whole sweep; each operation completes with a flush.
  MPI_Win_lock_all(MPI_MODE_NOCHECK, win_);
}

WorkQueue::~WorkQueue() {
  MPI_Win_unlock_all(win_);
  MPI_Win_free(&win_);
}

std::int64_t WorkQueue::next() {
  const std::int64_t one = 1;
  std::int64_t got = 0;
  MPI_Fetch_and_op(&one, &got, MPI_INT64_T, 0, kNext, MPI_SUM, win_);
  MPI_Win_flush(0, win_);
  return got;
}

void WorkQueue::stop() {
  // Replace, not add: any later fetch-and-add then returns >= total, whatever the order.
  std::int64_t old = 0;
  MPI_Fetch_and_op(&total_, &old, MPI_INT64_T, 0, kNext, MPI_REPLACE, win_);
  MPI_Win_flush(0, win_);
}

void WorkQueue::count_finished(bool failed) {
  const std::int64_t one = 1;
  std::int64_t ignored = 0;
  MPI_Fetch_and_op(&one, &ignored, MPI_INT64_T, 0, kFinished, MPI_SUM, win_);
  if (failed) MPI_Fetch_and_op(&one, &ignored, MPI_INT64_T, 0, kFailed, MPI_SUM, win_);
  MPI_Win_flush(0, win_);
}

WorkQueue::Progress WorkQueue::progress() {
  Progress p;
  std::int64_t zero = 0;
  MPI_Fetch_and_op(&zero, &p.handed_out, MPI_INT64_T, 0, kNext, MPI_NO_OP, win_);
  MPI_Fetch_and_op(&zero, &p.finished, MPI_INT64_T, 0, kFinished, MPI_NO_OP, win_);
  MPI_Fetch_and_op(&zero, &p.failed, MPI_INT64_T, 0, kFailed, MPI_NO_OP, win_);
  MPI_Win_flush(0, win_);
  if (p.handed_out > total_) p.handed_out = total_;
  return p;
}

}  // namespace softdeca::mpi
