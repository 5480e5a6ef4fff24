// softdeca train: from usable rows to a model file (see trainer.hpp and docs/training.md).
#include "train/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include <Eigen/Cholesky>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "train/metrics.hpp"
#include "train/pca.hpp"

namespace softdeca::train {
namespace {

std::string config_name(const TrainConfig& cfg) { return cfg.file.empty() ? "--config (defaults)" : cfg.file; }

/// "last" / "random" / "none" / index -> index or -1. `excluded` (or -1) is the test choice,
/// which a validation choice skips; "last" and "random" need `needs` candidates, else none.
int resolve_holdout(const std::string& choice, int count, int excluded, int needs, std::mt19937_64& rng,
                    const TrainConfig& cfg, const std::string& key, const std::string& what, std::string& note) {
  const int candidates = count - (excluded >= 0 ? 1 : 0);
  const std::string plural = what == "identity" ? "identities" : what + "s";
  const auto nth_candidate = [&](int k) { return excluded >= 0 && k >= excluded ? k + 1 : k; };
  if (choice == "none") return -1;
  if (choice == "last" || choice == "random") {
    // One draw per choice whether used or not, so that a choice does not shift the later ones.
    const std::uint64_t draw = rng();
    if (candidates >= needs) return nth_candidate(choice == "last" ? candidates - 1 : int(draw % std::uint64_t(candidates)));
    note += (note.empty() ? "" : "; ") + std::string("only ") + std::to_string(candidates) + " " +
            (candidates == 1 ? what : plural) + " for " + key + " (needs " + std::to_string(needs) + "): none held out";
    return -1;
  }
  const int k = std::stoi(choice);
  if (k >= count)
    throw InputError(config_name(cfg), key, "index " + choice + " out of range (expected < " + std::to_string(count) +
                     " " + plural + " in the data)");
  if (k == excluded)
    throw InputError(config_name(cfg), key, "index " + choice + " is the test " + what + " (expected another one)");
  return k;
}

/// Per-row descriptors z = [z_id, z_mat] from the model's IDPCA and MATNORM (file precision).
MatXd descriptors(const SdmModel& m, const Dataset& ds, const std::vector<long long>& rows) {
  const Eigen::Index d_id = m.idpca_basis.rows(), d_mat = m.matnorm_offset.size();
  std::vector<Eigen::VectorXd> z_id(ds.identities.size());
  MatXd z(rows.size(), d_id + d_mat);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const int i = ds.identity[rows[k]];
    if (z_id[i].size() != d_id || d_id == 0) z_id[i] = identity_code(m, ds.identities[i].neutral);
    z.row(k).head(d_id) = z_id[i].transpose();
    z.row(k).tail(d_mat) = material_code(m, ds.materials.row(ds.material[rows[k]]).transpose()).transpose();
  }
  return z;
}

/// Least-squares coefficients of the corrections d = x_FEM - linear on the stored CORR rows B
/// (K by 3V, float32 as stored; orthogonal unless rows were dropped):
///   c = argmin |d - mean - B^T c|^2 = (B B^T)^-1 B (d - mean)
MatXd target_coefficients(const SdmModel& m, const Dataset& ds, const std::vector<long long>& rows) {
  const Eigen::MatrixXd B = m.corr_basis.cast<double>();
  const Eigen::LDLT<Eigen::MatrixXd> gram((B * B.transpose()).eval());
  MatXd c(rows.size(), B.rows());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Eigen::VectorXd d = (ds.positions.row(rows[k]).cast<double>() - ds.linear.row(rows[k]).cast<double>()).transpose() -
                              m.corr_mean.cast<double>();
    c.row(k) = gram.solve(B * d).transpose();
  }
  return c;
}

