// Who owns a compound term (kb/term.h, docs/knowledge-base.md): a Term holding one is a counted
// reference; kb::collect_compounds frees exactly the terms no Term holds, reuses their ids with a new
// generation, and a reference kept around the count is detected instead of reading another term.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "kb/fact_base.h"
#include "kb/printer.h"
#include "kb/term.h"

namespace interrap::kb {
namespace {

Term garbage(int i, int salt) {
  return Term::compound("ownership_garbage",
                        {Term::integer(i), Term::compound("ownership_inner", {Term::integer(i + salt)})});
}

// Makes n new compound terms with inner ones (2n terms in all, a salt of its own per call) and keeps
// none of them.
void make_garbage(int n) {
  static int salt = 0;
  salt += 1000000;
  for (int i = 0; i < n; ++i)
    EXPECT_EQ(garbage(i, salt).arity(), 2u);
}

Term held(int i) {
  return Term::compound("ownership_held",
                        {Term::integer(i), Term::compound("ownership_held_inner", {Term::integer(i)})});
}

std::string held_text(int i) {
  return "ownership_held(" + std::to_string(i) + ", ownership_held_inner(" + std::to_string(i) + "))";
}

Term static_term;  // in the program's data

TEST(TermOwnershipTest, HeldTermsSurviveACollectionWhereverTheyAre) {
  std::vector<Term> on_heap;
  for (int i = 0; i < 10; ++i)
    on_heap.push_back(held(i));
  std::map<std::string, Term> in_a_map{{"a", held(20)}};
  static_term = held(30);
  const Term on_stack = held(40);
  const std::uint64_t on_stack_bits = on_stack.bits();
  make_garbage(100);
  collect_compounds();
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(to_string(on_heap[static_cast<std::size_t>(i)]), held_text(i));
    EXPECT_EQ(held(i), on_heap[static_cast<std::size_t>(i)]);  // interned again: the same term
  }
  EXPECT_EQ(to_string(in_a_map.at("a")), held_text(20));
  EXPECT_EQ(to_string(static_term), held_text(30));
  EXPECT_EQ(to_string(on_stack), held_text(40));
  EXPECT_EQ(held(40).bits(), on_stack_bits);
  EXPECT_TRUE(on_stack.arguments()[1].is_ground());
}

TEST(TermOwnershipTest, ATermHeldOnlyInsideAnotherSurvivesWithIt) {
  Term outer = Term::compound("ownership_outer", {held(50)});  // held(50) itself is dropped at once
  collect_compounds();
  EXPECT_EQ(to_string(outer), "ownership_outer(" + held_text(50) + ")");
  const std::vector<Term> inner{held(50)};
  EXPECT_EQ(outer.arguments()[0], inner[0]);
}

TEST(TermOwnershipTest, ExactlyTheGarbageIsFreed) {
  collect_compounds();
  const InternedCounts before = interned_counts();
  const Term kept = held(60);
  make_garbage(2000);
  EXPECT_EQ(interned_counts().compounds, before.compounds + 2 + 4000);
  const CollectionStats stats = collect_compounds();
  EXPECT_TRUE(stats.ran);
  // Precise: every garbage term, its inner one too (freed when the outer one gave it up), and nothing
  // else.
  EXPECT_EQ(stats.freed, 4000u);
  EXPECT_EQ(interned_counts().compounds, before.compounds + 2);
  EXPECT_EQ(to_string(kept), held_text(60));
}

TEST(TermOwnershipTest, AFreedTermIsNotFoundAgain) {
  const Symbol functor = Symbol::intern("ownership_once");
  const std::vector<Term> args{Term::integer(7)};
  { const Term t = Term::compound(functor, args); }
  EXPECT_FALSE(Term::find_compound(functor, args).is_none());  // not collected yet
  collect_compounds();
  EXPECT_TRUE(Term::find_compound(functor, args).is_none());
}

TEST(TermOwnershipTest, FreedIdsAndStorageAreReusedSoTheTableStaysTheSameSize) {
  make_garbage(3000);
  collect_compounds();
  const InternedCounts before = interned_counts();
  make_garbage(3000);
  const InternedCounts made = interned_counts();
  EXPECT_EQ(made.made, before.made + 6000);
  EXPECT_EQ(collect_compounds().freed, 6000u);
  make_garbage(3000);
  // The same number made again fits in the slots and storage freed: the tables take no more room.
  EXPECT_EQ(interned_counts().bytes, made.bytes);
  EXPECT_EQ(collect_compounds().freed, 6000u);
  EXPECT_EQ(interned_counts().compounds, before.compounds);
}

TEST(TermOwnershipTest, CopiesAndMovesKeepTheCount) {
  const Symbol functor = Symbol::intern("ownership_copied");
  const std::vector<Term> args{Term::integer(1)};
  Term a = Term::compound(functor, args);
  Term b = a;                // two references
  Term c = std::move(a);     // still two: a is none now
  EXPECT_TRUE(a.is_none());  // NOLINT(bugprone-use-after-move): the moved-from state is specified
  b = Term::integer(3);      // one
  collect_compounds();
  EXPECT_FALSE(Term::find_compound(functor, args).is_none());
  EXPECT_EQ(to_string(c), "ownership_copied(1)");
  const Term& same = c;
  c = same;  // self-assignment keeps it
  collect_compounds();
  EXPECT_EQ(to_string(c), "ownership_copied(1)");
  c = Term();
  collect_compounds();
  EXPECT_TRUE(Term::find_compound(functor, args).is_none());
}

// A Term copied with memcpy is not counted: once its term is freed and the id reused, it must not read
// the new term, and it does not compare equal to it.
struct Smuggled {
  alignas(Term) unsigned char bytes[sizeof(Term)];
  const Term& term() const { return *reinterpret_cast<const Term*>(bytes); }
};

Smuggled smuggle_freed_term() {
  collect_compounds();
  Smuggled s;
  {
    const Term t = Term::compound("ownership_smuggled", {Term::integer(1)});
    std::memcpy(s.bytes, static_cast<const void*>(&t), sizeof(Term));
  }
  collect_compounds();
  return s;
}

TEST(TermOwnershipTest, AReferenceKeptAroundTheCountNeverAliasesANewTerm) {
  const Smuggled s = smuggle_freed_term();
  // The lowest free id is reused first: the next term made takes the smuggled one's slot.
  const Term fresh = Term::compound("ownership_fresh", {Term::integer(2)});
  EXPECT_EQ(fresh.bits() & 0xffffffffU, s.term().bits() & 0xffffffffU);
  EXPECT_NE(fresh.bits(), s.term().bits());
  EXPECT_NE(fresh, s.term());
}

TEST(TermOwnershipDeathTest, UsingAReferenceKeptAroundTheCountAborts) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        const Smuggled s = smuggle_freed_term();
        const Term fresh = Term::compound("ownership_fresh", {Term::integer(3)});
        EXPECT_EQ(s.term().arity(), 1u);
      },
      "a compound term was used after kb::collect_compounds freed it");
}

