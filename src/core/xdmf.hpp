#pragma once
// A surface animation as an XDMF 3 temporal collection over one HDF5 file, the form ParaView and
// VisIt play as a time series: NAME.h5 holds /topology (#F by 3, int), /time (#frames) and
// /frames/NNNNNN/positions and /frames/NNNNNN/displacement (#V by 3, float32, mm); NAME.xdmf
// refers to them by relative path, so the pair can be moved together.
#include <filesystem>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca {

/// Collects frames, then writes both files.
class XdmfSeries {
 public:
  /// `rest`: the surface the displacements are measured from (its faces are the topology).
  explicit XdmfSeries(const TriMesh& rest);
  /// One frame at time t (s): positions V (#V by 3, mm). Times must increase.
  void add_frame(double t, const RowMatX3d& V);
  std::size_t frames() const { return times_.size(); }
  /// Writes h5_path and xdmf_path (the .xdmf names the .h5 by its file name). Throws
  /// std::runtime_error on I/O failure.
  void write(const std::filesystem::path& h5_path, const std::filesystem::path& xdmf_path) const;

 private:
  TriMesh rest_;
  std::vector<double> times_;
  std::vector<Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>> positions_;
};

}  // namespace softdeca
