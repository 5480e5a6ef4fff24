#include "core/h5.hpp"

#include <cstring>
#include <stdexcept>

#include "core/error.hpp"

namespace softdeca::h5 {

void Handle::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = -1;
}

void check(herr_t status, const std::string& context) {
  if (status < 0) throw std::runtime_error("HDF5 error: " + context);
}
hid_t check_id(hid_t id, const std::string& context) {
  if (id < 0) throw std::runtime_error("HDF5 error: " + context);
  return id;
}

void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Handle open_file(const std::string& path, bool writable) {
  silence_errors();
  hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw InputError(path, "", "cannot open as HDF5 (missing, truncated or not HDF5)");
  return Handle(id);
}

Handle create_file(const std::string& path) {
  silence_errors();
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) throw std::runtime_error("cannot create HDF5 file " + path);
  return Handle(id);
}

bool exists(hid_t loc, const std::string& path) {
  // Check each component so that a missing parent is not an error.
  std::size_t pos = 0;
  while (true) {
    std::size_t next = path.find('/', pos);
    std::string prefix = path.substr(0, next);
    if (!prefix.empty() && H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

Handle ensure_group(hid_t loc, const std::string& path) {
  if (exists(loc, path)) return Handle(check_id(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), path));
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl, 1);
  return Handle(check_id(H5Gcreate2(loc, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), path));
}

namespace {
void write_any(hid_t loc, const std::string& name, hid_t mem_type, hid_t file_type,
               const void* data, hsize_t rows, hsize_t cols) {
  hsize_t dims[2] = {rows, cols};
  Handle space(check_id(H5Screate_simple(cols == 0 ? 1 : 2, dims, nullptr), name));
  if (exists(loc, name)) check(H5Ldelete(loc, name.c_str(), H5P_DEFAULT), name);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl, 1);
  Handle ds(check_id(H5Dcreate2(loc, name.c_str(), file_type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT),
                     "create " + name));
  if (rows * (cols == 0 ? 1 : cols) > 0)
    check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> read_any(
    hid_t loc, const std::string& name, const std::string& file, hid_t mem_type) {
  if (!exists(loc, name)) throw InputError(file, name, "dataset missing");
  Handle ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!ds.valid()) throw InputError(file, name, "cannot open dataset");
  Handle space(H5Dget_space(ds));
  int nd = H5Sget_simple_extent_ndims(space);
  if (nd < 1 || nd > 2) throw InputError(file, name, "expected a 1-D or 2-D dataset");
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  if (nd == 1) dims[1] = 1;
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(dims[0], dims[1]);
  if (m.size() > 0 && H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data()) < 0)
    throw InputError(file, name, "read failed (file truncated or corrupted?)");
  return m;
}
}  // namespace

void write_matrix(hid_t loc, const std::string& name, const double* data, hsize_t rows, hsize_t cols) {
  write_any(loc, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, data, rows, cols);
}
void write_matrix(hid_t loc, const std::string& name, const int* data, hsize_t rows, hsize_t cols) {
  write_any(loc, name, H5T_NATIVE_INT, H5T_STD_I32LE, data, rows, cols);
}
void write_matrix_f32(hid_t loc, const std::string& name, const float* data, hsize_t rows, hsize_t cols) {
  write_any(loc, name, H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, data, rows, cols);
}

Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
read_matrix_d(hid_t loc, const std::string& name, const std::string& file) {
  return read_any<double>(loc, name, file, H5T_NATIVE_DOUBLE);
}
Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
read_matrix_i(hid_t loc, const std::string& name, const std::string& file) {
  return read_any<int>(loc, name, file, H5T_NATIVE_INT);
}

void write_attr(hid_t obj, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, value.size() + 1);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  Handle space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle attr(check_id(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), name));
  check(H5Awrite(attr, type, value.c_str()), name);
}
void write_attr(hid_t obj, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle attr(check_id(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), name));
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), name);
}
void write_attr(hid_t obj, const std::string& name, long long value) {
  Handle space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle attr(check_id(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), name));
  check(H5Awrite(attr, H5T_NATIVE_LLONG, &value), name);
}

std::string read_attr_string(hid_t obj, const std::string& name, const std::string& file) {
  if (H5Aexists(obj, name.c_str()) <= 0) throw InputError(file, name, "attribute missing");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  Handle type(H5Aget_type(attr));
  if (H5Tget_class(type) != H5T_STRING) throw InputError(file, name, "expected a string attribute");
  if (H5Tis_variable_str(type) > 0) {
    char* s = nullptr;
    Handle mt(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt, H5T_VARIABLE);
    check(H5Aread(attr, mt, &s), name);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  std::size_t n = H5Tget_size(type);
  std::string out(n, '\0');
  check(H5Aread(attr, type, out.data()), name);
  out.resize(std::strlen(out.c_str()));
  return out;
}
double read_attr_double(hid_t obj, const std::string& name, const std::string& file) {
  if (H5Aexists(obj, name.c_str()) <= 0) throw InputError(file, name, "attribute missing");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  double v = 0;
  check(H5Aread(attr, H5T_NATIVE_DOUBLE, &v), name);
  return v;
}
long long read_attr_int(hid_t obj, const std::string& name, const std::string& file) {
  if (H5Aexists(obj, name.c_str()) <= 0) throw InputError(file, name, "attribute missing");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  long long v = 0;
  check(H5Aread(attr, H5T_NATIVE_LLONG, &v), name);
  return v;
}

long long read_attr_int_or(hid_t obj, const std::string& name, long long fallback, const std::string& file) {
  return H5Aexists(obj, name.c_str()) > 0 ? read_attr_int(obj, name, file) : fallback;
}
std::string read_attr_string_or(hid_t obj, const std::string& name, const std::string& fallback,
                                const std::string& file) {
  return H5Aexists(obj, name.c_str()) > 0 ? read_attr_string(obj, name, file) : fallback;
}

void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& values) {
  std::vector<const char*> ptrs;
  for (const auto& s : values) ptrs.push_back(s.c_str());
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  if (exists(loc, name)) H5Ldelete(loc, name.c_str(), H5P_DEFAULT);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl, 1);
  Handle ds(check_id(H5Dcreate2(loc, name.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT), name));
  if (n) check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), name);
}

std::vector<std::string> read_strings(hid_t loc, const std::string& name, const std::string& file) {
  if (!exists(loc, name)) throw InputError(file, name, "dataset missing");
  Handle ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  Handle space(H5Dget_space(ds));
  // One dimension only: the dims query below writes one entry per dimension.
  if (H5Sget_simple_extent_ndims(space) != 1) throw InputError(file, name, "expected a 1-D list of strings");
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  Handle file_type(H5Dget_type(ds));
  if (H5Tget_class(file_type) != H5T_STRING) throw InputError(file, name, "expected strings");
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  std::vector<char*> ptrs(n, nullptr);
  if (n && H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    throw InputError(file, name, "read failed");
  std::vector<std::string> out;
  for (char* p : ptrs) out.emplace_back(p ? p : "");
  if (n) H5Dvlen_reclaim(type, space, H5P_DEFAULT, ptrs.data());
  return out;
}

}  // namespace softdeca::h5
