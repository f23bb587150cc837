// The Monte Carlo's random streams against independent facts: Random123's
// published known-answer vector, the published ziggurat constants, and the normal
// and exponential distributions (chi^2 over equiprobable bins, moments, tails),
// for both counter-based streams (Philox4x64-10 and ARS-7).
#include "monte_carlo/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>
#include <vector>

using namespace granbath::monte_carlo;

namespace
{
  /// Pearson chi^2 of \p n draws over n_bins equiprobable bins of the CDF \p cdf.
  template <class Draw, class Cdf>
  double
  chi_square(Draw draw, Cdf cdf, const unsigned int n_bins, const long n)
  {
    std::vector<double> counts(n_bins, 0.0);
    for (long i = 0; i < n; ++i)
    {
      const double u = cdf(draw());
      counts[std::min<unsigned int>(n_bins - 1,
                                    static_cast<unsigned int>(u * n_bins))] += 1;
    }
    const double expected = static_cast<double>(n) / n_bins;
    double       x2       = 0.0;
    for (const double c : counts)
      x2 += (c - expected) * (c - expected) / expected;
    return x2;
  }

  // chi^2 with 99 degrees of freedom: 0.1% and 99.9% quantiles.
  constexpr double chi2_99_low  = 61.92;
  constexpr double chi2_99_high = 148.23;

  template <class Stream> class CounterStreamTest : public ::testing::Test
  {
  protected:
    void
    SetUp() override
    {
#if R123_USE_AES_NI
      if (std::is_same_v<Stream, ArsStream> && !cpu_has_aes_ni())
        GTEST_SKIP() << "this CPU has no AES-NI";
#endif
    }
  };
#if R123_USE_AES_NI
  using CounterStreams = ::testing::Types<PhiloxStream, ArsStream>;
#else
  using CounterStreams = ::testing::Types<PhiloxStream>;
#endif
  TYPED_TEST_SUITE(CounterStreamTest, CounterStreams);
} // namespace

TEST(PhiloxStream, KnownAnswerOfRandom123)
{
  // Random123 kat_vectors: philox4x64-10 with zero counter and key gives
  // 16554d9eca36314c db20fe9d672d0fdc d7e772cee186176b 7e68b68aec7ba23b.
  // Our stream keyed by (seed 0, walker 0) must start with exactly these words:
  // this pins the key/counter layout.
  PhiloxStream s(0, 0);
  EXPECT_EQ(s.next_bits(), 0x16554d9eca36314cULL);
  EXPECT_EQ(s.next_bits(), 0xdb20fe9d672d0fdcULL);
  EXPECT_EQ(s.next_bits(), 0xd7e772cee186176bULL);
  EXPECT_EQ(s.next_bits(), 0x7e68b68aec7ba23bULL);
  EXPECT_EQ(s.n_draws(), 4u);
}

TYPED_TEST(CounterStreamTest, StreamIsAFunctionOfSeedWalkerStreamAndPosition)
{
  TypeParam a(7, 3), b(7, 3), c(7, 4), d(8, 3), e(7, 3, 1);
  bool      differs_walker = false, differs_seed = false, differs_stream = false;
  for (int i = 0; i < 100; ++i)
  {
    const auto x = a.next_bits();
    EXPECT_EQ(x, b.next_bits());
    differs_walker |= (x != c.next_bits());
    differs_seed |= (x != d.next_bits());
    differs_stream |= (x != e.next_bits());
  }
  EXPECT_TRUE(differs_walker);
  EXPECT_TRUE(differs_seed);
  EXPECT_TRUE(differs_stream);
  EXPECT_EQ(a.n_draws(), 100u);
}

TEST(Ziggurat, ConstructionReproducesPublishedConstants)
{
  // Marsaglia & Tsang (2000), 256 layers: R = 3.6541528853610088 (normal) and
  // 7.69711747013104972 (exponential). The same construction gives the engine's
  // 512-layer tables.
  EXPECT_NEAR(ziggurat::normal_base_abscissa(256), 3.6541528853610088, 1e-12);
  EXPECT_NEAR(ziggurat::exponential_base_abscissa(256), 7.69711747013104972, 1e-12);
  const auto &n = ziggurat::tables();
  const auto &e = ziggurat::exponential_tables();
  EXPECT_EQ(n.tail_start, ziggurat::normal_base_abscissa(ziggurat::n_layers));
  EXPECT_EQ(e.tail_start, ziggurat::exponential_base_abscissa(ziggurat::n_layers));
}

