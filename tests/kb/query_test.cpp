#include "kb/query.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "kb/parser.h"
#include "kb/printer.h"

namespace interrap::kb {
namespace {

Term sym(std::string_view name) {
  return Term::symbol(name);
}
Term num(std::int64_t value) {
  return Term::integer(value);
}

void load(FactBase& base, std::string_view text) {
  Diagnostics d;
  for (const Term& t : parse_facts(text, d))
    base.assert_fact(t);
  ASSERT_FALSE(d.has_errors()) << d.format();
}

// A parsed query with its own variable scope.
struct Query {
  VariableTable variables;
  Formula formula;

  explicit Query(std::string_view text) {
    Diagnostics d;
    auto f = parse_formula(text, variables, d);
    EXPECT_TRUE(f.has_value()) << text << "\n" << d.format();
    formula = f ? std::move(*f) : Formula::falsity();
  }
  std::uint32_t slot(std::string_view name) const {
    auto s = variables.find(name);
    EXPECT_TRUE(s.has_value()) << name;
    return s.value_or(0);
  }
};

// One solution as text, "A=r1 X=3", every variable of the scope in slot order ("_" when unbound).
std::string show(const VariableTable& variables, std::span<const Term> values) {
  std::string out;
  for (std::uint32_t i = 0; i < variables.size(); ++i) {
    if (i) out += ' ';
    out += std::string(variables.name(i)) + "=" + to_string(values[i]);
  }
  return out;
}

// Every solution of `text`, in search order.
std::vector<std::string> solutions_in_order(std::string_view text, const FactSource& source) {
  Query q(text);
  std::vector<std::string> out;
  for (const auto& s : all_solutions(q.formula, source, q.variables.size()))
    out.push_back(show(q.variables, s));
  return out;
}

// Every solution of `text`, sorted: for queries whose search order the fact base leaves open.
std::vector<std::string> solutions(std::string_view text, const FactSource& source) {
  auto out = solutions_in_order(text, source);
  std::sort(out.begin(), out.end());
  return out;
}

bool holds(std::string_view text, const FactSource& source) {
  Query q(text);
  Bindings b(q.variables.size());
  return holds(q.formula, source, b);
}

using Solutions = std::vector<std::string>;

// Atoms and unification ------------------------------------------------------------------------

class QueryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    load(world_,
         "at(r1, 1, 2). at(r2, 3, 4). at(r3, 1, 2). at(r4, 7, 7). at(r5, 3, 3).\n"
         "shelf(s1, 1, 2). shelf(s2, 3, 4). shelf(s3, 5, 6). shelf(s4, 1, 2).\n"
         "ready.\n");
  }
  FactBase world_;
};

TEST_F(QueryTest, GroundAtoms) {
  EXPECT_TRUE(holds("at(r1, 1, 2)", world_));
  EXPECT_FALSE(holds("at(r1, 2, 1)", world_));
  EXPECT_FALSE(holds("at(r1, 1)", world_));  // another arity
  EXPECT_TRUE(holds("ready", world_));
  EXPECT_FALSE(holds("idle", world_));
  EXPECT_EQ(solutions("ready", world_), Solutions{""});
  EXPECT_EQ(solutions("at(r1, 1, 2)", world_), Solutions{""});
}

TEST_F(QueryTest, VariablesBindToEveryMatchingFact) {
  EXPECT_EQ(solutions("at(A, 1, 2)", world_), (Solutions{"A=r1", "A=r3"}));
  EXPECT_EQ(solutions("at(r2, X, Y)", world_), (Solutions{"X=3 Y=4"}));
  EXPECT_EQ(solutions("shelf(S, X, 2)", world_), (Solutions{"S=s1 X=1", "S=s4 X=1"}));
  EXPECT_EQ(solutions("at(A, 9, Y)", world_), Solutions{});
}

TEST_F(QueryTest, RepeatedVariablesMustAgree) {
  EXPECT_EQ(solutions("at(A, X, X)", world_), (Solutions{"A=r4 X=7", "A=r5 X=3"}));
  EXPECT_EQ(solutions("at(r5, X, X)", world_), (Solutions{"X=3"}));
  EXPECT_EQ(solutions("at(r2, X, X)", world_), Solutions{});
  // '_' is an ordinary variable, not an anonymous one: both places must agree.
  EXPECT_EQ(solutions("at(A, _, _)", world_), (Solutions{"A=r4 _=7", "A=r5 _=3"}));
}

