// The source-text lexer of controller/source_text.h against hand-counted positions, tokens and
// messages (every expected value below is counted by hand from the literal text).
#include "controller/source_text.h"

#include <gtest/gtest.h>

#include <string>

namespace ipamacs::controller {
namespace {

TEST(SourceText, CommentLinesAreBlankedAndPositionsKept) {
  // Line 2 is a comment (first non-blank is '#'); the '#' on line 3 is not.
  const SourceText src("a 1\n  # note\nb #2\n", "t.txt");
  EXPECT_EQ(src.text(), "a 1\n        \nb #2\n");
  EXPECT_EQ(src.size(), 18u);
  const std::size_t b = src.skip_blank(3);  // past the newline and the blanked comment line
  EXPECT_EQ(src.at(b), 'b');
  EXPECT_EQ(src.line(b), 3);
  EXPECT_EQ(src.column(b), 1);
  EXPECT_EQ(src.at(src.size()), '\0');
  EXPECT_TRUE(src.at_end(src.size()));
}

TEST(SourceText, ColumnsCountCodePoints) {
  // "µ" is two bytes (C2 B5) and one column; a tab is one column.
  const SourceText src("\xc2\xb5\tx", "t.txt");
  EXPECT_EQ(src.column(0), 1);  // µ
  EXPECT_EQ(src.column(2), 2);  // the tab
  EXPECT_EQ(src.column(3), 3);  // x
  EXPECT_EQ(src.column(src.size()), 4);
}

TEST(SourceText, WordsAndValues) {
  const SourceText src("fz_2 -5 2.5 1e-3 5000ms .5 5. 1e+", "t.txt");
  EXPECT_EQ(src.word(0), "fz_2");
  EXPECT_EQ(src.word_end(5), 5u);              // '-' starts no word
  EXPECT_EQ(src.value_end(5), 7u);             // "-5"
  EXPECT_EQ(src.value_end(8), 11u);            // "2.5"
  EXPECT_EQ(src.value_end(12), 16u);           // "1e-3": the sign after the exponent belongs to it
  EXPECT_EQ(src.value_end(17), 23u);           // "5000ms"
  EXPECT_EQ(src.unsigned_float_end(24), 26u);  // ".5"
  EXPECT_EQ(src.unsigned_float_end(27), 29u);  // "5."
  EXPECT_EQ(src.unsigned_float_end(30), 31u);  // "1e+" without exponent digits: just "1"
  EXPECT_EQ(src.unsigned_float_end(17), 21u);  // "5000" of "5000ms"
  EXPECT_EQ(src.unsigned_float_end(0), 0u);    // no number at a word
  EXPECT_EQ(src.float_value(12, 16), 1e-3);
  EXPECT_EQ(src.float_value(24, 26), 0.5);
  const SourceText huge("1e999", "t.txt");
  EXPECT_FALSE(huge.float_value(0, 5).has_value());  // out of the range of double
}

TEST(SourceText, FoundQuotesTokensAndEscapesBytes) {
  const SourceText src("fx -2.5 \x01 \xc2\xb5", "t.txt");
  EXPECT_EQ(src.found(0), "'fx'");
  EXPECT_EQ(src.found(3), "'-2.5'");
  EXPECT_EQ(src.found(8), "'\\x01'");
  EXPECT_EQ(src.found(10), "'\xc2\xb5'");  // a whole UTF-8 character
  EXPECT_EQ(src.found(src.size()), "end of file");
  const SourceText bad("\xc2x", "t.txt");  // a lead byte without its continuation
  EXPECT_EQ(bad.found(0), "'\\xc2'");
  const SourceText longword(std::string(50, 'a'), "t.txt");
  EXPECT_EQ(longword.found(0), "'" + std::string(40, 'a') + "...'");
}

TEST(SourceText, ExpectedMessagesAndPositions) {
  const SourceText src("dt 5 # x\nfz  \n", "p.txt");
  const ParseError e = src.expected(5, "':' after dt value");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.column(), 6);
  EXPECT_EQ(std::string(e.what()),
            "p.txt:1:6: expected ':' after dt value, found '#' ('#' starts a comment only as the "
            "first non-blank character of a line)");
  // At the end of the file: just after the last non-blank character ("fz" ends at 2:3).
  const ParseError end = src.expected(src.size(), "a value");
  EXPECT_EQ(end.line(), 2);
  EXPECT_EQ(end.column(), 3);
  EXPECT_EQ(end.message(), "unterminated entry: expected a value before end of file");
  const SourceText blank("  \n ", "b.txt");
  EXPECT_EQ(std::string(blank.error(blank.size(), "empty").what()), "b.txt:1:1: empty");
}

TEST(SourceText, SizeLimitsThrowParseErrorWithoutPosition) {
  try {
    check_text_size(std::string(11, 'x'), "given", 10, "pattern");
    FAIL() << "no error above the limit";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.source(), "given");
    EXPECT_EQ(std::string(e.what()).rfind("given: ", 0), 0u) << e.what();
  }
  EXPECT_NO_THROW(check_text_size(std::string(10, 'x'), "given", 10, "pattern"));
  try {
    read_source_file("/nonexistent/ipamacs/p.txt", 100, "pattern");
    FAIL() << "no error for a missing file";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.source(), "/nonexistent/ipamacs/p.txt");
  }
}

}  // namespace
}  // namespace ipamacs::controller
