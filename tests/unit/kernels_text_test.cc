// kernels/text.h: whitespace folding and the escaping that keeps an error
// message that echoes a scene's bytes one printable line.

#include <kernels/text.h>

#include <gtest/gtest.h>

using granbath::collapse_blanks;
using granbath::printable;

TEST(Text, CollapseBlanksFoldsRunsAndTrims)
{
  EXPECT_EQ(collapse_blanks("  a \t\n b\r\n"), "a b");
  EXPECT_EQ(collapse_blanks(""), "");
}

TEST(Text, PrintableKeepsAsciiAndValidUtf8)
{
  EXPECT_EQ(printable("set Intruder mass = 5"), "set Intruder mass = 5");
  // U+221E (3 bytes), U+00E9 (2 bytes), U+1F600 (4 bytes) pass unchanged.
  EXPECT_EQ(printable("\xe2\x88\x9e \xc3\xa9 \xf0\x9f\x98\x80"),
            "\xe2\x88\x9e \xc3\xa9 \xf0\x9f\x98\x80");
}

TEST(Text, PrintableEscapesControlsAndInvalidBytes)
{
  EXPECT_EQ(printable(std::string("a\nb\rc\x0c"
                                  "d\x7f",
                                  8)),
            "a\\x0ab\\x0dc\\x0cd\\x7f");
  EXPECT_EQ(printable(std::string("\0", 1)), "\\x00");
  // NEL (U+0085) is a line break to some terminals and to Python.
  EXPECT_EQ(printable("x\xc2\x85y"), "x\\xc2\\x85y");
  // A lone continuation byte, a truncated sequence, an overlong lead byte.
  EXPECT_EQ(printable("\x85"), "\\x85");
  EXPECT_EQ(printable("\xe2\x88"), "\\xe2\\x88");
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");
  // Nothing a terminal would break on survives.
  const std::string out = printable("\x01\x02\x1b[2J\n\xc2\x9f");
  for (const char c : out)
    EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f);
}

TEST(Text, EditDistanceCountsOneCharacterEdits)
{
  EXPECT_EQ(granbath::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(granbath::edit_distance("", "abc"), 3u);
  EXPECT_EQ(granbath::edit_distance("T_tr", "t_TR"), 3u);
  EXPECT_EQ(granbath::edit_distance("T_tr", "t_TR", true), 0u);
}

TEST(Text, ClosestMatchIsTheFirstNearestWithinTheLimit)
{
  const std::vector<std::string> names = {"T_tr", "T_g", "a2"};
  EXPECT_EQ(granbath::closest_match(names, "T_tx", 3), "T_tr");
  EXPECT_EQ(granbath::closest_match(names, "T_q", 1), "T_g");
  // T_tr and T_g are both 2 away from T_xy: the first listed wins.
  EXPECT_EQ(granbath::closest_match(names, "T_xy", 3), "T_tr");
  EXPECT_EQ(granbath::closest_match(names, "energy", 3), "");
}
