#pragma once
// Parallel HDF5 through MPI-IO: every rank opens the same file collectively.
#include <mpi.h>

#include <string>

#include "core/h5.hpp"

namespace softdeca::mpi {

/// Open (create=false) or create (create=true, truncating) `path` on all ranks of `comm` with the
/// MPI-IO driver. Collective. Open failures throw InputError naming the file.
h5::Handle open_parallel(const std::string& path, MPI_Comm comm, bool create);

}  // namespace softdeca::mpi
