#include <gtest/gtest.h>

#include "flyshift/dbc/text_encoding.hpp"

namespace flyshift::dbc {
namespace {

TEST(DbcTextEncoding, RecognisesUtf8) {
  EXPECT_TRUE(is_valid_utf8("plain ascii"));
  EXPECT_TRUE(is_valid_utf8("\xC3\xA4\xE2\x82\xAC\xF0\x9F\x98\x80"));
  EXPECT_FALSE(is_valid_utf8("\xE4"));          // cp1252 a-umlaut
  EXPECT_FALSE(is_valid_utf8("\xC0\xAF"));      // overlong
  EXPECT_FALSE(is_valid_utf8("\xED\xA0\x80"));  // surrogate
  EXPECT_FALSE(is_valid_utf8("\xE2\x82"));      // truncated
}

TEST(DbcTextEncoding, DropsTheByteOrderMark) {
  const DecodedText decoded = decode_dbc_bytes("\xEF\xBB\xBFVERSION");
  EXPECT_EQ(decoded.utf8, "VERSION");
  EXPECT_EQ(decoded.detected, SourceEncoding::utf8);
}

TEST(DbcTextEncoding, ConvertsWindows1252) {
  const DecodedText decoded = decode_dbc_bytes("\x80\x81\x9F\xA0\xE4\xFF");
  EXPECT_EQ(decoded.detected, SourceEncoding::cp1252);
  EXPECT_EQ(decoded.utf8, "\xE2\x82\xAC\xC2\x81\xC5\xB8\xC2\xA0\xC3\xA4\xC3\xBF");
}

}  // namespace
}  // namespace flyshift::dbc
