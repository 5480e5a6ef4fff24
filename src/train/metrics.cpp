// Vertex error figures, regions, PLY output and model evaluation (see metrics.hpp).
#include "train/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include "core/error.hpp"
#include "core/log.hpp"

namespace softdeca::train {

const std::vector<std::string>& region_names() {
  static const std::vector<std::string> n = {"forehead", "eyes", "nose", "cheeks", "mouth", "chin", "neck", "back"};
  return n;
}

std::vector<int> vertex_regions(const Eigen::VectorXf& neutral) {
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>> P(neutral.data(), neutral.size() / 3, 3);
  const Eigen::RowVector3f lo = P.colwise().minCoeff(), hi = P.colwise().maxCoeff();
  const float x_mid = 0.5f * (lo.x() + hi.x()), half = std::max(0.5f * (hi.x() - lo.x()), 1e-6f);
  const float z_mid = 0.5f * (lo.z() + hi.z()), height = std::max(hi.y() - lo.y(), 1e-6f);
  std::vector<int> r(P.rows());
  for (Eigen::Index v = 0; v < P.rows(); ++v) {
    const float u = (P(v, 1) - lo.y()) / height, s = std::abs(P(v, 0) - x_mid) / half;
    const bool front = P(v, 2) > z_mid;
    int k;
    if (u < 0.2f) k = 6;
    else if (!front) k = 7;
    else if (u < 0.3f) k = 5;
    else if (u < 0.42f && s < 0.35f) k = 4;
    else if (u >= 0.42f && u < 0.58f && s < 0.15f) k = 2;
    else if (u < 0.58f) k = 3;
    else if (u < 0.7f) k = 1;
    else k = 0;
    r[v] = k;
  }
  return r;
}

void write_error_ply(const std::filesystem::path& path, const Eigen::VectorXf& x, const MatX3i& faces,
                     const std::vector<double>& err, double colour_max) {
  std::ofstream out(path);
  const std::size_t V = err.size();
  out << "ply\nformat ascii 1.0\ncomment softdeca eval: per-vertex error (mm), colour blue 0 -> red "
      << colour_max << " mm\nelement vertex " << V
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nproperty float error_mm\nelement face "
      << faces.rows() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t v = 0; v < V; ++v) {
    // Blue -> green -> red ramp over [0, colour_max].
    const double t = colour_max > 0 ? std::clamp(err[v] / colour_max, 0.0, 1.0) : 0.0;
    const int r = int(std::lround(255 * std::clamp(2 * t - 1, 0.0, 1.0)));
    const int g = int(std::lround(255 * (1 - std::abs(2 * t - 1))));
    const int b = int(std::lround(255 * std::clamp(1 - 2 * t, 0.0, 1.0)));
    out << x(3 * v) << ' ' << x(3 * v + 1) << ' ' << x(3 * v + 2) << ' ' << r << ' ' << g << ' ' << b << ' '
        << err[v] << '\n';
  }
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    out << "3 " << faces(f, 0) << ' ' << faces(f, 1) << ' ' << faces(f, 2) << '\n';
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::shared_ptr<const softdeca::infer::Model> load_model(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, "", "no such file (expected a .sdm model file)");
  try {
    return softdeca::infer::Model::load(path);
  } catch (const softdeca::infer::Error& e) {
    throw InputError("", "", e.what());  // names the file, section and field
  }
}

