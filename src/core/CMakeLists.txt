# softdeca_core: mesh types, file I/O (incl. XDMF time series), errors, logging, summary.json, HDF5 helpers.
# zlib and liblzma decode compressed VTU arrays (vtkZLibDataCompressor, vtkLZMADataCompressor).
find_package(ZLIB REQUIRED)
find_package(LibLZMA REQUIRED)
add_library(softdeca_core
  mesh.cpp mesh_io.cpp vtk_xml.cpp xdmf.cpp summary.cpp log.cpp h5.cpp error_stats.cpp)
target_include_directories(softdeca_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(softdeca_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json softdeca_hdf5
  PRIVATE CGAL::CGAL ZLIB::ZLIB LibLZMA::LibLZMA)
