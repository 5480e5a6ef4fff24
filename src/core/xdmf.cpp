// XDMF 3 temporal collection over one HDF5 file (see xdmf.hpp).
#include "core/xdmf.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "core/h5.hpp"

namespace softdeca {

XdmfSeries::XdmfSeries(const TriMesh& rest) : rest_(rest) {}

void XdmfSeries::add_frame(double t, const RowMatX3d& V) {
  if (V.rows() != rest_.V.rows()) throw std::logic_error("XdmfSeries: frame has another vertex count than the rest surface");
  if (!times_.empty() && !(t > times_.back())) throw std::logic_error("XdmfSeries: frame times must increase");
  times_.push_back(t);
  positions_.push_back(V.cast<float>());
}

void XdmfSeries::write(const std::filesystem::path& h5_path, const std::filesystem::path& xdmf_path) const {
  const long long nv = rest_.V.rows(), nf = rest_.F.rows();
  {
    h5::Handle f = h5::create_file(h5_path.string());
    h5::write_matrix(f, "topology", rest_.F.data(), static_cast<hsize_t>(nf), 3);
    h5::write_matrix(f, "time", times_.data(), static_cast<hsize_t>(times_.size()), 1);
    const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> rest = rest_.V.cast<float>();
    for (std::size_t i = 0; i < times_.size(); ++i) {
      char group[32];
      std::snprintf(group, sizeof group, "frames/%06zu", i);
      h5::Handle g = h5::ensure_group(f, group);
      const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> u = positions_[i] - rest;
      h5::write_matrix_f32(g, "positions", positions_[i].data(), static_cast<hsize_t>(nv), 3);
      h5::write_matrix_f32(g, "displacement", u.data(), static_cast<hsize_t>(nv), 3);
    }
  }
  const std::string h5 = h5_path.filename().string();
  std::ofstream x(xdmf_path);
  if (!x) throw std::runtime_error("cannot write " + xdmf_path.string());
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"skin\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < times_.size(); ++i) {
    char group[32];
    std::snprintf(group, sizeof group, "frames/%06zu", i);
    x << "   <Grid Name=\"frame_" << i << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << times_[i] << "\"/>\n"
      << "    <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << nf << "\">\n"
      << "     <DataItem Dimensions=\"" << nf << " 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << h5
      << ":/topology</DataItem>\n    </Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n"
      << "     <DataItem Dimensions=\"" << nv << " 3\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">" << h5
      << ":/" << group << "/positions</DataItem>\n    </Geometry>\n"
      << "    <Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << "     <DataItem Dimensions=\"" << nv << " 3\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">" << h5
      << ":/" << group << "/displacement</DataItem>\n    </Attribute>\n   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  if (!x) throw std::runtime_error("cannot write " + xdmf_path.string());
}

}  // namespace softdeca