/// What storing the basis costs: per row's target coefficients c and vertex v, the length of
/// sum_k c_k (B_stored - B_float)_kv (mm), i.e. the stored basis' reconstruction against the float
/// basis' with the same coefficients. Rows in chunks of 64 (a 64 by 3V product each).
ErrorStats quantization_errors_mm(const MatXf& delta, const MatXd& c) {
  std::vector<double> e;
  if ((delta.array() == 0.0f).all()) return error_stats(std::vector<double>(std::size_t(c.rows()) * std::size_t(delta.cols() / 3), 0.0));
  for (Eigen::Index first = 0; first < c.rows(); first += 64) {
    const Eigen::Index n = std::min<Eigen::Index>(64, c.rows() - first);
    const MatXf change = c.middleRows(first, n).cast<float>() * delta;
    for (Eigen::Index r = 0; r < n; ++r)
      for (Eigen::Index v = 0; v < change.cols() / 3; ++v) e.push_back(double(change.block(r, 3 * v, 1, 3).norm()));
  }
  return error_stats(std::move(e));
}

/// Vertex errors of x = linear + corr_mean + sum_k c_k B_k against the FEM for `rows`.
ErrorStats reconstruction_errors(const SdmModel& m, const Dataset& ds, const std::vector<long long>& rows,
                                 const MatXd& c) {
  std::vector<double> e;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Eigen::VectorXd x = ds.linear.row(rows[k]).transpose().cast<double>() + correction(m, c.row(k).transpose());
    vertex_errors(x, ds.positions.row(rows[k]), e);
  }
  return error_stats(std::move(e));
}

ErrorStats linear_errors(const Dataset& ds, const std::vector<long long>& rows) {
  std::vector<double> e;
  for (long long r : rows) vertex_errors(ds.linear.row(r), ds.positions.row(r), e);
  return error_stats(std::move(e));
}

Json layers_json(const std::vector<int>& sizes, Activation a) {
  return {{"sizes", sizes}, {"activation", activation_name(a)}};
}

}  // namespace

Split make_split(const Dataset& ds, const TrainConfig& cfg) {
  Split s;
  std::mt19937_64 rng(cfg.split_seed);
  const int I = int(ds.identities.size()), M = int(ds.materials.rows());
  s.test_identity = resolve_holdout(cfg.test_identity, I, -1, 4, rng, cfg, "split.test_identity", "identity", s.note);
  s.test_material = resolve_holdout(cfg.test_material, M, -1, 3, rng, cfg, "split.test_material", "material", s.note);
  s.validation_identity = resolve_holdout(cfg.validation_identity, I, s.test_identity, 3, rng, cfg,
                                          "split.validation_identity", "identity", s.note);
  s.validation_material = resolve_holdout(cfg.validation_material, M, s.test_material, 2, rng, cfg,
                                          "split.validation_material", "material", s.note);
  for (long long r = 0; r < ds.rows(); ++r) {
    const int i = ds.identity[r], j = ds.material[r];
    if (i == s.test_identity || j == s.test_material) s.test.push_back(r);
    else if (i == s.validation_identity || j == s.validation_material) s.validation.push_back(r);
    else s.train.push_back(r);
  }
  if (s.train.empty())
    throw InputError(config_name(cfg), "split", "no training row left after the holdouts (expected more identities or materials)");
  if (s.validation.empty()) {
    s.validation_is_training = true;
    s.note += (s.note.empty() ? "" : "; ") + std::string("no validation row: early stopping on the training rows");
  }
  if (s.test.empty()) s.note += (s.note.empty() ? "" : "; ") + std::string("no test row");
  return s;
}

