// Recipe files with boxes: `holefill ops --recipe FILE` and the viewer's log.
#include <gtest/gtest.h>

#include "ops/ops.h"

namespace holefill::ops {
namespace {

TEST(RecipeFile, ParsesStepsBoxesAndComments) {
  const auto steps =
      parse_recipe_file("# a comment\r\n\nerode:2 box=1:5,0:3,-2:7\n  dilate\t\ndiffuse:4 box=0:0,0:0,0:0", "r.txt");
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0], (BoxedStep{{Operator::kErode, 2}, Box{1, 5, 0, 3, -2, 7}}));
  EXPECT_EQ(steps[1], (BoxedStep{{Operator::kDilate, 1}, std::nullopt}));
  EXPECT_EQ(steps[2], (BoxedStep{{Operator::kDiffuse, 4}, Box{0, 0, 0, 0, 0, 0}}));
}

TEST(RecipeFile, FormatThenParseIsTheIdentity) {
  const std::vector<BoxedStep> steps = {{{Operator::kExpand, 1}, Box{0, 9, 2, 3, 4, 5}},
                                        {{Operator::kErodeAll, 3}, std::nullopt},
                                        {{Operator::kDilateAll, 1}, Box{-1, 1, -1, 1, -1, 1}}};
  EXPECT_EQ(parse_recipe_file(format_recipe_file(steps), "x"), steps);
  EXPECT_TRUE(parse_recipe_file(format_recipe_file({}), "x").empty());
}

TEST(RecipeFile, ErrorsNameTheFileAndLine) {
  auto message = [](std::string_view text) {
    try {
      parse_recipe_file(text, "r.txt");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("erode\nfrobnicate:1\n").find("r.txt:2:"), std::string::npos);
  EXPECT_NE(message("erode\nfrobnicate:1\n").find("unknown operator"), std::string::npos);
  EXPECT_NE(message("erode:0").find("r.txt:1:"), std::string::npos);
  EXPECT_NE(message("erode box=5:1,0:1,0:1").find("box"), std::string::npos);
  EXPECT_NE(message("erode box=1:2,0:1").find("box"), std::string::npos);
  EXPECT_NE(message("erode box=a:2,0:1,0:1").find("box"), std::string::npos);
  EXPECT_NE(message("erode size=3").find("box="), std::string::npos);
  EXPECT_NE(message("erode,dilate").find("one step"), std::string::npos);
}

TEST(RecipeFile, ApplyUsesEachStepsBox) {
  volume::Volume a({12, 12, 12}, 0.001, {0, 0, 0}, volume::Element::unseen());
  std::vector<volume::Element> line(12, volume::Element::empty());
  for (int z = 0; z < 12; ++z) a.write_line(0, z, line);  // an EMPTY wall at y = 0
  volume::Volume b = a;
  const Box box{1, 5, 1, 10, 1, 10};
  const std::int64_t changed = apply_recipe(a, std::vector<BoxedStep>{{{Operator::kErode, 2}, box}});
  const std::int64_t expected =
      sweep(b, Operator::kErode, {.box = box}).voxels_changed + sweep(b, Operator::kErode, {.box = box}).voxels_changed;
  EXPECT_EQ(changed, expected);
  EXPECT_GT(changed, 0);
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 12; ++y) EXPECT_EQ(a.encoded_line(y, z), b.encoded_line(y, z));
}

}  // namespace
}  // namespace holefill::ops
