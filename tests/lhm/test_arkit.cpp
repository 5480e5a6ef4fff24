#include <gtest/gtest.h>

#include <set>

#include "core/error.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;

TEST(Arkit, FiftyTwoUniqueNamesInAppleOrder) {
  const auto& n = lhm::arkit_names();
  EXPECT_EQ(n.front(), "browDownLeft");
  EXPECT_EQ(n[8], "eyeBlinkLeft");
  EXPECT_EQ(n[24], "jawOpen");
  EXPECT_EQ(n.back(), "tongueOut");
  EXPECT_EQ(std::set<std::string>(n.begin(), n.end()).size(), 52u);
  for (std::size_t i = 1; i < n.size(); ++i) EXPECT_LT(n[i - 1], n[i]) << "order at " << i;
  for (std::size_t i = 0; i < n.size(); ++i) EXPECT_EQ(lhm::arkit_index(n[i]), static_cast<int>(i));
}

TEST(Arkit, AcceptsTheThreeSpellings) {
  const int i = lhm::arkit_index("eyeBlinkLeft");
  EXPECT_EQ(i, 8);
  EXPECT_EQ(lhm::arkit_index("eyeBlink_L"), i);
  EXPECT_EQ(lhm::arkit_index("EyeBlinkLeft"), i);
  EXPECT_EQ(lhm::arkit_index("EYEBLINKLEFT"), i);
  EXPECT_EQ(lhm::arkit_index("mouthSmile_R"), lhm::arkit_index("mouthSmileRight"));
  EXPECT_EQ(lhm::arkit_index("JawOpen"), 24);
  EXPECT_EQ(lhm::arkit_index("eyeBlink"), -1);
  EXPECT_EQ(lhm::arkit_index("jawOpenLeft"), -1);
  EXPECT_EQ(lhm::arkit_index(""), -1);
}

TEST(Arkit, ParsesWeights) {
  const auto w = lhm::parse_weights(" jawOpen=0.6, mouthSmile_L = 1 ,", "--weights");
  EXPECT_DOUBLE_EQ(w[24], 0.6);
  EXPECT_DOUBLE_EQ(w[lhm::arkit_index("mouthSmileLeft")], 1.0);
  double sum = 0;
  for (double x : w) sum += x;
  EXPECT_DOUBLE_EQ(sum, 1.6);
  EXPECT_NO_THROW(lhm::parse_weights("", "x"));
}

TEST(Arkit, RejectsBadWeights) {
  auto message = [](const std::string& text) {
    try {
      lhm::parse_weights(text, "--weights");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("jawOpn=0.5").find("did you mean 'jawOpen'"), std::string::npos) << message("jawOpn=0.5");
  EXPECT_NE(message("jawOpen=1.5").find("expected 0..1"), std::string::npos);
  EXPECT_NE(message("jawOpen=-0.1").find("expected 0..1"), std::string::npos);
  EXPECT_NE(message("jawOpen=nan").find("not finite"), std::string::npos);
  EXPECT_NE(message("jawOpen=inf").find("not finite"), std::string::npos);
  EXPECT_NE(message("jawOpen=0.5x").find("not a number"), std::string::npos);
  EXPECT_NE(message("jawOpen=").find("not a number"), std::string::npos);
  EXPECT_NE(message("jawOpen").find("NAME=VALUE"), std::string::npos);
  EXPECT_NE(message("jawOpen=0.1,JawOpen=0.2").find("twice"), std::string::npos);
  EXPECT_NE(message("jawOpen=2").find("--weights"), std::string::npos);
}
