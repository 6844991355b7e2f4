// Tests of the medium stack both renderers keep (render/medium_stack.h).
#include <gtest/gtest.h>

#include "render/medium_stack.h"

namespace lensmap::render {
namespace {

TEST(MediumStack, NestedGlassEntersAndLeavesInnermostLast) {
  // Water (1) in a glass (0): into the glass, into the water, out of the water, out of the
  // glass.
  MediumStack<8> m;
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(m.Top(), -1);
  m.Cross(0, false);
  m.Cross(1, false);
  EXPECT_EQ(m.size(), 2);
  EXPECT_EQ(m.Top(), 1);
  m.Cross(1, true);
  EXPECT_EQ(m.Top(), 0);
  m.Cross(0, true);
  EXPECT_TRUE(m.empty());
}

TEST(MediumStack, OverlappingGlassLeftOutOfOrderKeepsTheOthersInOrder) {
  // Entered 0, 1, 2; 0 left first (overlapping objects): 1 then 2 remain, 2 innermost.
  MediumStack<8> m;
  for (int o : {0, 1, 2}) m.Push(o);
  m.Remove(0);
  EXPECT_EQ(m.size(), 2);
  EXPECT_EQ(m.Top(), 2);
  EXPECT_FALSE(m.Contains(0));
  m.Remove(2);
  EXPECT_EQ(m.Top(), 1);
}

TEST(MediumStack, AnObjectIsOnItOnce) {
  // A front face of an object already entered (a crease met twice, a mesh with inner faces)
  // does not enter it again, so one back face leaves it; a back face of an object never
  // entered changes nothing.
  MediumStack<8> m;
  m.Cross(3, false);
  m.Cross(3, false);
  EXPECT_EQ(m.size(), 1);
  m.Cross(5, true);
  EXPECT_EQ(m.size(), 1);
  m.Cross(3, true);
  EXPECT_TRUE(m.empty());
}

TEST(MediumStack, AFullStackIgnoresMoreEntries) {
  MediumStack<2> m;
  m.Push(0);
  m.Push(1);
  m.Push(2);
  EXPECT_EQ(m.size(), 2);
  EXPECT_EQ(m.Top(), 1);
  EXPECT_FALSE(m.Contains(2));
}

}  // namespace
}  // namespace lensmap::render