TEST(TermOwnershipTest, FactsHoldTheirTermsAndARetractedFactHoldsNone) {
  collect_compounds();
  const InternedCounts before = interned_counts();
  FactBase facts;
  const Symbol carries = Symbol::intern("carries");
  for (int i = 0; i < 100; ++i)
    facts.assert_fact(carries, std::vector<Term>{Term::integer(i), held(1000 + i)});
  EXPECT_EQ(interned_counts().compounds, before.compounds + 200);
  collect_compounds();
  EXPECT_EQ(interned_counts().compounds, before.compounds + 200);
  std::vector<Term> listed = facts.facts();  // interns the 100 atoms as well
  ASSERT_EQ(listed.size(), 100u);
  EXPECT_EQ(to_string(listed[5]), "carries(5, " + held_text(1005) + ")");
  listed.clear();
  // Retracted, then the journal's cycle ends: nothing holds them.
  for (int i = 0; i < 50; ++i)
    EXPECT_TRUE(facts.retract_fact(carries, std::vector<Term>{Term::integer(i), held(1000 + i)}));
  EXPECT_EQ(collect_compounds().freed, 100u);  // the atoms listed; the journal still has the facts'
  EXPECT_EQ(interned_counts().compounds, before.compounds + 200);
  facts.begin_cycle();
  EXPECT_EQ(collect_compounds().freed, 100u);  // the 50 retracted facts' terms
  EXPECT_EQ(interned_counts().compounds, before.compounds + 100);
  EXPECT_TRUE(facts.contains(carries, std::vector<Term>{Term::integer(70), held(1070)}));
  // A replaced value gives up its term as well.
  EXPECT_TRUE(facts.replace_fact(carries, std::vector<Term>{Term::integer(70), held(1070)},
                                 std::vector<Term>{Term::integer(70), Term::integer(0)}));
  facts.begin_cycle();
  EXPECT_EQ(collect_compounds().freed, 2u);
}

TEST(TermOwnershipTest, CollectsOnlyOnceEnoughWasMade) {
  collect_compounds();
  // Due when max(1000, half of those alive now) were made since.
  const int due = std::max(1000, static_cast<int>(interned_counts().compounds / 2));
  make_garbage((due - 10) / 2);
  EXPECT_FALSE(collect_compounds_if_grown(1000).ran);
  make_garbage(10);
  EXPECT_TRUE(collect_compounds_if_grown(1000).ran);
}

