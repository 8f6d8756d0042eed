// Tests for util/fixed.hpp: numbers in messages and beat files have a fixed
// count of decimals whatever the process's locale.
#include "robodance/util/fixed.hpp"

#include <gtest/gtest.h>

#include <clocale>
#include <limits>
#include <locale>
#include <string>

namespace robodance::util {
namespace {

TEST(Fixed, RoundsToTheDecimalsAsked) {
  EXPECT_EQ(fixed(0.1254), "0.125");
  EXPECT_EQ(fixed(0.1256), "0.126");
  EXPECT_EQ(fixed(-3.0), "-3.000");
  EXPECT_EQ(fixed(112.96, 1), "113.0");
  EXPECT_EQ(fixed(0.05, 2), "0.05");
  EXPECT_EQ(fixed(2.5, 0), "2");  // round half to even, as printf does
  EXPECT_EQ(fixed(1.0, 99), "1.00000000000000000");  // clamped to 17
}

TEST(Fixed, NonFiniteAndHugeValuesAreWrittenNotCut) {
  EXPECT_EQ(fixed(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(fixed(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(fixed(-std::numeric_limits<double>::infinity()), "-inf");
  const std::string big = fixed(std::numeric_limits<double>::max());
  EXPECT_EQ(big.size(), 309u + 4u);  // 309 digits, the point, 3 decimals
  EXPECT_EQ(big.substr(big.size() - 4), ".000");
}

TEST(Shortest, ReadsBackAsTheSameDouble) {
  for (double x : {0.1, 1e9, -2.5e-300, 1.0 / 3.0, 10.0})
    EXPECT_EQ(std::stod(shortest(x)), x) << shortest(x);
  EXPECT_EQ(shortest(0.1), "0.1");
  EXPECT_EQ(shortest(1e9), "1e+09");
  EXPECT_EQ(shortest(10.0), "10");
}

TEST(Significant, KeepsTheDigitsAsked) {
  EXPECT_EQ(significant(1e30), "1e+30");
  EXPECT_EQ(significant(2512.0), "2.51e+03");
  EXPECT_EQ(significant(0.5), "0.5");
  EXPECT_EQ(significant(123456.0, 1), "1e+05");
  EXPECT_EQ(significant(1.0 / 3.0, 99), "0.33333333333333331");  // clamped to 17
}

// A C++ global locale with a comma decimal point: what a stream-based
// formatter (the ones this replaced) would have written "0,125" under.
struct CommaPoint : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
};

TEST(Fixed, IgnoresTheGlobalCppLocale) {
  const std::locale before = std::locale::global(std::locale(std::locale::classic(), new CommaPoint));
  const std::string got = fixed(0.125);
  std::locale::global(before);
  EXPECT_EQ(got, "0.125");
}

TEST(Fixed, IgnoresACommaCLocale) {
  // A robot computer set to de_DE writes 0,125 through printf; the beat
  // files and messages must not change with it.
  const char* had = std::setlocale(LC_NUMERIC, nullptr);
  const std::string before = had ? had : "C";
  if (!std::setlocale(LC_NUMERIC, "de_DE.UTF-8") && !std::setlocale(LC_NUMERIC, "fr_FR.UTF-8"))
    GTEST_SKIP() << "no comma-decimal locale installed (de_DE.UTF-8, fr_FR.UTF-8)";
  const std::string got = fixed(0.125);
  std::setlocale(LC_NUMERIC, before.c_str());
  EXPECT_EQ(got, "0.125");
}

}  // namespace
}  // namespace robodance::util