// Matching a compound argument whose variables are bound, wholly or in part, makes no new term: a long
// run meets ever new combinations (issue 8's soak run), and a ground term never made is in no fact.
TEST(QueryNestedTest, MatchingCompoundArgumentsInternsNoTerm) {
  FactBase facts;
  load(facts,
       "want(l1). want(l3). want(l9).\n"
       "msg(activate(goto_landmark(l1, l2))).\n"
       "msg(activate(goto_landmark(l3, l3))).\n");
  Query partial("want(X) and msg(activate(goto_landmark(X, Y)))");
  Query ground("want(X) and want(Y) and msg(activate(goto_landmark(X, Y)))");
  Query negated("want(X) and want(Y) and not msg(activate(goto_landmark(X, Y)))");
  const InternedCounts before = interned_counts();
  std::vector<std::string> got;
  for (const auto& v : all_solutions(partial.formula, facts, partial.variables.size()))
    got.push_back(show(partial.variables, v));
  EXPECT_EQ(got, (Solutions{"X=l1 Y=l2", "X=l3 Y=l3"}));
  got.clear();
  for (const auto& v : all_solutions(ground.formula, facts, ground.variables.size()))
    got.push_back(show(ground.variables, v));
  EXPECT_EQ(got, (Solutions{"X=l3 Y=l3"}));
  EXPECT_EQ(all_solutions(negated.formula, facts, negated.variables.size()).size(), 8u);
  const InternedCounts after = interned_counts();
  EXPECT_EQ(after.compounds, before.compounds);
  EXPECT_EQ(after.texts, before.texts);
}

TEST(QueryNestedTest, CompoundArgumentsWithNestedVariables) {
  FactBase facts;
  load(facts,
       "msg(activate(goto_landmark(l1, l2))).\n"
       "msg(activate(goto_landmark(l3, l3))).\n"
       "msg(activate(stop)).\n"
       "msg(deactivate(goto_landmark(l1, l2))).\n"
       "msg(activate(goto_landmark(l4))).\n"
       "msg(activate(goto_landmark(l5, l6), now)).\n");
  EXPECT_EQ(solutions("msg(activate(goto_landmark(X, Y)))", facts), (Solutions{"X=l1 Y=l2", "X=l3 Y=l3"}));
  EXPECT_EQ(solutions("msg(activate(goto_landmark(X, X)))", facts), (Solutions{"X=l3"}));
  EXPECT_EQ(solutions("msg(activate(goto_landmark(l1, Y)))", facts), (Solutions{"Y=l2"}));
  EXPECT_EQ(
      solutions("msg(activate(G))", facts),
      (Solutions{"G=goto_landmark(l1, l2)", "G=goto_landmark(l3, l3)", "G=goto_landmark(l4)", "G=stop"}));
  EXPECT_EQ(solutions("msg(Any)", facts).size(), 6u);
  EXPECT_EQ(solutions("X = l1 and msg(activate(goto_landmark(X, Y)))", facts), (Solutions{"X=l1 Y=l2"}));
  EXPECT_EQ(solutions("msg(activate(goto_landmark(X, Y), T))", facts), (Solutions{"X=l5 Y=l6 T=now"}));
  EXPECT_TRUE(holds("msg(activate(goto_landmark(l1, l2)))", facts));
  EXPECT_FALSE(holds("msg(activate(goto_landmark(l2, l1)))", facts));
}

TEST_F(QueryTest, ConjunctionJoinsOnSharedVariables) {
  EXPECT_EQ(solutions("at(A, X, Y) and shelf(S, X, Y)", world_),
            (Solutions{"A=r1 X=1 Y=2 S=s1", "A=r1 X=1 Y=2 S=s4", "A=r2 X=3 Y=4 S=s2", "A=r3 X=1 Y=2 S=s1",
                       "A=r3 X=1 Y=2 S=s4"}));
  // The same join the other way round has the same solution set.
  EXPECT_EQ(solutions("shelf(S, X, Y) and at(A, X, Y)", world_),
            (Solutions{"S=s1 X=1 Y=2 A=r1", "S=s1 X=1 Y=2 A=r3", "S=s2 X=3 Y=4 A=r2", "S=s4 X=1 Y=2 A=r1",
                       "S=s4 X=1 Y=2 A=r3"}));
  EXPECT_EQ(solutions("at(r2, X, Y) and shelf(S, X, Y) and ready", world_), (Solutions{"X=3 Y=4 S=s2"}));
  EXPECT_EQ(solutions("at(r4, X, Y) and shelf(S, X, Y)", world_), Solutions{});
}

