#include "geometry/inline_vector.h"

#include <gtest/gtest.h>

namespace quadsun {
namespace {

struct Item {
  double x;
  int k;
};

TEST(InlineVector, KeepsOrderAcrossTheSpillToTheHeapAndCopiesWhatIsUsed) {
  InlineVector<Item, 3> v;
  EXPECT_TRUE(v.empty());
  for (int k = 0; k < 7; ++k) {
    v.push_back({0.5 * k, k});
    ASSERT_EQ(v.size(), size_t(k + 1));
    for (int j = 0; j <= k; ++j) EXPECT_EQ(v[j].k, j);  // inline, then on the heap
  }
  InlineVector<Item, 3> w = v, u;
  u.push_back({9, 9});
  u = w;
  ASSERT_EQ(u.size(), 7u);
  int sum = 0;
  for (const Item& i : u) sum += i.k;
  EXPECT_EQ(sum, 21);
  InlineVector<Item, 3> small;
  small.push_back({1, 1});
  u = small;  // back to inline storage
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0].k, 1);
  u.clear();
  EXPECT_TRUE(u.empty());
}

}  // namespace
}  // namespace quadsun