TrainResult train_model(const Dataset& ds, const TrainConfig& cfg, const std::string& created_by) {
  Timer total;
  Json timings;
  TrainResult R;
  R.split = make_split(ds, cfg);
  const Split& split = R.split;
  const std::vector<long long>& val_rows = split.validation_is_training ? split.train : split.validation;
  SdmModel& m = R.model;
  const int V = ds.num_vertices, n3 = ds.vertices3();
  m.num_vertices = V;
  m.faces = ds.faces;

  // Identity descriptor: PCA of the training identities' neutral skins.
  Timer timer;
  std::set<int> train_ids;
  std::set<int> train_mats;
  for (long long r : split.train) { train_ids.insert(ds.identity[r]); train_mats.insert(ds.material[r]); }
  MatXd neutrals(train_ids.size(), n3);
  {
    int k = 0;
    for (int i : train_ids) neutrals.row(k++) = ds.identities[i].neutral.cast<double>().transpose();
  }
  const int d_id_cap = std::min<int>(int(train_ids.size()) - 1, cfg.identity_components);
  const Pca id_pca = pca_gram(neutrals, d_id_cap, 1.0);
  m.idpca_mean = id_pca.mean.cast<float>();
  m.idpca_basis = id_pca.basis.cast<float>();
  m.idpca_scale = id_pca.variances.cwiseSqrt().cast<float>();

  // Material descriptor: z_j = (p_j - mean_j) / std_j over the training materials; a parameter
  // that does not vary gets scale |mean_j| (or 1 for 0), so z stays dimensionless.
  const Eigen::Index P = ds.materials.cols();
  MatXd mats(train_mats.size(), P);
  {
    int k = 0;
    for (int j : train_mats) mats.row(k++) = ds.materials.row(j);
  }
  m.matnorm_offset = mats.colwise().mean().transpose();
  m.matnorm_scale.resize(P);
  for (Eigen::Index j = 0; j < P; ++j) {
    const double sd = std::sqrt((mats.col(j).array() - m.matnorm_offset(j)).square().mean());
    const double mean = std::abs(m.matnorm_offset(j));
    m.matnorm_scale(j) = sd > 1e-9 * (mean + 1) ? sd : (mean > 0 ? mean : 1.0);
  }

  // Correction basis: PCA of d = x_FEM - linear over the training rows, stored scaled by s
  // (the RMS coefficient) so that the networks predict coefficients of order 1.
  MatXd D(split.train.size(), n3);
  for (std::size_t k = 0; k < split.train.size(); ++k)
    D.row(k) = ds.positions.row(split.train[k]).cast<double>() - ds.linear.row(split.train[k]).cast<double>();
  const CorrectionSupport support = restrict_to_support(D, cfg.correction_support);
  Pca corr_pca = pca_gram(D, cfg.max_components, cfg.correction_variance);
  corr_pca.mean = support.mean;  // the mean stays dense: it is added once per identity, not per frame
  const RowDrop row_drop = drop_small_rows(corr_pca, cfg.correction_row_drop);
  D.resize(0, 0);
  const int K = static_cast<int>(corr_pca.basis.rows());
  if (K == 0)
    throw InputError(ds.files[0], "/samples/positions",
                     "the corrections x_FEM - linear do not vary over the training rows (expected FEM results)");
  const double s = std::sqrt(corr_pca.variances.mean());
  m.corr_mean = corr_pca.mean.cast<float>();
  m.corr_basis = (s * corr_pca.basis).cast<float>();
  // int16 or bfloat16 storage: the basis is put on its grid before the targets and every error
  // are computed, so the trainer's figures and predictions are those of the stored values.
  const MatXf float_basis = m.corr_basis;
  if (cfg.basis_encoding == "int16") m.corr_scale = infer::quantize_basis_i16(m.corr_basis);
  if (cfg.basis_encoding == "bfloat16") {
    infer::quantize_basis_bf16(m.corr_basis);
    m.corr_bfloat16 = true;
  }
  const MatXf quantization_delta = m.corr_basis - float_basis;
  const double quantization_change = double(quantization_delta.cwiseAbs().maxCoeff());
  timings["pca"] = timer.seconds();
  log::info("train: K = %d correction components (%.4f %% of the variance), D_id = %ld, D_mat = %ld", K,
            100 * corr_pca.explained(), static_cast<long>(m.idpca_basis.rows()), static_cast<long>(P));

  // Network inputs and targets.
  R.train_data = {descriptors(m, ds, split.train), ds.weights(split.train, Eigen::all), target_coefficients(m, ds, split.train)};
  R.val_data = {descriptors(m, ds, val_rows), ds.weights(val_rows, Eigen::all), target_coefficients(m, ds, val_rows)};
  if (!split.test.empty())  // the test rows: their descriptors and targets for the report only
    R.test_data = {descriptors(m, ds, split.test), ds.weights(split.test, Eigen::all), target_coefficients(m, ds, split.test)};
  NetOptions opt = cfg.net;
  opt.loss_to_mm2 = s * s * K / V;
  const Json quantization_errors = {{"train", quantization_errors_mm(quantization_delta, R.train_data.c).json()},
                                    {"test", split.test.empty() ? Json(nullptr)
                                                                : quantization_errors_mm(quantization_delta, R.test_data.c).json()}};

  const auto progress = [](const std::string& net, int epoch, int epochs, double tr, double va, double secs) {
    const double eta = secs / epoch * (epochs - epoch);
    log::info("train: %-8s epoch %5d/%d  train %.4f mm  val %.4f mm  (%.1f s, ETA <= %.0f s)", net.c_str(), epoch,
              epochs, tr, va, secs, eta);
  };
  R.hypernet = train_hypernet(R.train_data, R.val_data, opt, progress);
  R.baseline = train_baseline(R.train_data, R.val_data, opt, progress);
  timings["hypernet"] = R.hypernet.seconds;
  timings["baseline"] = R.baseline.seconds;

  // The model file's networks.
  m.hyper = R.hypernet.layers;
  m.main = R.hypernet.main;
  // RIG: the mean training identity.
  m.rig_neutral = Eigen::VectorXf::Zero(n3);
  m.rig_deltas = MatXf::Zero(52, n3);
  for (int i : train_ids) {
    m.rig_neutral += ds.identities[i].neutral / float(train_ids.size());
    m.rig_deltas += ds.identities[i].deltas / float(train_ids.size());
  }

  // Errors (mm) on the training, validation and test rows.
  timer.reset();
  auto figures = [&](const std::vector<long long>& rows, const NetData& data) {
    return Json{{"hypernet", reconstruction_errors(m, ds, rows, torch_predict_hypernet(R.hypernet, data.z, data.w)).json()},
                {"baseline", reconstruction_errors(m, ds, rows, torch_predict_baseline(R.baseline, data.z, data.w)).json()},
                {"pca_projection", reconstruction_errors(m, ds, rows, data.c).json()},
                {"linear", linear_errors(ds, rows).json()}};
  };
  Json errors = {{"train", figures(split.train, R.train_data)}, {"validation", figures(val_rows, R.val_data)},
                 {"test", split.test.empty() ? Json(nullptr) : figures(split.test, R.test_data)}};
  timings["errors"] = timer.seconds();
  timings["total"] = total.seconds();

  // Summary.
  // The split by identity name and material parameter row (what split_rows() reads back).
  const auto material_row = [&](int j) {
    return std::vector<double>(ds.materials.row(j).data(), ds.materials.row(j).data() + P);
  };
  Json split_json;
  for (const char* part : {"test", "validation"}) {
    const bool test = std::string(part) == "test";
    const int i = test ? split.test_identity : split.validation_identity;
    const int j = test ? split.test_material : split.validation_material;
    split_json[std::string(part) + "_identities"] = i >= 0 ? Json::array({ds.identities[i].name}) : Json::array();
    split_json[std::string(part) + "_materials"] = j >= 0 ? Json::array({material_row(j)}) : Json::array();
  }
  split_json["test_material_indices"] = split.test_material >= 0 ? Json::array({split.test_material}) : Json::array();
  split_json["validation_material_indices"] =
      split.validation_material >= 0 ? Json::array({split.validation_material}) : Json::array();
  split_json["seed"] = cfg.split_seed;
  split_json["train_rows"] = split.train.size();
  split_json["validation_rows"] = split.validation.size();
  split_json["test_rows"] = split.test.size();
  split_json["validation_is_training"] = split.validation_is_training;
  split_json["note"] = split.note;
  Json identities = Json::array();
  for (const auto& id : ds.identities) identities.push_back({{"name", id.name}, {"rig_source", id.source}});

  Json& S = R.summary;
  S["ok"] = true;
  S["files"] = ds.files;
  S["dataset"] = {{"rows_in_files", ds.rows_in_files}, {"usable_rows", ds.rows()}, {"rows_not_done", ds.rows_not_done},
                  {"rows_not_valid", ds.rows_not_valid}, {"vertices", V}, {"identities", identities},
                  {"materials", ds.materials.rows()}, {"physics_version", ds.physics_version},
                  {"physics_options", ds.physics_options},
                  {"template_version", ds.template_version}};
  // The fixed per-vertex material maps every row ran with (their exponent and the region
  // multipliers are material parameters, in material_names): null where the sweeps had none.
  const Json maps = ds.map_file.empty() && ds.youngs_map.empty() && ds.strength_map.empty()
                        ? Json(nullptr)
                        : Json{{"file", ds.map_file},
                               {"youngs_factor_values", ds.youngs_map.size()},
                               {"strength_factor_values", ds.strength_map.size()}};
  S["dataset"]["local_material_maps"] = maps;
  S["split"] = split_json;
  S["sizes"] = {{"K", K},
                {"correction_explained_variance", corr_pca.explained()},
                {"correction_variance_target", cfg.correction_variance},
                {"correction_coefficient_scale_mm", s},
                {"correction_support_vertices", support.vertices},
                {"correction_support_target", cfg.correction_support},
                {"correction_energy_outside_support", support.energy_dropped},
                {"correction_row_drop_target", cfg.correction_row_drop},
                {"correction_row_energy_dropped", row_drop.energy_dropped},
                {"correction_basis_encoding", cfg.basis_encoding},
                {"correction_quantization_max_change_mm", quantization_change},
                {"correction_quantization_error_mm", quantization_errors},
                {"correction_basis_density", double(row_drop.rows_kept) / double(std::max<long long>(row_drop.rows_total, 1))},
                {"D_id", m.idpca_basis.rows()},
                {"identity_explained_variance", id_pca.explained()},
                {"D_mat", P},
                {"material_names", ds.param_names},
                {"theta", m.theta_size()},
                {"hypernet_parameters", R.hypernet.parameters},
                {"baseline_parameters", R.baseline.parameters},
                {"hypernet", layers_json([&] { std::vector<int> v{int(m.hyper.front().W.cols())};
                                               for (const auto& l : m.hyper) v.push_back(int(l.W.rows()));
                                               return v; }(), cfg.net.hyper_activation)},
                {"main", layers_json([&] { std::vector<int> v{52};
                                           for (const auto& l : m.main) v.push_back(int(l.out));
                                           return v; }(), cfg.net.main_activation)},
                {"baseline", layers_json([&] { std::vector<int> v{int(m.hyper.front().W.cols()) + 52};
                                               for (const auto& l : R.baseline.layers) v.push_back(int(l.W.rows()));
                                               return v; }(), cfg.net.baseline_activation)}};
  S["training"] = {{"epochs_max", cfg.net.epochs}, {"patience", cfg.net.patience},
                   {"learning_rate", cfg.net.learning_rate}, {"batch_size", cfg.net.batch_size}, {"weight_decay", cfg.net.weight_decay},
                   {"descriptor_noise", cfg.net.descriptor_noise},
                   {"seed", cfg.net.seed}, {"threads", cfg.net.threads},
                   {"hypernet_epochs", R.hypernet.curve.size()}, {"hypernet_best_epoch", R.hypernet.best_epoch},
                   {"baseline_epochs", R.baseline.curve.size()}, {"baseline_best_epoch", R.baseline.best_epoch}};
  S["errors_mm"] = errors;
  S["hypernet_beats_baseline"] =
      errors["validation"]["hypernet"]["mean_mm"].get<double>() < errors["validation"]["baseline"]["mean_mm"].get<double>();
  S["timings_s"] = timings;

  Json meta = {{"blendshape_names", ds.blendshape_names}, {"units", "mm"}, {"material_names", ds.param_names},
               {"training", {{"K", K}, {"explained_variance", corr_pca.explained()}, {"split", split_json},
                             {"local_material_maps", maps},
                             {"validation_errors_mm", errors["validation"]["hypernet"]},
                             {"test_errors_mm", split.test.empty() ? Json(nullptr) : errors["test"]["hypernet"]}}},
               {"created_by", created_by}};
  m.meta_json = meta.dump();
  return R;
}