TEST_F(QueryTest, Disjunction) {
  EXPECT_EQ(solutions_in_order("at(r2, X, _) or shelf(s3, X, _)", world_), (Solutions{"X=3 _=4", "X=5 _=6"}));
  EXPECT_EQ(solutions("at(A, 1, 2) or shelf(A, 5, 6)", world_), (Solutions{"A=r1", "A=r3", "A=s3"}));
  // Each branch binds its own variables; the others stay unbound in that solution.
  EXPECT_EQ(solutions_in_order("at(A, 7, 7) or shelf(S, 5, 6)", world_), (Solutions{"A=r4 S=_", "A=_ S=s3"}));
  EXPECT_EQ(solutions("idle or ready", world_), Solutions{""});
  EXPECT_EQ(solutions("ready or ready", world_), (Solutions{"", ""}));
  EXPECT_FALSE(holds("idle or at(r1, 9, 9)", world_));
}

TEST_F(QueryTest, NegationAsFailure) {
  EXPECT_EQ(solutions("at(A, X, Y) and not shelf(S, X, Y)", world_),
            (Solutions{"A=r4 X=7 Y=7 S=_", "A=r5 X=3 Y=3 S=_"}));
  EXPECT_FALSE(holds("not at(r1, 1, 2)", world_));
  EXPECT_TRUE(holds("not at(r9, 1, 2)", world_));
  EXPECT_TRUE(holds("not idle", world_));
  EXPECT_FALSE(holds("not ready", world_));
  EXPECT_TRUE(holds("not not ready", world_));
  // Variables first met inside the negation are local to it: nothing at (9, 9), whoever.
  EXPECT_EQ(solutions("not at(A, 9, 9)", world_), Solutions{"A=_"});
  EXPECT_EQ(solutions("not at(A, 1, 2)", world_), Solutions{});
  // Bound before the negation: a filter.
  EXPECT_EQ(solutions("at(A, 1, 2) and not A = r1", world_), (Solutions{"A=r3"}));
  EXPECT_EQ(solutions("shelf(S, X, Y) and not (at(A, X, Y) or X = 5)", world_), Solutions{});
  EXPECT_EQ(solutions("shelf(S, X, Y) and not (at(A, X, Y) and A = r2)", world_),
            (Solutions{"S=s1 X=1 Y=2 A=_", "S=s3 X=5 Y=6 A=_", "S=s4 X=1 Y=2 A=_"}));
}

TEST_F(QueryTest, TruthAndFalsity) {
  EXPECT_TRUE(holds("true", world_));
  EXPECT_FALSE(holds("false", world_));
  EXPECT_FALSE(holds("ready and false", world_));
  EXPECT_TRUE(holds("false or ready", world_));
  EXPECT_EQ(solutions("true", world_), Solutions{""});
}

// Comparisons ------------------------------------------------------------------------------------

TEST(ComparisonTest, EqualBindsAnUnboundVariable) {
  FactBase none;
  EXPECT_EQ(solutions("X = 3", none), Solutions{"X=3"});
  EXPECT_EQ(solutions("3 = X", none), Solutions{"X=3"});
  EXPECT_EQ(solutions("X = foo", none), Solutions{"X=foo"});
  EXPECT_EQ(solutions("X = \"text\"", none), Solutions{"X=\"text\""});
  EXPECT_EQ(solutions("X = 2.5", none), Solutions{"X=2.5"});
  EXPECT_EQ(solutions("X = 1 and Y = X", none), Solutions{"X=1 Y=1"});
  EXPECT_EQ(solutions("X = 1 and X = 1", none), Solutions{"X=1"});
  EXPECT_EQ(solutions("X = 1 and X = 2", none), Solutions{});
  EXPECT_EQ(solutions("X = 2 and X = 2.0", none), Solutions{"X=2"});  // by value
  // Two unbound sides: nothing to bind them to.
  EXPECT_EQ(solutions("X = Y", none), Solutions{});
}

