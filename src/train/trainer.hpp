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

/// Which rows train and which are held out (validation and `softdeca eval`'s default rows).
struct Split {
  std::vector<long long> train, held_out;
  int holdout_identity = -1;  ///< index into Dataset::identities, -1: none
  int holdout_material = -1;  ///< row of Dataset::materials, -1: none
  std::string note;           ///< e.g. why no identity is held out
  bool validation_is_training = false;  ///< nothing held out: validation on the training rows
};
/// Resolves the config's holdout choices against the data (InputError(config file, key, ...)
/// for an index out of range or a split that leaves no training row).
Split make_split(const Dataset& ds, const TrainConfig& cfg);

/// Everything one training run produces.
struct TrainResult {
  SdmModel model;
  Split split;
  TrainedNet hypernet, baseline;
  NetData train_data, val_data;  ///< inputs and normalised targets (for tests)
  Json summary;
};

/// Trains on `ds` and fills the model (not written yet).
TrainResult train_model(const Dataset& ds, const TrainConfig& cfg, const std::string& created_by);

/// Writes model.sdm, training_curve.csv and summary.json (given extra fields) into `dir`.
void write_model_dir(const TrainResult& r, const std::filesystem::path& dir);

/// The held-out rows of `ds` for a model trained with `summary` (summary.json's "split").
std::vector<long long> held_out_rows(const Dataset& ds, const Json& summary);

}  // namespace softdeca::train
