// Two ranks write disjoint rows of one dataset through MPI-IO; both read the whole back.
#include <gtest/gtest.h>
#include <mpi.h>

#include <filesystem>

#include "mpi/parallel_h5.hpp"

using namespace softdeca;

TEST(ParallelH5, TwoRanksWriteDisjointRows) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::string path = (std::filesystem::temp_directory_path() / "softdeca_parallel_h5.h5").string();
  {
    char buf[4096] = {};
    if (rank == 0) std::snprintf(buf, sizeof buf, "%s.%d", path.c_str(), ::getpid());
    MPI_Bcast(buf, sizeof buf, MPI_CHAR, 0, MPI_COMM_WORLD);
    path = buf;
  }
  const hsize_t rows_per_rank = 5, cols = 3;
  {
    h5::Handle f = mpi::open_parallel(path, MPI_COMM_WORLD, true);
    hsize_t dims[2] = {rows_per_rank * size, cols};
    h5::Handle space(H5Screate_simple(2, dims, nullptr));
    h5::Handle ds(H5Dcreate2(f, "x", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    ASSERT_TRUE(ds.valid());
    std::vector<double> mine(rows_per_rank * cols);
    for (std::size_t i = 0; i < mine.size(); ++i) mine[i] = 1000.0 * rank + i;
    hsize_t start[2] = {rows_per_rank * rank, 0}, count[2] = {rows_per_rank, cols};
    h5::Handle fspace(H5Dget_space(ds));
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr);
    h5::Handle mspace(H5Screate_simple(2, count, nullptr));
    h5::Handle dxpl(H5Pcreate(H5P_DATASET_XFER));
    H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE);
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, dxpl, mine.data()), 0);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  {
    h5::Handle f = h5::open_file(path, false);
    auto all = h5::read_matrix_d(f, "x", path);
    ASSERT_EQ(all.rows(), static_cast<Eigen::Index>(rows_per_rank * size));
    for (int r = 0; r < size; ++r)
      for (hsize_t i = 0; i < rows_per_rank * cols; ++i)
        EXPECT_EQ(all.data()[r * rows_per_rank * cols + i], 1000.0 * r + i);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) std::filesystem::remove(path);
}
