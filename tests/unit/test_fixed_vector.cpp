// FixedVector: the size never leaves 0..N, whatever is asked of it; what does not fit is refused
// and leaves the list as it was.
#include <gtest/gtest.h>

#include "fixed_vector.hpp"

namespace cfk {
namespace {

TEST(FixedVector, PushBackRefusesBeyondCapacityAndKeepsTheList) {
  FixedVector<int, 3> v;
  EXPECT_TRUE(v.empty());
  EXPECT_TRUE(v.push_back(1));
  EXPECT_TRUE(v.push_back(2));
  EXPECT_TRUE(v.push_back(3));
  EXPECT_TRUE(v.full());
  EXPECT_FALSE(v.push_back(4));
  EXPECT_EQ(v.append(), nullptr);
  ASSERT_EQ(v.size(), 3);
  EXPECT_EQ(v[0], 1);
  EXPECT_EQ(v[2], 3);
  EXPECT_EQ(v.back(), 3);
}

TEST(FixedVector, ResizeRefusesACountOutsideTheCapacity) {
  FixedVector<double, 4> v;
  ASSERT_TRUE(v.resize(2));
  EXPECT_FALSE(v.resize(-1));
  EXPECT_FALSE(v.resize(5));
  EXPECT_EQ(v.size(), 2);
  EXPECT_TRUE(v.resize(4));
  EXPECT_TRUE(v.full());
  v.clear();
  EXPECT_EQ(v.size(), 0);
}

TEST(FixedVector, AppendValueInitialisesAndRangeForSeesOnlyTheSize) {
  FixedVector<int, 4> v;
  ASSERT_TRUE(v.resize(4));
  for (int& x : v) x = 7;
  v.clear();
  int* a = v.append();
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(*a, 0);  // not the 7 left in the slot
  ASSERT_TRUE(v.push_back(5));
  int sum = 0, count = 0;
  for (const int x : v) {
    sum += x;
    ++count;
  }
  EXPECT_EQ(count, 2);
  EXPECT_EQ(sum, 5);
}

}  // namespace
}  // namespace cfk
