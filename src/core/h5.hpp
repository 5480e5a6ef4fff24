#pragma once
// Thin RAII and array helpers over the HDF5 C API (the parallel build; serial use is fine).
#include <hdf5.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace softdeca::h5 {

/// Owns one hid_t and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) { reset(); id_ = o.id_; o.id_ = -1; }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = -1;
};

/// Throws std::runtime_error(context) if `status < 0`.
void check(herr_t status, const std::string& context);
hid_t check_id(hid_t id, const std::string& context);

/// Open an existing file read-only / read-write, or create (truncate) one. Serial access.
/// Open failures throw InputError naming the file.
Handle open_file(const std::string& path, bool writable);
Handle create_file(const std::string& path);

/// Create intermediate groups as needed ("a/b/c").
Handle ensure_group(hid_t loc, const std::string& path);
bool exists(hid_t loc, const std::string& path);

/// Whole-dataset writes/reads of row-major 2-D arrays (rows x cols) and 1-D vectors.
void write_matrix(hid_t loc, const std::string& name, const double* data, hsize_t rows, hsize_t cols);
void write_matrix(hid_t loc, const std::string& name, const int* data, hsize_t rows, hsize_t cols);
void write_matrix_f32(hid_t loc, const std::string& name, const float* data, hsize_t rows, hsize_t cols);
template <class Derived>
void write_eigen(hid_t loc, const std::string& name, const Eigen::DenseBase<Derived>& m) {
  Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  write_matrix(loc, name, r.data(), static_cast<hsize_t>(r.rows()), static_cast<hsize_t>(r.cols()));
}
/// Reads a 1-D or 2-D dataset (1-D is returned as N x 1). Throws InputError(file, name) if absent.
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
read_matrix_d(hid_t loc, const std::string& name, const std::string& file);
Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
read_matrix_i(hid_t loc, const std::string& name, const std::string& file);

/// Scalar / string attributes on any object.
void write_attr(hid_t obj, const std::string& name, const std::string& value);
void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, long long value);
std::string read_attr_string(hid_t obj, const std::string& name, const std::string& file);
double read_attr_double(hid_t obj, const std::string& name, const std::string& file);
long long read_attr_int(hid_t obj, const std::string& name, const std::string& file);
/// The integer attribute, or `fallback` where the object has none (files older than the attribute).
long long read_attr_int_or(hid_t obj, const std::string& name, long long fallback, const std::string& file);
/// The string attribute, or `fallback` where the object has none.
std::string read_attr_string_or(hid_t obj, const std::string& name, const std::string& fallback,
                                const std::string& file);

/// Variable-length string list as a 1-D dataset.
void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& values);
std::vector<std::string> read_strings(hid_t loc, const std::string& name, const std::string& file);

/// Silence HDF5's automatic error stack printing (we report errors ourselves).
void silence_errors();

}  // namespace softdeca::h5