Json evaluate_rows(const std::shared_ptr<const softdeca::infer::Model>& model, const Dataset& ds, const std::vector<long long>& rows,
                   const std::filesystem::path& dir) {
  const int V = ds.num_vertices;
  const std::vector<int> region = vertex_regions(ds.identities[ds.identity[rows.front()]].neutral);
  const auto& names = region_names();
  std::vector<std::vector<double>> model_err(names.size()), linear_err(names.size());
  std::vector<double> all_model, all_linear, row_model, row_linear;
  std::vector<double> vertex_model(V, 0.0), vertex_linear(V, 0.0);
  softdeca::infer::Context ctx(model);
  int identity = -1, material = -1;
  std::vector<float> w(52);
  for (long long r : rows) {
    // The hypernetwork runs once per identity or material change.
    if (ds.identity[r] != identity) {
      identity = ds.identity[r];
      ctx.set_identity(ds.identities[identity].neutral, ds.identities[identity].deltas);
    }
    if (ds.material[r] != material) {
      material = ds.material[r];
      const Eigen::VectorXd p = ds.materials.row(material).transpose();
      ctx.set_material(std::vector<double>(p.data(), p.data() + p.size()));
    }
    for (int s = 0; s < 52; ++s) w[s] = static_cast<float>(ds.weights(r, s));
    const Eigen::Map<const Eigen::VectorXf> x(ctx.evaluate(w), 3 * V);
    row_model.clear();
    row_linear.clear();
    vertex_errors(x, ds.positions.row(r), row_model);
    vertex_errors(ds.linear.row(r), ds.positions.row(r), row_linear);
    for (int v = 0; v < V; ++v) {
      model_err[region[v]].push_back(row_model[v]);
      linear_err[region[v]].push_back(row_linear[v]);
      vertex_model[v] += row_model[v] / rows.size();
      vertex_linear[v] += row_linear[v] / rows.size();
    }
    all_model.insert(all_model.end(), row_model.begin(), row_model.end());
    all_linear.insert(all_linear.end(), row_linear.begin(), row_linear.end());
  }
  Json result;
  const ErrorStats m = error_stats(all_model), l = error_stats(all_linear);
  result["rows"] = rows.size();
  result["model"] = m.json();
  result["linear"] = l.json();
  Json per_region = Json::object();
  std::ofstream csv(dir / "regions.csv");
  csv << "region,vertices,model_mean_mm,model_p95_mm,model_max_mm,linear_mean_mm,linear_p95_mm,linear_max_mm\n";
  const auto overall_row = [&](const std::string& name, long long nv, const ErrorStats& a, const ErrorStats& b) {
    csv << name << ',' << nv << ',' << a.mean << ',' << a.p95 << ',' << a.max << ',' << b.mean << ',' << b.p95 << ','
        << b.max << '\n';
  };
  overall_row("all", V, m, l);
  for (std::size_t k = 0; k < names.size(); ++k) {
    const long long nv = std::count(region.begin(), region.end(), int(k));
    if (nv == 0) continue;
    const ErrorStats a = error_stats(model_err[k]), b = error_stats(linear_err[k]);
    per_region[names[k]] = {{"vertices", nv}, {"model", a.json()}, {"linear", b.json()}};
    overall_row(names[k], nv, a, b);
  }
  csv.close();
  result["regions"] = per_region;
  result["region_rule"] = "position bands of the neutral skin (docs/training.md)";

  // Error meshes: the first evaluated identity's neutral, one colour scale for both.
  const Eigen::VectorXf& neutral = ds.identities[ds.identity[rows.front()]].neutral;
  const double colour_max = std::max(l.p95, m.p95);
  write_error_ply(dir / "errors_model.ply", neutral, ds.faces, vertex_model, colour_max);
  write_error_ply(dir / "errors_linear.ply", neutral, ds.faces, vertex_linear, colour_max);
  result["colour_max_mm"] = colour_max;

  // The chart: jobs/plot_eval.py draws regions.csv when python3 has matplotlib.
  const std::string python = "/usr/bin/python3";
  const std::string cmd = python + " '" SOFTDECA_PLOT_SCRIPT "' '" + (dir / "regions.csv").string() + "' '" +
                          (dir / "errors.png").string() + "' > /dev/null 2>&1";
  const bool have_python = std::filesystem::exists(python) && std::filesystem::exists(SOFTDECA_PLOT_SCRIPT);
  const int rc = have_python ? std::system(cmd.c_str()) : -1;
  if (rc == 0 && std::filesystem::exists(dir / "errors.png")) {
    result["png"] = "errors.png";
  } else {
    result["png"] = nullptr;
    result["png_skipped"] = have_python ? "jobs/plot_eval.py failed (python3-matplotlib missing?)"
                                        : "no /usr/bin/python3 or jobs/plot_eval.py";
    log::info("eval: PNG chart skipped (%s)", result["png_skipped"].get<std::string>().c_str());
  }
  return result;
}

}  // namespace softdeca::train
