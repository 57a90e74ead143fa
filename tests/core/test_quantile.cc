// The one median and quantile (core/quantile.h): the two medians differ exactly where they should.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "bacsim/core/quantile.h"

namespace bacsim::core {
namespace {

TEST(Quantile, InterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4, 5}, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2}, 1.0), 3.0);
  EXPECT_THROW(Quantile({}, 0.5), std::invalid_argument);
  EXPECT_THROW(Quantile({1.0}, 1.5), std::invalid_argument);
}

TEST(Median, IsTheMeanOfTheTwoMiddleValuesOfAnEvenCount) {
  EXPECT_DOUBLE_EQ(Median({7}), 7.0);
  EXPECT_DOUBLE_EQ(Median({5, 1, 3}), 3.0);
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);
}

TEST(UpperMedian, IsTheUpperOfTheTwoMiddleValuesAndAlwaysASampleValue) {
  EXPECT_DOUBLE_EQ(UpperMedian({7}), 7.0);
  EXPECT_DOUBLE_EQ(UpperMedian({5, 1, 3}), 3.0);     // odd count: both medians agree
  EXPECT_DOUBLE_EQ(UpperMedian({4, 1, 3, 2}), 3.0);  // even count: 3, where Median gives 2.5
  EXPECT_TRUE(std::isnan(UpperMedian({})));
}

}  // namespace
}  // namespace bacsim::core
