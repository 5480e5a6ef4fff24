#include "mpi/identity_board.hpp"

#include <algorithm>

namespace softdeca::mpi {

IdentityBoard::IdentityBoard(MPI_Comm comm, int num_identities) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const MPI_Aint bytes = rank == 0 ? std::max(1, num_identities) * static_cast<MPI_Aint>(sizeof(std::int32_t)) : 0;
  MPI_Win_allocate(bytes, sizeof(std::int32_t), MPI_INFO_NULL, comm, &base_, &win_);
  if (rank == 0) std::fill(base_, base_ + std::max(1, num_identities), kUnclaimed);
  MPI_Barrier(comm);
  // One passive-target epoch for the whole run; each operation completes with a flush.
  MPI_Win_lock_all(MPI_MODE_NOCHECK, win_);
}

IdentityBoard::~IdentityBoard() {
  MPI_Win_unlock_all(win_);
  MPI_Win_free(&win_);
}

bool IdentityBoard::claim(int identity) {
  const std::int32_t want = kPreparing, expect = kUnclaimed;
  std::int32_t was = 0;
  MPI_Compare_and_swap(&want, &expect, &was, MPI_INT32_T, 0, identity, win_);
  MPI_Win_flush(0, win_);
  return was == kUnclaimed;
}

IdentityBoard::State IdentityBoard::state(int identity) {
  const std::int32_t ignored = 0;
  std::int32_t got = 0;
  MPI_Fetch_and_op(&ignored, &got, MPI_INT32_T, 0, identity, MPI_NO_OP, win_);
  MPI_Win_flush(0, win_);
  return static_cast<State>(got);
}

void IdentityBoard::finish(int identity, State verdict) {
  const std::int32_t value = verdict;
  std::int32_t old = 0;
  MPI_Fetch_and_op(&value, &old, MPI_INT32_T, 0, identity, MPI_REPLACE, win_);
  MPI_Win_flush(0, win_);
}

}  // namespace softdeca::mpi