TEST(Ziggurat, LayersHaveEqualAreas)
{
  // Every layer (x_i wide, from f(x_i) to f(x_{i+1}) high) and the base strip
  // (rectangle R f(R) plus the tail) has the same area V, the top layer closes at
  // f(0) = 1, and the tabulated densities and ratios are those of the abscissae.
  const auto check = [](const ziggurat::Tables &t,
                        double (*f)(double),
                        const double tail,
                        const double published_area_256)
  {
    const double R = t.tail_start, V = R * f(R) + tail;
    EXPECT_NEAR(t.x[0] * f(R), V, 1e-15 * V);
    for (unsigned int i = 1; i < ziggurat::n_layers; ++i)
    {
      EXPECT_LT(t.x[i + 1], t.x[i]);
      EXPECT_NEAR(t.x[i] * (f(t.x[i + 1]) - f(t.x[i])), V, 1e-9 * V) << i;
      EXPECT_EQ(t.f[i], f(t.x[i]));
      EXPECT_EQ(t.ratio[i], t.x[i + 1] / t.x[i]);
    }
    EXPECT_EQ(t.x[ziggurat::n_layers], 0.0);
    // Half the layers, twice the area (to the discretisation of the tail).
    EXPECT_NEAR(V, published_area_256 / 2, 0.02 * published_area_256);
  };
  const double Rn = ziggurat::tables().tail_start;
  const double Re = ziggurat::exponential_tables().tail_start;
  // Marsaglia & Tsang's 256-layer areas: 0.00492867323399 and 0.00394965982258.
  check(
      ziggurat::tables(),
      [](const double x) { return std::exp(-0.5 * x * x); },
      std::sqrt(M_PI / 2.0) * std::erfc(Rn / std::sqrt(2.0)),
      0.00492867323399);
  check(
      ziggurat::exponential_tables(),
      [](const double x) { return std::exp(-x); },
      std::exp(-Re),
      0.0039496598225815571993);
}

TYPED_TEST(CounterStreamTest, NormalDistribution)
{
  TypeParam    s(12345, 0);
  const long   n = 20000000;
  const double x2 =
      chi_square([&] { return s.normal(); },
                 [](const double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); },
                 100,
                 n);
  EXPECT_GT(x2, chi2_99_low);
  EXPECT_LT(x2, chi2_99_high);

  // Moments and tails (including the ziggurat's tail branch beyond R = 3.654).
  TypeParam    t(54321, 1);
  double       m1 = 0, m2 = 0, m4 = 0, beyond_R = 0, beyond_4 = 0;
  const double R = ziggurat::tables().tail_start;
  for (long i = 0; i < n; ++i)
  {
    const double z = t.normal(), z2 = z * z;
    m1 += z;
    m2 += z2;
    m4 += z2 * z2;
    beyond_R += std::abs(z) > R;
    beyond_4 += std::abs(z) > 4.0;
  }
  const double N = static_cast<double>(n);
  EXPECT_NEAR(m1 / N, 0.0, 4.0 / std::sqrt(N));
  EXPECT_NEAR(m2 / N, 1.0, 4.0 * std::sqrt(2.0 / N));
  EXPECT_NEAR(m4 / N, 3.0, 4.0 * std::sqrt(96.0 / N));
  const double p_R = std::erfc(R / std::sqrt(2.0)),
               p_4 = std::erfc(4.0 / std::sqrt(2.0));
  EXPECT_NEAR(beyond_R, N * p_R, 4.0 * std::sqrt(N * p_R));
  EXPECT_NEAR(beyond_4, N * p_4, 4.0 * std::sqrt(N * p_4));
}