TEST(ComparisonTest, NumbersByValueOtherTermsStructurally) {
  FactBase none;
  EXPECT_TRUE(holds("2 = 2.0", none));
  EXPECT_TRUE(holds("2.0 = 2", none));
  EXPECT_TRUE(holds("-0.0 = 0", none));
  EXPECT_FALSE(holds("2 = 3", none));
  EXPECT_FALSE(holds("2 != 2.0", none));
  EXPECT_TRUE(holds("2 != 3", none));
  EXPECT_TRUE(holds("a = a", none));
  EXPECT_FALSE(holds("a = b", none));
  EXPECT_TRUE(holds("a != b", none));
  EXPECT_FALSE(holds("\"a\" = a", none));  // a string is not a symbol
  EXPECT_TRUE(holds("\"a\" != a", none));
  EXPECT_FALSE(holds("1 = a", none));
  EXPECT_TRUE(holds("1 != a", none));
  EXPECT_TRUE(values_equal(num(2), Term::real(2.0)));
  EXPECT_FALSE(values_equal(Term::compound("f", {num(2)}), Term::compound("f", {Term::real(2.0)})));
  EXPECT_TRUE(values_equal(Term::compound("f", {num(2)}), Term::compound("f", {num(2)})));
}

TEST(ComparisonTest, OrderingOnNumbers) {
  FactBase none;
  EXPECT_TRUE(holds("1 < 2", none));
  EXPECT_FALSE(holds("2 < 1", none));
  EXPECT_FALSE(holds("2 < 2", none));
  EXPECT_TRUE(holds("1.5 < 2", none));
  EXPECT_TRUE(holds("-3 < -2.5", none));
  EXPECT_TRUE(holds("2 <= 2.0", none));
  EXPECT_FALSE(holds("2.5 <= 2", none));
  EXPECT_TRUE(holds("3 > 2", none));
  EXPECT_FALSE(holds("2 > 2", none));
  EXPECT_TRUE(holds("3 >= 3", none));
  EXPECT_FALSE(holds("2.99 >= 3", none));
  // Integers compare exactly, even where doubles cannot tell them apart.
  EXPECT_TRUE(holds("9223372036854775807 > 9223372036854775806", none));
  EXPECT_FALSE(holds("9223372036854775807 = 9223372036854775806", none));
}

TEST(ComparisonTest, OrderingIsFalseOnNonNumbers) {
  FactBase none;
  EXPECT_FALSE(holds("a < b", none));
  EXPECT_FALSE(holds("b > a", none));
  EXPECT_FALSE(holds("a <= a", none));
  EXPECT_FALSE(holds("\"a\" < \"b\"", none));
  EXPECT_FALSE(holds("1 < a", none));
  EXPECT_TRUE(holds("not 1 < a", none));  // the comparison is false, so its negation holds
}

TEST(ComparisonTest, UnboundVariablesHaveNoValue) {
  FactBase none;
  EXPECT_FALSE(holds("X < 3", none));
  EXPECT_FALSE(holds("3 >= X", none));
  EXPECT_FALSE(holds("X != 1", none));
  EXPECT_FALSE(holds("X + 1 = 3", none));  // = solves nothing: only a bare variable is bound
  EXPECT_EQ(solutions("X = Y + 1", none), Solutions{});
}

// Arithmetic -------------------------------------------------------------------------------------

std::string value_of(std::string_view expression_text) {
  FactBase none;
  const auto s = solutions_in_order("V = " + std::string(expression_text), none);
  if (s.empty()) return "<none>";
  EXPECT_EQ(s.size(), 1u);
  return s[0].substr(2);
}

TEST(ArithmeticTest, Operators) {
  EXPECT_EQ(value_of("2 + 3"), "5");
  EXPECT_EQ(value_of("2 - 5"), "-3");
  EXPECT_EQ(value_of("4 * -3"), "-12");
  EXPECT_EQ(value_of("7 / 2"), "3.5");
  EXPECT_EQ(value_of("6 / 3"), "2.0");  // division is always real
  EXPECT_EQ(value_of("1.5 + 1"), "2.5");
  EXPECT_EQ(value_of("0.5 * 4"), "2.0");
  EXPECT_EQ(value_of("-(3)"), "-3");
  EXPECT_EQ(value_of("-(2.5)"), "-2.5");
  EXPECT_EQ(value_of("--4"), "4");
}

