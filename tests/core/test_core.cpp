// Unit tests of core: Philox known answers (Random123 kat_vectors), stream independence, uniform
// and normal moments, SHA-256 of known strings.
#include <gtest/gtest.h>

#include <cmath>

#include "spoutdem/core/hash.hpp"
#include "spoutdem/core/rng.hpp"

using namespace spoutdem;

TEST(Philox, KnownAnswerVectors) {
  // Random123 kat_vectors: counter, key -> output, for Philox4x32-10.
  EXPECT_EQ(philox4x32_10({0, 0, 0, 0}, {0, 0}),
            (PhiloxBlock{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}));
  EXPECT_EQ(philox4x32_10({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
                          {0xffffffffu, 0xffffffffu}),
            (PhiloxBlock{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}));
  EXPECT_EQ(philox4x32_10({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u},
                          {0xa4093822u, 0x299f31d0u}),
            (PhiloxBlock{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}));
}

TEST(CounterRng, SameKeySameNumbersDifferentKeysDiffer) {
  CounterRng a(42, RngStream::test, 7), b(42, RngStream::test, 7), c(42, RngStream::test, 8),
      d(43, RngStream::test, 7), e(42, RngStream::psd, 7);
  for (int i = 0; i < 10; ++i) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_NE(x, c.uniform());
    EXPECT_NE(x, d.uniform());
    EXPECT_NE(x, e.uniform());
  }
}

TEST(CounterRng, UniformAndNormalMoments) {
  // 2e5 samples: the standard error of the mean of U(0,1) is 0.29/sqrt(2e5) = 6.5e-4 and of a
  // normal 2.2e-3; 5 sigma bounds make a false failure practically impossible.
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    CounterRng r(1, RngStream::test, static_cast<std::uint64_t>(i));
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    su2 += u * u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 5 * 6.5e-4);
  EXPECT_NEAR(su2 / n - 0.25, 1.0 / 12.0 - 0.0, 5 * 1e-3);
  EXPECT_NEAR(sn / n, 0.0, 5 * 2.3e-3);
  EXPECT_NEAR(sn2 / n, 1.0, 5 * 3.2e-3);  // sd of z^2 is sqrt(2)
}

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 h;
  h.update("a");
  h.update("bc");
  EXPECT_EQ(h.hex(), sha256_hex("abc"));
}
