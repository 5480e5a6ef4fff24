#pragma once
// Vertex error figures, face regions, coloured error meshes (PLY) and the evaluation of a model
// file on rows of a data set. Torch-free.
#include <filesystem>
#include <string>
#include <vector>

#include "core/error_stats.hpp"
#include "core/summary.hpp"
#include "softdeca/infer/rig.hpp"
#include "train/dataset.hpp"
#include "train/model_file.hpp"

namespace softdeca::train {

using softdeca::ErrorStats;  // core/error_stats.hpp: mean, p95 (nearest rank), max of per-vertex errors (mm)
using softdeca::error_stats;

/// Per-vertex Euclidean errors |x_v - y_v| of two flattened 3V position vectors (mm).
template <class A, class B>
void vertex_errors(const A& x, const B& y, std::vector<double>& out) {
  for (Eigen::Index v = 0; v < x.size() / 3; ++v) {
    const double dx = double(x(3 * v)) - double(y(3 * v)), dy = double(x(3 * v + 1)) - double(y(3 * v + 1)),
                 dz = double(x(3 * v + 2)) - double(y(3 * v + 2));
    out.push_back(std::sqrt(dx * dx + dy * dy + dz * dz));
  }
}

/// Face regions by position bands of the neutral skin (template axes: x left-right, y up, z to
/// the front), with u = (y - y_min) / (y_max - y_min), s = |x - x_mid| / (x half width) and the
/// front = z above the middle of the z range:
///   neck u < 0.2;  back (not front, u >= 0.2);  chin 0.2 <= u < 0.3;  mouth 0.3 <= u < 0.42, s < 0.35;
///   nose 0.42 <= u < 0.58, s < 0.15;  cheeks 0.3 <= u < 0.58 otherwise;  eyes 0.58 <= u < 0.7;
///   forehead u >= 0.7.
/// An approximation for the report (the results file carries no landmark regions).
const std::vector<std::string>& region_names();
std::vector<int> vertex_regions(const Eigen::VectorXf& neutral);  ///< V region indices

/// ASCII PLY of the mesh with per-vertex colours (blue 0 -> red at `colour_max` mm and above)
/// and the error as a float property `error_mm`.
void write_error_ply(const std::filesystem::path& path, const Eigen::VectorXf& positions, const MatX3i& faces,
                     const std::vector<double>& vertex_error, double colour_max);

/// Loads a model file with the inference library; InputError (naming file, section and field)
/// when it is missing or invalid.
std::shared_ptr<const softdeca::infer::Model> load_model(const std::string& path);

/// Evaluates `model` with the inference library (Context: set_identity with the row identity's
/// neutral and deltas, set_material with its parameters, evaluate(w)) on `rows` of `ds` against
/// the FEM positions, next to the linear rig (/samples/linear). Writes into `dir`: errors_model.ply,
/// errors_linear.ply (neutral of the first evaluated identity coloured by the mean error over
/// rows), regions.csv; runs jobs/plot_eval.py for errors.png when python3 with matplotlib is
/// there. Returns the figures (overall, per region, the PNG's status).
Json evaluate_rows(const std::shared_ptr<const softdeca::infer::Model>& model, const Dataset& ds, const std::vector<long long>& rows,
                   const std::filesystem::path& dir);

}  // namespace softdeca::train