TEST(ArithmeticTest, PrecedenceAndAssociativity) {
  EXPECT_EQ(value_of("2 + 3 * 4"), "14");
  EXPECT_EQ(value_of("(2 + 3) * 4"), "20");
  EXPECT_EQ(value_of("10 - 4 - 3"), "3");
  EXPECT_EQ(value_of("10 - (4 - 3)"), "9");
  EXPECT_EQ(value_of("2 * 3 / 4"), "1.5");
  EXPECT_EQ(value_of("-2 * 3"), "-6");
  EXPECT_EQ(value_of("-(2 + 3) * 2"), "-10");
}

TEST(ArithmeticTest, IntegerOverflowFallsBackToReal) {
  EXPECT_EQ(value_of("9223372036854775807 + 1"), "9223372036854775808.0");
  EXPECT_EQ(value_of("9223372036854775807 * 2"), "18446744073709551616.0");
  EXPECT_EQ(value_of("-9223372036854775807 - 2"), "-9223372036854775808.0");
  EXPECT_EQ(value_of("9223372036854775806 + 1"), "9223372036854775807");  // no overflow: exact
  // The most negative integer is reachable, and negating it overflows.
  EXPECT_EQ(value_of("-9223372036854775807 - 1"), "-9223372036854775808");
  EXPECT_EQ(value_of("-(-9223372036854775807 - 1)"), "9223372036854775808.0");
  EXPECT_EQ(value_of("abs(-9223372036854775807 - 1)"), "9223372036854775808.0");
}

TEST(ArithmeticTest, ResultsThatAreNotNumbersHaveNoValue) {
  EXPECT_EQ(value_of("1 / 0"), "<none>");
  EXPECT_EQ(value_of("1 / 0.0"), "<none>");
  EXPECT_EQ(value_of("0 / 0"), "<none>");
  EXPECT_EQ(value_of("sqrt(-1)"), "<none>");
  EXPECT_EQ(value_of("1e308 * 10"), "<none>");  // not finite
  EXPECT_EQ(value_of("a + 1"), "<none>");
  EXPECT_EQ(value_of("\"1\" + 1"), "<none>");
  FactBase none;
  EXPECT_FALSE(holds("1 / 0 != 1", none));
  EXPECT_FALSE(holds("1 / 0 = 1 / 0", none));
}

TEST(ArithmeticTest, BuiltinFunctions) {
  EXPECT_EQ(value_of("abs(-3)"), "3");
  EXPECT_EQ(value_of("abs(3)"), "3");
  EXPECT_EQ(value_of("abs(-2.5)"), "2.5");
  EXPECT_EQ(value_of("min(3, 2)"), "2");
  EXPECT_EQ(value_of("max(3, 2)"), "3");
  EXPECT_EQ(value_of("min(1, 2.5)"), "1.0");  // mixed: real
  EXPECT_EQ(value_of("max(3, 2.5)"), "3.0");
  EXPECT_EQ(value_of("sqrt(16)"), "4.0");
  EXPECT_EQ(value_of("sqrt(2.25)"), "1.5");
  EXPECT_EQ(value_of("dist(0, 0, 3, 4)"), "5.0");
  EXPECT_EQ(value_of("dist(1, 1, 4, 5)"), "5.0");
  EXPECT_EQ(value_of("dist(4, 5, 1, 1)"), "5.0");
  EXPECT_EQ(value_of("max(abs(-7), min(2, 9)) + 1"), "8");
}

TEST_F(QueryTest, ArithmeticOverBoundVariables) {
  EXPECT_EQ(solutions("at(r2, X, Y) and D = X * Y + 1", world_), (Solutions{"X=3 Y=4 D=13"}));
  EXPECT_EQ(solutions("at(A, X, Y) and X + Y > 10", world_), (Solutions{"A=r4 X=7 Y=7"}));
  EXPECT_EQ(solutions("at(A, X, Y) and shelf(s3, SX, SY) and dist(X, Y, SX, SY) < 3", world_),
            (Solutions{"A=r2 X=3 Y=4 SX=5 SY=6", "A=r4 X=7 Y=7 SX=5 SY=6"}));
}

// Lookups ----------------------------------------------------------------------------------------

class LookupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    load(facts_,
         "return_status(walk_ahead, failure). return_status(turn, success).\n"
         "distance(a, 3). distance(a, 7). distance(b, 10).\n"
         "level(battery, 80).\n");
  }
  FactBase facts_;
};

