// The template cache key (lhm/template_key.hpp, issue 13): a cached model is used only when the
// key stored on its model.h5 is this build's key for the options asked for. A synthetic head
// (no template build) stands in for the cached template: the check does not look at the content.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/h5.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/template_key.hpp"
#include "lhm/tet_layers.hpp"
#include "synthetic_head.hpp"

using namespace softdeca;
namespace fs = std::filesystem;

namespace {

lhm::TemplateOptions options(int level, int layers) {
  lhm::TemplateOptions o;
  o.level = level;
  o.layers = layers;
  return o;
}

fs::path work_dir() {
  static const fs::path d = fs::temp_directory_path() / ("softdeca_template_key_" + std::to_string(::getpid()));
  return d;
}

lhm::HeadModel small_model() {
  lhm::HeadModel m = test::synthetic_head(2);
  lhm::build_tet_layers(m, 1);
  lhm::embed_skin(m);
  return m;
}

}  // namespace

TEST(TemplateKey, ChangesWithEveryInputAndIsStable) {
  const std::string k = lhm::template_key(options(3, 1));
  EXPECT_EQ(k.size(), 16u);
  EXPECT_EQ(k, lhm::template_key(options(3, 1)));
  EXPECT_NE(k, lhm::template_key(options(4, 1)));
  EXPECT_NE(k, lhm::template_key(options(3, 2)));
  lhm::TemplateOptions finer = options(3, 1);
  finer.skin_edge_mm = 2.5;
  EXPECT_NE(k, lhm::template_key(finer));
}

TEST(TemplateKey, AModelWhoseStoredKeyDiffersIsNotUsed) {
  const fs::path dir = work_dir() / "cache";
  fs::remove_all(dir);
  const std::string key = lhm::template_key(options(3, 1));
  const lhm::HeadModel m = small_model();
  std::string why;

  // Written without a key (a cache of a build before keys): not used.
  lhm::save_model(m, dir);
  EXPECT_EQ(lhm::stored_template_key(dir), "");
  EXPECT_FALSE(lhm::load_keyed_model(dir, key, &why).has_value());
  EXPECT_NE(why.find("no template_key"), std::string::npos) << why;

  // Written with the key by replace_model: used, and it is the model that was written.
  lhm::replace_model(m, dir, key);
  EXPECT_EQ(lhm::stored_template_key(dir), key);
  const auto loaded = lhm::load_keyed_model(dir, key, &why);
  ASSERT_TRUE(loaded.has_value()) << why;
  EXPECT_EQ(loaded->tets.mesh.T, m.tets.mesh.T);

  // The same file asked for with another key (another generator, level or layer count): not used.
  why.clear();
  EXPECT_FALSE(lhm::load_keyed_model(dir, lhm::template_key(options(4, 1)), &why).has_value());
  EXPECT_NE(why.find("template_key " + key), std::string::npos) << why;

  // A stored key that differs from the one asked for (a pre-release generator's file): not used.
  lhm::save_model(m, dir);
  lhm::store_template_key(dir, "0123456789abcdef");
  why.clear();
  EXPECT_FALSE(lhm::load_keyed_model(dir, key, &why).has_value());
  EXPECT_NE(why.find("0123456789abcdef"), std::string::npos) << why;

  EXPECT_FALSE(lhm::load_keyed_model(work_dir() / "absent", key, &why).has_value());
  fs::remove_all(work_dir());
}
