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
  /// How the file stores the correction basis: "int16" (per-vector scale, half the bytes of
  /// float32; every reported error is of the quantized basis), "bfloat16" (each value rounded
  /// to 8 significant bits, half the bytes; the library's fused_bf16 kernel) or "float32".
  std::string basis_encoding = "bfloat16";
  int identity_components = 16;     ///< cap on D_id (also <= training identities - 1)
  /// Whole identities and materials held out (docs/training.md "Splits"): "last", "random"
  /// (drawn with split_seed), "none" or an index. The test ones are chosen first and never used for
  /// early stopping or model selection; the validation ones are chosen among the rest.
  std::string test_identity = "last";        ///< "last": the last identity when there are >= 4
  std::string test_material = "last";        ///< "last": the last material when there are >= 3
  std::string validation_identity = "last";  ///< "last": the last non-test identity when >= 3 remain
  std::string validation_material = "last";  ///< "last": the last non-test material when >= 2 remain
  unsigned long long split_seed = 1;         ///< seed of the "random" choices
  NetOptions net;
};

/// One declared key: "table.key", its default and accepted values (for messages and docs).
struct ConfigKey {
  std::string name, default_text, range_text, help;
};
const std::vector<ConfigKey>& config_keys();

/// Reads `path` ("" gives the defaults). InputError(path, "table.key", "... (expected ...)") for
/// an unknown key, a wrong type or a value out of range; nothing else is checked here (split
/// indices are checked against the data by the trainer).
TrainConfig read_train_config(const std::string& path);

}  // namespace softdeca::train
