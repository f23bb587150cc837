// app/prm_text.h: a parameter file's statements as deal.II reads them.

#include <app/prm_text.h>

#include <gtest/gtest.h>

using granbath::prm_statements;
using granbath::PrmStatement;
using Kind = PrmStatement::Kind;

TEST(PrmText, StatementsCarryTheirSubsectionPathAndLine)
{
  const auto s = prm_statements("# a scene\n"
                                "subsection  Physics\n"
                                "  set Intruder   mass = 5 # M\n"
                                "end\n"
                                "include  other.prm\n");
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].kind, Kind::subsection);
  EXPECT_EQ(s[0].name, "Physics");
  EXPECT_TRUE(s[0].path.empty());
  EXPECT_EQ(s[1].kind, Kind::set);
  EXPECT_EQ(s[1].first_line, 3u);
  EXPECT_EQ(s[1].path, std::vector<std::string>{"Physics"});
  EXPECT_EQ(s[1].name, "Intruder mass");
  EXPECT_EQ(s[1].value, " 5");
  EXPECT_EQ(s[2].kind, Kind::end);
  EXPECT_EQ(s[3].kind, Kind::include);
  EXPECT_EQ(s[3].name, "other.prm");
  EXPECT_TRUE(s[3].path.empty());
}

TEST(PrmText, ContinuationsJoinLinesAndValueOffsetsPointIntoTheText)
{
  const std::string text = "SET Checks = a, \\\n   b\n";
  const auto        s    = prm_statements(text);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].kind, Kind::set);
  EXPECT_EQ(s[0].first_line, 1u);
  EXPECT_EQ(s[0].last_line, 2u);
  EXPECT_FALSE(s[0].unterminated);
  EXPECT_EQ(s[0].value, " a,    b");
  ASSERT_EQ(s[0].value_offsets.size(), s[0].value.size());
  for (std::size_t i = 0; i < s[0].value.size(); ++i)
    EXPECT_EQ(text[s[0].value_offsets[i]], s[0].value[i]);
}

TEST(PrmText, EscapedHashIsNoCommentAndAnOpenContinuationIsUnterminated)
{
  const auto s = prm_statements("set A = x\\#y # comment\nset B = 1 \\\n");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].value, " x\\#y");
  EXPECT_TRUE(s[1].unterminated);
}

TEST(PrmText, AnIncludedFilesEndClosesTheIncludersSubsection)
{
  const auto s = prm_statements("end\nset A = 1\n", {"Physics"});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].kind, Kind::end);
  EXPECT_TRUE(s[1].path.empty());
  EXPECT_EQ(prm_statements("end\n").front().kind, Kind::end);
  EXPECT_EQ(prm_statements("end now\n").front().kind, Kind::other);
  EXPECT_EQ(prm_statements("include\n").front().kind, Kind::other);
}