// The thread contract (docs/knowledge-base.md): interning, copying and dropping terms from several
// threads at once, with collections in between, frees only what no thread holds. Run under
// ThreadSanitizer by the `tsan` stage.
TEST(TermOwnershipTest, CollectingWhileOtherThreadsMakeAndHoldTerms) {
  constexpr int kThreads = 3;
  constexpr int kRounds = 200;
  // The threads go on past kRounds until this many collections ran while they worked: a thread that
  // ended before the first collection (a quiet machine, the collector descheduled) tested nothing.
  constexpr int kCollectionsDuring = 20;
  collect_compounds();
  const std::size_t alive_before = interned_counts().compounds;
  std::atomic<bool> stop{false};
  std::atomic<int> wrong{0};
  std::atomic<int> collections{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([t, &stop, &wrong, &collections] {
      std::vector<Term> mine;
      for (int round = 0; round < kRounds || collections.load() < kCollectionsDuring; ++round) {
        mine.clear();
        for (int i = 0; i < 50; ++i) {
          mine.push_back(
              Term::compound("ownership_thread", {Term::integer(t), held(i), Term::integer(round)}));
          const Term dropped = Term::compound("ownership_thread_garbage", {Term::integer(t), mine.back()});
          if (dropped.arguments()[1] != mine.back()) ++wrong;
        }
        for (int i = 0; i < 50; ++i) {
          const Term& m = mine[static_cast<std::size_t>(i)];
          if (m.arguments()[1].arguments()[1].arguments()[0].as_integer() != i ||
              m.arguments()[2].as_integer() != round)
            ++wrong;
        }
      }
      stop = stop || t == 0;
    });
  }
  while (!stop) {
    collect_compounds();
    ++collections;
    std::this_thread::yield();
  }
  for (auto& th : threads)
    th.join();
  EXPECT_EQ(wrong.load(), 0);
  EXPECT_GE(collections.load(), kCollectionsDuring);
  collect_compounds();
  EXPECT_EQ(interned_counts().compounds, alive_before);  // nothing of the threads' is left
}

TEST(TermOwnershipTest, APinnedTermAndTheTermsInItOutliveEveryHolder) {
  collect_compounds();
  const InternedCounts before = interned_counts();
  const Symbol functor = Symbol::intern("ownership_pinned");
  const std::vector<Term> args{Term::compound("ownership_pinned_inner", {Term::integer(3)})};
  {
    const Term t = Term::compound(functor, args);
    EXPECT_FALSE(is_pinned(t));
    pin(t);
    EXPECT_TRUE(is_pinned(t));
    EXPECT_TRUE(is_pinned(t.arguments()[0]));  // pinned through it
  }
  EXPECT_FALSE(is_pinned(Term::integer(3)));  // other kinds are not counted, so never pinned
  EXPECT_EQ(collect_compounds().freed, 0u);
  EXPECT_EQ(interned_counts().compounds, before.compounds + 2);
  // Made again, it is the same term, and it still prints as it did.
  const Term again = Term::compound(functor, args);
  EXPECT_EQ(again, Term::find_compound(functor, args));
  EXPECT_EQ(to_string(again), "ownership_pinned(ownership_pinned_inner(3))");
  // A term that contains a pinned one is not pinned, and goes with its last holder.
  { const Term outer = Term::compound("ownership_pinned_outer", {again}); }
  EXPECT_EQ(collect_compounds().freed, 1u);
  EXPECT_EQ(to_string(again.arguments()[0]), "ownership_pinned_inner(3)");
}

TEST(TermOwnershipTest, ThreadsMakingAndCopyingAPinnedTermAllGetIt) {
  const Term shared = Term::compound("ownership_pinned_shared", {Term::symbol("north")});
  pin(shared);
  constexpr int kThreads = 3;
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&wrong] {
      std::vector<Term> copies;
      for (int i = 0; i < 20000; ++i) {
        // Made again (found in the thread's cache of pinned terms after the first time), copied, dropped.
        const Term made = Term::compound("ownership_pinned_shared", {Term::symbol("north")});
        copies.push_back(made);
        if (copies.size() > 8) copies.erase(copies.begin());
        if (made.arguments()[0] != Term::symbol("north") || !is_pinned(made)) ++wrong;
        // Other terms with the same functor are made and counted as ever.
        const Term other = Term::compound("ownership_pinned_shared", {Term::integer(i)});
        if (is_pinned(other) || other.arguments()[0].as_integer() != i) ++wrong;
      }
    });
  }
  for (int c = 0; c < 20; ++c)
    collect_compounds();
  for (auto& th : threads)
    th.join();
  EXPECT_EQ(wrong.load(), 0);
  collect_compounds();
  EXPECT_EQ(Term::compound("ownership_pinned_shared", {Term::symbol("north")}), shared);
}

}  // namespace
}  // namespace interrap::kb