TYPED_TEST(CounterStreamTest, ExponentialDistribution)
{
  TypeParam    s(777, 2);
  const long   n  = 20000000;
  const double x2 = chi_square([&] { return s.exponential(); },
                               [](const double x) { return -std::expm1(-x); },
                               100,
                               n);
  EXPECT_GT(x2, chi2_99_low);
  EXPECT_LT(x2, chi2_99_high);

  TypeParam    t(778, 2);
  double       m1 = 0, m2 = 0, beyond_R = 0, beyond_2R = 0;
  const double R = ziggurat::exponential_tables().tail_start;
  for (long i = 0; i < n; ++i)
  {
    const double x = t.exponential();
    m1 += x;
    m2 += x * x;
    beyond_R += x > R;
    beyond_2R += x > 1.5 * R; // reached only through the tail recursion
  }
  const double N = static_cast<double>(n);
  EXPECT_NEAR(m1 / N, 1.0, 4.0 / std::sqrt(N));
  EXPECT_NEAR(m2 / N, 2.0, 4.0 * std::sqrt(20.0 / N)); // Var(x^2) = 24 - 4
  const double p_R = std::exp(-R), p_2R = std::exp(-1.5 * R);
  EXPECT_NEAR(beyond_R, N * p_R, 4.0 * std::sqrt(N * p_R));
  EXPECT_NEAR(beyond_2R, N * p_2R, 4.0 * std::sqrt(N * p_2R) + 1.0);
}

TEST(MersenneStream, SameInterfaceSameDistributions)
{
  MersenneStream s(1, 2);
  const long     n = 2000000;
  const double   x2 =
      chi_square([&] { return s.normal(); },
                 [](const double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); },
                 100,
                 n);
  EXPECT_GT(x2, chi2_99_low);
  EXPECT_LT(x2, chi2_99_high);
  for (int i = 0; i < 1000; ++i)
  {
    const double u = s.uniform_positive();
    EXPECT_GT(u, 0.0);
    EXPECT_LE(u, 1.0);
  }
}

TEST(UnitInterval, MapsTheWholeWordRangeInsideTheInterval)
{
  // 52 random bits (12-63): 0 and all ones are the ends of the grid of 2^-52.
  EXPECT_EQ(to_unit_interval(0), 0.0);
  EXPECT_EQ(to_unit_interval(~0ull), 1.0 - 0x1.0p-52);
  EXPECT_EQ(to_unit_interval(0xFFFull), 0.0); // the low 12 bits do not count
  EXPECT_EQ(to_unit_interval(1ull << 12), 0x1.0p-52);
  EXPECT_EQ(to_unit_interval_positive(0), 1.0);
  EXPECT_EQ(to_unit_interval_positive(~0ull), 0x1.0p-52);
  EXPECT_EQ(to_symmetric_interval(0), -1.0);
  EXPECT_EQ(to_symmetric_interval(~0ull), 1.0 - 0x1.0p-51);
  EXPECT_EQ(to_symmetric_interval(1ull << 63), 0.0);
}

#if R123_USE_AES_NI
TEST(ArsBlocks, FourWalkersAtOnceGiveTheScalarBlocks)
{
  // The VAES path of the lock-step engine's refill must give, bit for bit, the
  // blocks of ArsBlocks::generate (Random123's ARS-7): walkers and first blocks
  // differ per lane, including 64-bit carries of the block counter.
  if (!cpu_has_vaes512())
    GTEST_SKIP() << "this CPU has no VAES/AVX-512F";
  const std::uint64_t       seed      = 0x0123456789abcdefull;
  const std::uint64_t       walker[4] = {0, 1, 977, ~0ull};
  const std::uint64_t       block[4]  = {0, 5, ~0ull - 3, 1ull << 40};
  constexpr unsigned int    n         = 8;
  alignas(64) std::uint64_t out[8 * n];
  ArsBlocks::generate_four_walkers<n>(seed, walker, block, 3, out);
  for (unsigned int k = 0; k < 4; ++k)
    for (unsigned int j = 0; j < n; ++j)
    {
      std::uint64_t expected[2];
      ArsBlocks::generate(seed, walker[k], block[k] + j, 3, expected);
      EXPECT_EQ(out[4 * (2 * j) + k], expected[0]) << k << ' ' << j;
      EXPECT_EQ(out[4 * (2 * j + 1) + k], expected[1]) << k << ' ' << j;
    }
}
#endif
