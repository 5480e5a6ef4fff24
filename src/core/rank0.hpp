#pragma once
// Work that only rank 0 does (checking input files, merging, printing) while the other ranks
// wait for its outcome: every rank must learn of a failure, or they wait forever in the next
// collective call (a hang under mpirun instead of an exit code).
#include <mpi.h>

#include <exception>
#include <stdexcept>

#include "core/error.hpp"

namespace softdeca {

/// Runs `work` on rank 0 and broadcasts the outcome; collective over `comm`. If it threw, every
/// rank throws: InputError (exit 2) for an InputError, std::runtime_error (exit 1) for any other
/// std::exception. Rank 0 rethrows the very exception it caught; the other ranks throw one that
/// says "(see rank 0)", so the message itself is printed once, by rank 0.
template <class F>
void rank0_check(MPI_Comm comm, F&& work) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int code = 0;  // 0 ok, 2 input error, 1 other error
  std::exception_ptr caught;
  if (rank == 0) {
    try {
      work();
    } catch (const InputError&) {
      code = 2;
      caught = std::current_exception();
    } catch (const std::exception&) {
      code = 1;
      caught = std::current_exception();
    }
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, comm);
  if (code == 0) return;
  if (caught) std::rethrow_exception(caught);
  if (code == 2) throw InputError("", "", "(see rank 0)");
  throw std::runtime_error("(see rank 0)");
}

}  // namespace softdeca