TEST_F(LookupTest, ReadsTheLastArgumentOfAFact) {
  EXPECT_TRUE(holds("return_status(walk_ahead) = failure", facts_));
  EXPECT_FALSE(holds("return_status(walk_ahead) = success", facts_));
  EXPECT_TRUE(holds("return_status(turn) != failure", facts_));
  EXPECT_FALSE(holds("return_status(jump) = failure", facts_));  // no such fact: no value
  EXPECT_FALSE(holds("return_status(jump) != failure", facts_));
  EXPECT_EQ(solutions("S = return_status(walk_ahead)", facts_), Solutions{"S=failure"});
  EXPECT_EQ(solutions("return_status(walk_ahead) = S", facts_), Solutions{"S=failure"});
}

TEST_F(LookupTest, EachMatchingFactInTurn) {
  EXPECT_TRUE(holds("distance(a) > 5", facts_));
  EXPECT_FALSE(holds("distance(a) > 7", facts_));
  EXPECT_EQ(solutions("D = distance(a)", facts_), (Solutions{"D=3", "D=7"}));
  EXPECT_EQ(solutions("distance(a) = distance(a)", facts_).size(), 2u);  // 3 = 3 and 7 = 7
}

TEST_F(LookupTest, BindsVariablesInItsArguments) {
  EXPECT_EQ(solutions("return_status(B) = failure", facts_), Solutions{"B=walk_ahead"});
  EXPECT_EQ(solutions("distance(P) >= 7", facts_), (Solutions{"P=a", "P=b"}));
  EXPECT_EQ(solutions("distance(P) = D and D < 5", facts_), (Solutions{"P=a D=3"}));
}

TEST_F(LookupTest, InsideArithmetic) {
  EXPECT_TRUE(holds("level(battery) + 5 > 82", facts_));
  EXPECT_FALSE(holds("level(battery) + 5 > 85", facts_));
  EXPECT_EQ(solutions("X = level(battery) / 2 + distance(b)", facts_), Solutions{"X=50.0"});
}

TEST_F(LookupTest, EvaluateExpressions) {
  VariableTable vars;
  Diagnostics d;
  auto f = parse_formula("X = distance(a) * 2", vars, d);
  ASSERT_TRUE(f) << d.format();
  const Expression& e = f->sides[1];
  Bindings b(vars.size());
  EXPECT_EQ(evaluate_first(e, facts_, b), std::optional<Term>(num(6)));
  EXPECT_EQ(b.size(), vars.size());
  std::vector<Term> values;
  EXPECT_FALSE(evaluate(e, facts_, b, [&](const Term& v) {
    values.push_back(v);
    return false;
  }));
  EXPECT_EQ(values, (std::vector<Term>{num(6), num(14)}));
  EXPECT_EQ(evaluate_first(Expression::lookup(Symbol::intern("distance"), {sym("z")}), facts_, b),
            std::nullopt);
  EXPECT_EQ(evaluate_first(Expression::constant(Term::variable(0)), facts_, b), std::nullopt);  // unbound
}

// Several fact bases -----------------------------------------------------------------------------

TEST(FactSourceTest, QueriesSpanSeveralBases) {
  FactBase world, mental, social;
  load(world, "at(r1, 1, 2). at(r2, 3, 4). p(1).");
  load(mental, "goal(r1, deliver(box1)). goal(r3, charge). p(2).");
  load(social, "partner(r1, r2). p(3).");
  const FactSource two{&world, &mental};
  const FactSource three{&world, &mental, &social};
  EXPECT_EQ(solutions("at(A, X, Y) and goal(A, G)", two), Solutions{"A=r1 X=1 Y=2 G=deliver(box1)"});
  EXPECT_EQ(solutions("at(A, X, Y) and goal(A, G)", world), Solutions{});
  EXPECT_EQ(solutions("at(A, X, Y) and goal(A, G)", mental), Solutions{});
  EXPECT_EQ(solutions("goal(A, G) and partner(A, B) and at(B, X, Y)", three),
            Solutions{"A=r1 G=deliver(box1) B=r2 X=3 Y=4"});
  EXPECT_EQ(solutions("goal(A, G) and partner(A, B)", two), Solutions{});
  // The bases are searched in order.
  EXPECT_EQ(solutions_in_order("p(X)", three), (Solutions{"X=1", "X=2", "X=3"}));
  EXPECT_EQ(solutions_in_order("p(X)", FactSource{&social, &world}), (Solutions{"X=3", "X=1"}));
  EXPECT_TRUE(holds("p(3) and p(1)", three));
  EXPECT_FALSE(holds("p(3) and p(1)", two));
  EXPECT_EQ(two.bases().size(), 2u);
  EXPECT_EQ(FactSource(world).bases().size(), 1u);
}

