// The paired comparison behind interrap tune's verdict (cli/paired_comparison.h).
#include "cli/paired_comparison.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace interrap::cli {
namespace {

TEST(PairedComparison, IntervalIsStudentsTOfThePerSeedDifferences) {
  // Differences 1, 2, 3, 4: mean 2.5, sample sd 1.291, standard error 0.6455, t(3) = 3.182.
  const std::vector<double> a{11, 12, 13, 14}, b{10, 10, 10, 10};
  const PairedDifference d = paired_difference(a, b);
  EXPECT_EQ(d.seeds, 4u);
  EXPECT_DOUBLE_EQ(d.mean, 2.5);
  EXPECT_NEAR(d.low, 2.5 - 3.182 * 0.645497, 1e-5);
  EXPECT_NEAR(d.high, 2.5 + 3.182 * 0.645497, 1e-5);
  EXPECT_TRUE(d.above_zero());
}

TEST(PairedComparison, TheSameDifferenceOnEverySeedIsThatValue) {
  const std::vector<double> a{5, 7, 9}, b{4, 6, 8};
  const PairedDifference d = paired_difference(a, b);
  EXPECT_DOUBLE_EQ(d.low, 1.0);
  EXPECT_DOUBLE_EQ(d.high, 1.0);
  const std::vector<double> same{3, 3};
  const PairedDifference zero = paired_difference(same, same);
  EXPECT_DOUBLE_EQ(zero.low, 0.0);
  EXPECT_DOUBLE_EQ(zero.high, 0.0);
  EXPECT_FALSE(zero.above_zero());
  EXPECT_FALSE(zero.below_zero());
}

TEST(PairedComparison, OneSeedThatDiffersSaysNothing) {
  const std::vector<double> a{28}, b{27};
  const PairedDifference d = paired_difference(a, b);
  EXPECT_DOUBLE_EQ(d.mean, 1.0);
  EXPECT_TRUE(std::isinf(d.low) && d.low < 0);
  EXPECT_TRUE(std::isinf(d.high) && d.high > 0);
}

TEST(PairedComparison, ScatterLargerThanTheMeanIsNoDifference) {
  // The held-out seeds 101..120 of a real tuning run (KHEPERA, crowded.yaml): the same orders done
  // and about one collision fewer on average, but one seed alone differs by 41.
  const std::vector<double> tuned{9, 13, 12, 9, 9, 4, 7, 15, 10, 8, 14, 13, 9, 6, 9, 5, 13, 6, 5, 3};
  const std::vector<double> fixed{8, 8, 6, 17, 5, 45, 9, 8, 7, 7, 9, 13, 10, 5, 7, 3, 6, 8, 10, 7};
  const PairedDifference collisions = paired_difference(tuned, fixed);
  EXPECT_DOUBLE_EQ(collisions.mean, -0.95);
  EXPECT_LT(collisions.low, 0.0);
  EXPECT_GT(collisions.high, 0.0);
  const std::vector<double> tuned_done{27, 27, 28, 28, 28, 28, 28, 28, 28, 28,
                                       28, 28, 28, 27, 28, 28, 28, 28, 28, 27};
  const std::vector<double> fixed_done{28, 28, 28, 27, 28, 28, 27, 28, 28, 28,
                                       28, 28, 28, 27, 28, 28, 28, 28, 27, 28};
  const PairedDifference orders = paired_difference(tuned_done, fixed_done);
  EXPECT_DOUBLE_EQ(orders.mean, 0.0);
  EXPECT_EQ(paired_verdict(orders, collisions), PairedVerdict::no_difference);
  EXPECT_EQ(to_string(paired_verdict(orders, collisions)), "does not differ significantly from");
}

TEST(PairedComparison, OrdersDecideBeforeCollisions) {
  PairedDifference more_done{1.0, 0.5, 1.5, 10}, fewer_collisions{-3.0, -5.0, -1.0, 10},
      more_collisions{3.0, 1.0, 5.0, 10}, unclear_done{-0.2, -0.6, 0.2, 10}, unclear{0.0, -1.0, 1.0, 10};
  EXPECT_EQ(paired_verdict(more_done, more_collisions), PairedVerdict::better);
  EXPECT_EQ(paired_verdict(PairedDifference{-1.0, -1.5, -0.5, 10}, fewer_collisions), PairedVerdict::worse);
  EXPECT_EQ(paired_verdict(unclear, fewer_collisions), PairedVerdict::better);
  EXPECT_EQ(paired_verdict(unclear, more_collisions), PairedVerdict::worse);
  // Fewer collisions do not make up for a mean of fewer orders, even one within the scatter.
  EXPECT_EQ(paired_verdict(unclear_done, fewer_collisions), PairedVerdict::no_difference);
  EXPECT_EQ(paired_verdict(unclear, unclear), PairedVerdict::no_difference);
  const PairedDifference none{0.0, 0.0, 0.0, 10};
  EXPECT_EQ(paired_verdict(none, none), PairedVerdict::tie);
  EXPECT_EQ(to_string(PairedVerdict::tie), "ties with");
}

}  // namespace
}  // namespace interrap::cli
