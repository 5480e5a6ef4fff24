#pragma once
// Who prepares which identity, shared by all rank groups without a coordinator: one state per
// identity in rank 0's memory (MPI-3 one-sided, like WorkQueue). A group leader that needs an
// identity claims it with an atomic compare-and-swap (unclaimed -> preparing), builds it into
// the identity cache and marks it ready; a leader that finds it being prepared elsewhere claims
// another identity the run still needs instead of waiting, so preparations overlap each other
// and the solves. Only group leaders call the methods; each call is atomic and immediate.
#include <mpi.h>

#include <cstdint>

namespace softdeca::mpi {

class IdentityBoard {
 public:
  enum State : std::int32_t { kUnclaimed = 0, kPreparing = 1, kReady = 2, kFailed = 3 };

  /// Collective over `comm`; every identity starts unclaimed.
  IdentityBoard(MPI_Comm comm, int num_identities);
  ~IdentityBoard();  ///< collective (frees the window)
  IdentityBoard(const IdentityBoard&) = delete;
  IdentityBoard& operator=(const IdentityBoard&) = delete;

  /// True when this caller turned `identity` from unclaimed into preparing (it must build it).
  bool claim(int identity);
  State state(int identity);
  /// The builder's verdict: kReady or kFailed.
  void finish(int identity, State verdict);

 private:
  MPI_Win win_ = MPI_WIN_NULL;
  std::int32_t* base_ = nullptr;
};

}  // namespace softdeca::mpi