TEST(FactSourceTest, AFactInTwoBasesIsFoundInEach) {
  FactBase a, b;
  load(a, "p(1). q.");
  load(b, "p(1). q.");
  const FactSource both{&a, &b};
  EXPECT_EQ(solutions_in_order("p(X)", both), (Solutions{"X=1", "X=1"}));
  EXPECT_EQ(solutions_in_order("p(1)", both), (Solutions{"", ""}));
  EXPECT_EQ(solutions_in_order("q", both), (Solutions{"", ""}));
}

// Bindings ---------------------------------------------------------------------------------------

TEST_F(QueryTest, HoldsLeavesBindingsUnchanged) {
  Query q("at(A, X, Y) and shelf(S, X, Y) and D = X + Y");
  Bindings b(q.variables.size());
  b.bind(q.slot("A"), sym("r2"));
  const std::vector<Term> before(b.values().begin(), b.values().end());
  EXPECT_TRUE(holds(q.formula, world_, b));
  EXPECT_EQ(std::vector<Term>(b.values().begin(), b.values().end()), before);
  EXPECT_FALSE(b.bound(q.slot("S")));
  b.bind(q.slot("A"), sym("r4"));
  EXPECT_FALSE(holds(q.formula, world_, b));
  EXPECT_EQ(b[q.slot("A")], sym("r4"));
  EXPECT_FALSE(b.bound(q.slot("X")));
}

TEST_F(QueryTest, HoldsLeavesBindingsUnchangedAfterALookup) {
  FactBase facts;
  load(facts, "distance(a, 3).");
  Query q("distance(P) = D");
  Bindings b(q.variables.size());
  EXPECT_TRUE(holds(q.formula, facts, b));
  EXPECT_EQ(b.size(), q.variables.size());  // no scratch slot left behind
  EXPECT_FALSE(b.bound(q.slot("P")));
  EXPECT_FALSE(b.bound(q.slot("D")));
}

TEST_F(QueryTest, SolveFirstKeepsTheBindingsOfTheFirstSolution) {
  Query q("at(A, X, Y) and shelf(S, X, Y) and A = r2");
  Bindings b(q.variables.size());
  ASSERT_TRUE(solve_first(q.formula, world_, b));
  EXPECT_EQ(show(q.variables, b.values()), "A=r2 X=3 Y=4 S=s2");
  // The bindings are on the trail: they can be undone.
  b.undo(0);
  EXPECT_EQ(show(q.variables, b.values()), "A=_ X=_ Y=_ S=_");
}

TEST_F(QueryTest, SolveFirstWithoutSolutionChangesNothing) {
  Query q("at(A, X, Y) and shelf(S, X, Y) and A = r4");
  Bindings b(q.variables.size());
  b.set(q.slot("Y"), num(7));  // not on the trail
  EXPECT_FALSE(solve_first(q.formula, world_, b));
  EXPECT_EQ(show(q.variables, b.values()), "A=_ X=_ Y=7 S=_");
}

TEST_F(QueryTest, SolveStopsWhenTheVisitorSaysSo) {
  Query q("at(A, X, Y)");
  Bindings b(q.variables.size());
  int seen = 0;
  EXPECT_TRUE(solve(q.formula, world_, b, [&](Bindings& s) {
    EXPECT_TRUE(s.bound(0));
    return ++seen == 2;
  }));
  EXPECT_EQ(seen, 2);
  EXPECT_TRUE(b.bound(q.slot("A")));  // the second solution stays bound

  Bindings c(q.variables.size());
  seen = 0;
  EXPECT_FALSE(solve(q.formula, world_, c, [&](Bindings&) {
    ++seen;
    return false;
  }));
  EXPECT_EQ(seen, 5);
  EXPECT_EQ(show(q.variables, c.values()), "A=_ X=_ Y=_");  // everything undone
}

