// Training options: each key declared once with its default and range (see config.hpp).
#include "train/config.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/toml_error.hpp"

namespace softdeca::train {
namespace {

/// A declared key: how to read it into a TrainConfig.
struct Key {
  ConfigKey doc;
  std::function<void(const toml::node&, TrainConfig&, const std::string& file)> read;
};

[[noreturn]] void bad(const std::string& file, const std::string& name, const std::string& expected) {
  throw InputError(file, name, "bad value (expected " + expected + ")");
}

template <class Setter>
Key real_key(const std::string& name, double def, double lo, double hi, bool lo_open, const std::string& help,
             Setter set) {
  std::ostringstream range;
  range << "a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  const std::string r = range.str();
  return {{name, std::to_string(def), r, help}, [=](const toml::node& n, TrainConfig& c, const std::string& f) {
            const auto v = n.value<double>();
            if (!v || !std::isfinite(*v) || *v > hi || *v < lo || (lo_open && *v == lo)) bad(f, name, r);
            set(c, *v);
          }};
}

template <class Setter>
Key int_key(const std::string& name, long long def, long long lo, long long hi, const std::string& help, Setter set) {
  const std::string r = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return {{name, std::to_string(def), r, help}, [=](const toml::node& n, TrainConfig& c, const std::string& f) {
            if (!n.is_integer()) bad(f, name, r);
            const long long v = *n.value<long long>();
            if (v < lo || v > hi) bad(f, name, r);
            set(c, v);
          }};
}

template <class Setter>
Key holdout_key(const std::string& name, const std::string& help, Setter set) {
  const std::string r = "\"last\", \"random\", \"none\" or an index >= 0";
  return {{name, "\"last\"", r, help}, [=](const toml::node& n, TrainConfig& c, const std::string& f) {
            if (n.is_string()) {
              const std::string s = *n.value<std::string>();
              if (s != "last" && s != "random" && s != "none") bad(f, name, r);
              set(c, s);
            } else if (n.is_integer() && *n.value<long long>() >= 0 && *n.value<long long>() < (1 << 30)) {
              set(c, std::to_string(*n.value<long long>()));
            } else {
              bad(f, name, r);
            }
          }};
}

template <class Setter>
Key activation_key(const std::string& name, const std::string& def, const std::string& help, Setter set) {
  const std::string r = "one of identity, relu, tanh, silu";
  return {{name, "\"" + def + "\"", r, help}, [=](const toml::node& n, TrainConfig& c, const std::string& f) {
            const auto s = n.value<std::string>();
            if (!s || (*s != "identity" && *s != "relu" && *s != "tanh" && *s != "silu")) bad(f, name, r);
            set(c, activation_from_name(*s));
          }};
}

template <class Setter>
Key sizes_key(const std::string& name, const std::string& def, std::size_t min_len, std::size_t max_len, int max_width,
              const std::string& help, Setter set) {
  const std::string r = "an array of " + std::to_string(min_len) + " to " + std::to_string(max_len) +
                        " integers in [1, " + std::to_string(max_width) + "]";
  return {{name, def, r, help}, [=](const toml::node& n, TrainConfig& c, const std::string& f) {
            const toml::array* a = n.as_array();
            if (!a || a->size() < min_len || a->size() > max_len) bad(f, name, r);
            std::vector<int> v;
            for (const auto& e : *a) {
              if (!e.is_integer() || *e.value<long long>() < 1 || *e.value<long long>() > max_width) bad(f, name, r);
              v.push_back(static_cast<int>(*e.value<long long>()));
            }
            set(c, v);
          }};
}

const std::vector<Key>& keys() {
  static const std::vector<Key> k = {
      real_key("pca.correction_variance", 0.999, 0.5, 1.0, false,
               "K = fewest correction components whose variance reaches this share",
               [](TrainConfig& c, double v) { c.correction_variance = v; }),
      int_key("pca.max_components", 64, 1, 256, "cap on K", [](TrainConfig& c, long long v) { c.max_components = int(v); }),
      real_key("pca.correction_support", 0.9999, 0.9, 1.0, false,
               "the basis lives on the fewest vertices carrying this share of the correction energy",
               [](TrainConfig& c, double v) { c.correction_support = v; }),
      real_key("pca.correction_row_drop", 0.0, 0.0, 0.1, false,
               "share of the components' variance given up by zeroing each basis vector's smallest vertex rows",
               [](TrainConfig& c, double v) { c.correction_row_drop = v; }),
      {{"pca.basis_encoding", "\"bfloat16\"", "\"int16\", \"bfloat16\" or \"float32\"",
        "storage of the correction basis in the model file (bfloat16: 8 significant bits, half the bytes, "
        "the fastest kernel, format version 3; int16: per-vector scale, half the bytes, version 2)"},
       [](const toml::node& n, TrainConfig& c, const std::string& f) {
         const auto s = n.value<std::string>();
         if (!s || (*s != "int16" && *s != "bfloat16" && *s != "float32"))
           bad(f, "pca.basis_encoding", "\"int16\", \"bfloat16\" or \"float32\"");
         c.basis_encoding = *s;
       }},
      int_key("pca.identity_components", 16, 0, 64, "cap on D_id (also <= training identities - 1)",
              [](TrainConfig& c, long long v) { c.identity_components = int(v); }),
      holdout_key("split.test_identity", "identity of the test rows (\"last\": the last one when there are >= 4)",
                  [](TrainConfig& c, const std::string& s) { c.test_identity = s; }),
      holdout_key("split.test_material", "material of the test rows (\"last\": the last one when there are >= 3)",
                  [](TrainConfig& c, const std::string& s) { c.test_material = s; }),
      holdout_key("split.validation_identity",
                  "identity of the validation rows, among the non-test ones (\"last\": when >= 3 remain)",
                  [](TrainConfig& c, const std::string& s) { c.validation_identity = s; }),
      holdout_key("split.validation_material",
                  "material of the validation rows, among the non-test ones (\"last\": when >= 2 remain)",
                  [](TrainConfig& c, const std::string& s) { c.validation_material = s; }),
      int_key("split.seed", 1, 0, std::numeric_limits<long long>::max(), "seed of the \"random\" split choices",
              [](TrainConfig& c, long long v) { c.split_seed = static_cast<unsigned long long>(v); }),
      sizes_key("hypernet.hidden", "[64, 64]", 1, 4, 1024, "hidden widths of H",
                [](TrainConfig& c, std::vector<int> v) { c.net.hyper_hidden = v; }),
      activation_key("hypernet.activation", "tanh", "activation of H's hidden layers",
                     [](TrainConfig& c, Activation a) { c.net.hyper_activation = a; }),
      sizes_key("hypernet.main_hidden", "[32]", 1, 3, 256, "hidden widths of the per-frame network f_theta",
                [](TrainConfig& c, std::vector<int> v) { c.net.main_hidden = v; }),
      activation_key("hypernet.main_activation", "silu", "activation of f_theta's hidden layers",
                     [](TrainConfig& c, Activation a) { c.net.main_activation = a; }),
      sizes_key("baseline.hidden", "[128, 128]", 1, 4, 1024, "hidden widths of the baseline MLP",
                [](TrainConfig& c, std::vector<int> v) { c.net.baseline_hidden = v; }),
      activation_key("baseline.activation", "silu", "activation of the baseline's hidden layers",
                     [](TrainConfig& c, Activation a) { c.net.baseline_activation = a; }),
      int_key("train.epochs", 2000, 1, 1000000, "maximum epochs", [](TrainConfig& c, long long v) { c.net.epochs = int(v); }),
      int_key("train.patience", 200, 1, 1000000, "early stopping: epochs without a better validation loss",
              [](TrainConfig& c, long long v) { c.net.patience = int(v); }),
      real_key("train.learning_rate", 1e-3, 0.0, 1.0, true, "Adam's learning rate",
               [](TrainConfig& c, double v) { c.net.learning_rate = v; }),
      int_key("train.batch_size", 0, 0, 100000000, "rows per minibatch (0: full batch)",
              [](TrainConfig& c, long long v) { c.net.batch_size = int(v); }),
      real_key("train.weight_decay", 0.0, 0.0, 1.0, false,
               "L2 penalty on the weight matrices (not biases) added to each step's loss",
               [](TrainConfig& c, double v) { c.net.weight_decay = v; }),
      real_key("train.descriptor_noise", 0.5, 0.0, 10.0, false,
               "std of Gaussian noise added to the descriptors z (standardised units) in each training step",
               [](TrainConfig& c, double v) { c.net.descriptor_noise = v; }),
      int_key("train.seed", 1, 0, std::numeric_limits<long long>::max(), "seed of the initial weights and minibatch order",
              [](TrainConfig& c, long long v) { c.net.seed = static_cast<unsigned long long>(v); }),
      int_key("train.threads", 1, 1, 64, "libtorch threads (results are bitwise reproducible for one count)",
              [](TrainConfig& c, long long v) { c.net.threads = int(v); }),
      int_key("train.log_every", 50, 1, 1000000, "progress line every this many epochs",
              [](TrainConfig& c, long long v) { c.net.log_every = int(v); }),
  };
  return k;
}

}  // namespace

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> docs = [] {
    std::vector<ConfigKey> d;
    for (const auto& k : keys()) d.push_back(k.doc);
    return d;
  }();
  return docs;
}

TrainConfig read_train_config(const std::string& path) {
  TrainConfig c;
  c.file = path;
  if (path.empty()) return c;
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, "", "no such file (expected a TOML config)");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw toml_syntax_error(path, e);
  }
  for (const auto& [table_key, node] : root) {
    const std::string table(table_key.str());
    const toml::table* t = node.as_table();
    if (!t) throw InputError(path, table, "unknown key (expected tables pca, split, hypernet, baseline, train)");
    for (const auto& [key, value] : *t) {
      const std::string name = table + "." + std::string(key.str());
      const Key* found = nullptr;
      for (const auto& k : keys()) if (k.doc.name == name) found = &k;
      if (!found) {
        std::string known;
        for (const auto& k : keys()) known += (known.empty() ? "" : ", ") + k.doc.name;
        throw InputError(path, name, "unknown key (expected one of " + known + ")");
      }
      found->read(value, c, path);
    }
  }
  return c;
}

}  // namespace softdeca::train
