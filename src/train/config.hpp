#pragma once
// `softdeca train --config FILE`: the training options (TOML). Every key is declared once in
// config.cpp (table, key, default, range, help); docs/training.md lists them. Torch-free.
#include <string>
#include <vector>

#include "train/networks.hpp"

namespace softdeca::train {

struct TrainConfig {
  std::string file;                 ///< the TOML file ("" = defaults)
  double correction_variance = 0.999;  ///< K: fewest correction components reaching this variance share
  int max_components = 64;          ///< cap on K
  /// The correction basis lives on the fewest vertices carrying this share of the centred
  /// corrections' energy (zero elsewhere, so the inference library's support kernel applies); 1: all.
  double correction_support = 0.9999;
  /// Each basis vector loses its (vector, vertex) rows of smallest variance, up to this share of
  /// the components' variance (0: none), so that the library's sparse kernel applies.
  double correction_row_drop = 0.0;
  int identity_components = 16;     ///< cap on D_id (also <= training identities - 1)
  std::string holdout_identity = "last";  ///< "last" (when >= 3 identities), "none" or an index
  std::string holdout_material = "last";  ///< "last" (when >= 2 materials), "none" or an index
  NetOptions net;
};

/// One declared key: "table.key", its default and accepted values (for messages and docs).
struct ConfigKey {
  std::string name, default_text, range_text, help;
};
const std::vector<ConfigKey>& config_keys();

/// Reads `path` ("" gives the defaults). InputError(path, "table.key", "... (expected ...)") for
/// an unknown key, a wrong type or a value out of range; nothing else is checked here (holdout
/// indices are checked against the data by the trainer).
TrainConfig read_train_config(const std::string& path);

}  // namespace softdeca::train