TEST(BindingsTest, TrailUndoCommitReset) {
  Bindings b(3);
  EXPECT_EQ(b.size(), 3u);
  EXPECT_FALSE(b.bound(0));
  b.bind(0, num(1));
  const std::size_t m = b.mark();
  b.bind(1, num(2));
  b.set(2, num(3));
  b.undo(m);
  EXPECT_EQ(b[0], num(1));
  EXPECT_FALSE(b.bound(1));
  EXPECT_EQ(b[2], num(3));  // set() is not undone
  b.commit();
  b.undo(0);
  EXPECT_EQ(b[0], num(1));  // committed
  b.resize(5);
  EXPECT_FALSE(b.bound(4));
  b.reset();
  EXPECT_FALSE(b.bound(0));
  EXPECT_FALSE(b.bound(2));
}

TEST(UnifyTest, BindsVariablesOrUndoes) {
  const Term x = Term::variable(0), y = Term::variable(1);
  Bindings b(2);
  EXPECT_TRUE(unify(Term::compound("f", {x, sym("b")}), Term::compound("f", {sym("a"), sym("b")}), b));
  EXPECT_EQ(b[0], sym("a"));
  b.reset();
  // Fails on the second argument after binding the first: the first binding is undone.
  EXPECT_FALSE(unify(Term::compound("f", {x, sym("b")}), Term::compound("f", {sym("a"), sym("c")}), b));
  EXPECT_FALSE(b.bound(0));
  EXPECT_FALSE(unify(Term::compound("f", {x, x}), Term::compound("f", {sym("a"), sym("c")}), b));
  EXPECT_FALSE(b.bound(0));
  EXPECT_TRUE(unify(Term::compound("f", {x, x}), Term::compound("f", {sym("a"), sym("a")}), b));
  EXPECT_EQ(b[0], sym("a"));
  // Already bound: compared.
  EXPECT_TRUE(unify(x, sym("a"), b));
  EXPECT_FALSE(unify(x, sym("z"), b));
  EXPECT_FALSE(unify(Term::compound("f", {y}), Term::compound("g", {sym("a")}), b));
  EXPECT_FALSE(unify(Term::compound("f", {y}), Term::compound("f", {sym("a"), sym("b")}), b));
  EXPECT_FALSE(unify(Term::compound("f", {y}), sym("f"), b));
  EXPECT_FALSE(b.bound(1));
  EXPECT_TRUE(unify(Term::compound("f", {Term::compound("g", {y})}),
                    Term::compound("f", {Term::compound("g", {num(5)})}), b));
  EXPECT_EQ(b[1], num(5));
  EXPECT_TRUE(unify(num(5), num(5), b));
  EXPECT_FALSE(unify(num(5), Term::real(5.0), b));  // unification is structural
}

TEST(SubstituteTest, ReplacesBoundVariables) {
  const Term x = Term::variable(0), y = Term::variable(1);
  Bindings b(2);
  b.bind(0, num(1));
  const Term t = Term::compound("f", {x, Term::compound("g", {y}), sym("a")});
  const Term partly = substitute(t, b);
  EXPECT_EQ(partly, Term::compound("f", {num(1), Term::compound("g", {y}), sym("a")}));
  EXPECT_FALSE(partly.is_ground());
  b.bind(1, Term::compound("h", {sym("c")}));
  const Term whole = substitute(t, b);
  EXPECT_TRUE(whole.is_ground());
  EXPECT_EQ(
      whole.bits(),
      Term::compound("f", {num(1), Term::compound("g", {Term::compound("h", {sym("c")})}), sym("a")}).bits());
  EXPECT_EQ(substitute(x, b), num(1));
  EXPECT_EQ(substitute(Term::variable(1), Bindings(2)), Term::variable(1));  // unbound stays
  EXPECT_EQ(substitute(sym("k"), b), sym("k"));
  EXPECT_EQ(substitute(Term::string("s"), b), Term::string("s"));
}

TEST(AllSolutionsTest, ValuesOfEverySlotInSearchOrder) {
  FactBase facts;
  facts.assert_fact(Term::compound("p", {num(1)}));
  Query q("p(X) and Y = X + 1");
  const auto all = all_solutions(q.formula, facts, q.variables.size());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0], (std::vector<Term>{num(1), num(2)}));
}

}  // namespace
}  // namespace interrap::kb
