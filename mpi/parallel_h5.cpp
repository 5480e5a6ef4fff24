#include "mpi/parallel_h5.hpp"

#include "core/error.hpp"

namespace softdeca::mpi {

h5::Handle open_parallel(const std::string& path, MPI_Comm comm, bool create) {
  h5::silence_errors();
  h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  h5::check(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), "H5Pset_fapl_mpio");
  hid_t id = create ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl)
                    : H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
  if (id < 0) {
    if (create) throw std::runtime_error("cannot create HDF5 file " + path);
    throw InputError(path, "", "cannot open as HDF5 (missing, truncated or not HDF5)");
  }
  return h5::Handle(id);
}

}  // namespace softdeca::mpi