void write_model_dir(const TrainResult& r, const std::filesystem::path& dir) {
  write_sdm((dir / "model.sdm").string(), r.model);
  std::ofstream csv(dir / "training_curve.csv");
  csv << "epoch,hypernet_train_rms_mm,hypernet_val_rms_mm,baseline_train_rms_mm,baseline_val_rms_mm\n";
  const std::size_t n = std::max(r.hypernet.curve.size(), r.baseline.curve.size());
  for (std::size_t e = 0; e < n; ++e) {
    csv << e + 1;
    for (const auto* c : {&r.hypernet.curve, &r.baseline.curve}) {
      if (e < c->size()) csv << ',' << (*c)[e].train_rms_mm << ',' << (*c)[e].val_rms_mm;
      else csv << ",,";
    }
    csv << '\n';
  }
  csv.close();
  if (!csv) throw std::runtime_error("cannot write " + (dir / "training_curve.csv").string());
  write_json_atomic(dir / "summary.json", r.summary);
}

std::vector<long long> split_rows(const Dataset& ds, const Json& summary, const std::string& part,
                                  const std::string& summary_file) {
  if (!summary.contains("split")) throw InputError(summary_file, "split", "missing (expected a softdeca train summary)");
  const Json& split = summary.at("split");
  const bool legacy = !split.contains("test_identities");  // before the test split: holdout_* = validation
  if (legacy && part == "test")
    throw InputError(summary_file, "split.test_identities",
                     "missing: the model was trained before the test split (expected --rows validation or all)");
  const auto names = [&](const std::string& key) {
    std::set<std::string> ids;
    for (const auto& n : split.at(key)) ids.insert(n.get<std::string>());
    return ids;
  };
  const auto params = [&](const std::string& key) {
    std::vector<std::vector<double>> mats;
    for (const auto& p : split.at(key)) mats.push_back(p.get<std::vector<double>>());
    return mats;
  };
  const std::set<std::string> test_ids = legacy ? std::set<std::string>{} : names("test_identities");
  const std::set<std::string> val_ids = names(legacy ? "holdout_identities" : "validation_identities");
  const std::vector<std::vector<double>> test_mats = legacy ? std::vector<std::vector<double>>{} : params("test_materials");
  const std::vector<std::vector<double>> val_mats = params(legacy ? "holdout_materials" : "validation_materials");
  std::vector<long long> rows;
  for (long long r = 0; r < ds.rows(); ++r) {
    const std::string& name = ds.identities[ds.identity[r]].name;
    const std::vector<double> p(ds.materials.row(ds.material[r]).data(),
                                ds.materials.row(ds.material[r]).data() + ds.materials.cols());
    const auto has = [&](const std::vector<std::vector<double>>& m) { return std::find(m.begin(), m.end(), p) != m.end(); };
    const std::string in = test_ids.count(name) || has(test_mats) ? "test"
                           : val_ids.count(name) || has(val_mats) ? "validation"
                                                                  : "train";
    if (in == part) rows.push_back(r);
  }
  return rows;
}

}  // namespace softdeca::train
