// kb::collect_compounds (kb/term.h): compound terms nothing refers to are freed and their ids reused;
// terms held anywhere (heap, stack, static data, inside other terms) keep their contents.
#include <gtest/gtest.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "kb/printer.h"
#include "kb/term.h"

namespace interrap::kb {
namespace {

Term garbage(int i, int salt = 0) {
  return Term::compound("collect_test_garbage", {Term::integer(i), Term::integer(i * 7 + salt)});
}

// Makes n new compound terms (a salt of its own per call) and keeps none of them.
__attribute__((noinline)) void make_garbage(int n) {
  static int salt = 0;
  salt += 1000000;
  for (int i = 0; i < n; ++i) {
    const Term t = garbage(i, salt);
    asm volatile("" : : "r"(&t) : "memory");  // made, not optimised away
  }
}

Term held(int i) {
  return Term::compound("collect_test_held",
                        {Term::integer(i), Term::compound("collect_test_inner", {Term::integer(i)})});
}

Term static_term;  // in the program's data

#define SKIP_WHEN_NOT_RUN(stats) \
  if (!(stats).ran) GTEST_SKIP() << "the collector did not run: " << (stats).skipped

TEST(CollectTest, FreesWhatNothingHoldsAndKeepsWhatIsHeld) {
  std::vector<Term> on_heap;
  for (int i = 0; i < 10; ++i)
    on_heap.push_back(held(i));
  std::map<std::string, Term> in_a_map{{"a", held(20)}};
  static_term = held(30);
  const Term on_stack = held(40);
  make_garbage(2000);
  const std::vector<Term> middle{Term::integer(1000), Term::integer(7000 + 1000000)};
  ASSERT_FALSE(Term::find_compound(Symbol::intern("collect_test_garbage"), middle).is_none());

  const CollectionStats stats = collect_compounds();
  SKIP_WHEN_NOT_RUN(stats);
  // A few may be kept by stale copies (the collector is conservative), never most of them.
  EXPECT_GE(stats.freed, 1900u);
  EXPECT_GT(stats.scanned_bytes, 0u);
  EXPECT_TRUE(Term::find_compound(Symbol::intern("collect_test_garbage"), middle).is_none());

  // Everything held reads as before, the terms inside them too, and interning them again finds them.
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(to_string(on_heap[static_cast<std::size_t>(i)]),
              "collect_test_held(" + std::to_string(i) + ", collect_test_inner(" + std::to_string(i) + "))");
    EXPECT_EQ(held(i), on_heap[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(to_string(in_a_map.at("a")), "collect_test_held(20, collect_test_inner(20))");
  EXPECT_EQ(to_string(static_term), "collect_test_held(30, collect_test_inner(30))");
  EXPECT_EQ(to_string(on_stack), "collect_test_held(40, collect_test_inner(40))");
  EXPECT_EQ(held(40), on_stack);
  EXPECT_TRUE(on_stack.arguments()[1].is_ground());
}

TEST(CollectTest, FreedIdsAreReusedSoTheTableStaysTheSameSize) {
  make_garbage(3000);
  SKIP_WHEN_NOT_RUN(collect_compounds());
  const InternedCounts before = interned_counts();
  make_garbage(3000);
  const InternedCounts made = interned_counts();
  EXPECT_EQ(made.made, before.made + 3000);
  const CollectionStats stats = collect_compounds();
  EXPECT_GE(stats.freed, 2900u);
  make_garbage(3000);
  const InternedCounts again = interned_counts();
  // The same number of terms made again fits in the slots and storage freed: nothing new is taken
  // but for the few (here at most 100 of 3,000) that stale copies kept alive.
  EXPECT_LE(again.bytes, made.bytes + 100 * (2 * sizeof(Term) + 32));
  EXPECT_LE(made.bytes, before.bytes + 100 * (2 * sizeof(Term) + 32));  // the first 3,000's room
  const Term t = garbage(5, 123);
  EXPECT_EQ(t.functor().name(), "collect_test_garbage");
  EXPECT_EQ(t.arguments()[1].as_integer(), 35 + 123);
}

TEST(CollectTest, ItDoesNotRunWhileAnotherThreadRuns) {
  SKIP_WHEN_NOT_RUN(collect_compounds());
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::thread other([&] {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return done; });
  });
  const CollectionStats stats = collect_compounds();
  {
    std::lock_guard lock(m);
    done = true;
  }
  cv.notify_one();
  other.join();
  EXPECT_FALSE(stats.ran);
  EXPECT_NE(stats.skipped.find("more than one thread"), std::string::npos) << stats.skipped;
}

TEST(CollectTest, CollectsOnlyOnceEnoughWasMade) {
  SKIP_WHEN_NOT_RUN(collect_compounds());
  // Due when max(1000, half of those alive now) were made since.
  const int due = std::max(1000, static_cast<int>(interned_counts().compounds / 2));
  make_garbage(due - 10);
  EXPECT_FALSE(collect_compounds_if_grown(1000).ran);
  make_garbage(10);
  EXPECT_TRUE(collect_compounds_if_grown(1000).ran);
}

}  // namespace
}  // namespace interrap::kb
