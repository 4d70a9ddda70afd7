// io::terminal_safe: text from a file, printed so that a terminal shows it and acts on none
// of it (docs/hardening.md); io::valid_utf8 against hand-encoded sequences.
#include <gtest/gtest.h>

#include <string>

#include "io/terminal_text.hpp"

namespace ulna::io {
namespace {

TEST(TerminalText, ShowsControlsEscaped) {
  EXPECT_EQ(terminal_safe("grasp"), "grasp");
  EXPECT_EQ(terminal_safe("\x1b]0;owned\x07"), "\\x1b]0;owned\\x07");  // a window-title sequence
  EXPECT_EQ(terminal_safe("\x1b[2J\x1b[H"), "\\x1b[2J\\x1b[H");        // clear the screen
  EXPECT_EQ(terminal_safe("a\nb\rc\td"), "a\\x0ab\\x0dc\\x09d");
  EXPECT_EQ(terminal_safe(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(terminal_safe("\x7f"), "\\x7f");
  EXPECT_EQ(terminal_safe("C:\\x1b"), "C:\\\\x1b");  // a backslash in the text cannot pass for an escape
}

TEST(TerminalText, ShowsC1AndBidiControlsAsCodePoints) {
  EXPECT_EQ(terminal_safe("\xc2\x9b"
                          "31m"),
            "\\u{009b}31m");  // U+009B: CSI on 8-bit terminals
  EXPECT_EQ(terminal_safe("abc\xe2\x80\xae"
                          "fed"),
            "abc\\u{202e}fed");  // right-to-left override
  EXPECT_EQ(terminal_safe("\xe2\x81\xa6x\xe2\x81\xa9"), "\\u{2066}x\\u{2069}");
  EXPECT_EQ(terminal_safe("\xe2\x80\xa8"), "\\u{2028}");
}

TEST(TerminalText, KeepsUtf8AndShowsOtherBytes) {
  EXPECT_EQ(terminal_safe("gr\xc3\xa9"
                          "ce \xe6\x89\x8b \xf0\x9f\xa4\x96"),
            "gr\xc3\xa9"
            "ce \xe6\x89\x8b \xf0\x9f\xa4\x96");
  EXPECT_EQ(terminal_safe("\xff\xfe"), "\\xff\\xfe");
  EXPECT_EQ(terminal_safe("\xc0\xaf"), "\\xc0\\xaf");                    // an overlong '/'
  EXPECT_EQ(terminal_safe("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a surrogate
  EXPECT_EQ(terminal_safe("\xe6\x89"), "\\xe6\\x89");                    // cut short
  EXPECT_EQ(terminal_safe("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // past U+10FFFF
}

TEST(TerminalText, BoundsWhatIsShown) {
  const std::string s = terminal_safe(std::string(10000, 'a'), 16);
  EXPECT_EQ(s, std::string(16, 'a') + "... (10000 bytes)");
}

TEST(TerminalText, Utf8Validity) {
  EXPECT_TRUE(valid_utf8(""));
  EXPECT_TRUE(valid_utf8("right_elbow"));
  EXPECT_TRUE(valid_utf8("\xc3\xa9\xe6\x89\x8b\xf0\x9f\xa4\x96\xf4\x8f\xbf\xbf"));
  EXPECT_TRUE(valid_utf8("\x1b"));  // valid, though not printable: terminal_safe's job
  EXPECT_FALSE(valid_utf8("\xff"));
  EXPECT_FALSE(valid_utf8("\x80"));
  EXPECT_FALSE(valid_utf8("\xc1\xbf"));
  EXPECT_FALSE(valid_utf8("\xe0\x9f\xbf"));  // overlong
  EXPECT_FALSE(valid_utf8("\xed\xbf\xbf"));  // a surrogate
  EXPECT_FALSE(valid_utf8("\xf0\x8f\xbf\xbf"));
  EXPECT_FALSE(valid_utf8("\xc3"));
}

}  // namespace
}  // namespace ulna::io
