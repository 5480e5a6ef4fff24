#pragma once
// `softdeca train`: descriptors, splits, correction basis, both networks, the model file.
// Torch-free (the networks live in networks.cpp).
#include <filesystem>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "train/config.hpp"
#include "train/dataset.hpp"
#include "train/model_file.hpp"
#include "train/networks.hpp"

namespace softdeca::train {

/// Which rows train, which validate (early stopping, the kept epoch, the baseline comparison)
/// and which test (whole identities and materials that no choice of the run ever sees):
///   test       = rows of the test identity or the test material
///   validation = the other rows of the validation identity or the validation material
///   train      = the rest
struct Split {
  std::vector<long long> train, validation, test;
  int test_identity = -1, test_material = -1;              ///< -1: none
  int validation_identity = -1, validation_material = -1;  ///< -1: none
  std::string note;                     ///< e.g. why no identity is held out
  bool validation_is_training = false;  ///< no validation row: early stopping on the training rows
};
/// Resolves the config's split choices against the data (InputError(config file, key, ...) for
/// an index out of range, a validation choice equal to the test one, or no training row left).
Split make_split(const Dataset& ds, const TrainConfig& cfg);

/// Everything one training run produces.
struct TrainResult {
  SdmModel model;
  Split split;
  TrainedNet hypernet, baseline;
  NetData train_data, val_data, test_data;  ///< inputs and normalised targets (test: empty without test rows)
  Json summary;
};

/// Trains on `ds` and fills the model (not written yet).
TrainResult train_model(const Dataset& ds, const TrainConfig& cfg, const std::string& created_by);

/// Writes model.sdm, training_curve.csv and summary.json (given extra fields) into `dir`.
void write_model_dir(const TrainResult& r, const std::filesystem::path& dir);

/// The rows of `ds` in one part ("train", "validation" or "test") of the split of a model
/// trained with `summary` (summary.json's "split": identities by name, materials by parameter
/// row, classified as make_split does). InputError(summary_file, "split", ...) when the summary
/// has no such part (a model trained before the test split has only "holdout_*": its
/// validation rows).
std::vector<long long> split_rows(const Dataset& ds, const Json& summary, const std::string& part,
                                  const std::string& summary_file);

}  // namespace softdeca::train
