// The Monte Carlo's jump sampler and the collision kernel are the same physics:
// at a fixed intruder velocity V, the jumps dV accepted by
// CollisionSampler::try_collision (the function the walkers call) are
// distributed with density W(V -> V + D)/r(V), W from kernels::CollisionKernel<2>
// and r from kernels::KramersMoyalCoefficients<2> (W's zeroth moment, tested in
// kernels_collision_kernel_test.cc).
//
// Method: N = 1e6 accepted jumps per case (a fixed seed each) are
// histogrammed on a polar grid in jump coordinates a = |D|/(k sigma) in
// [0, |c|/sigma + 4.5) (20 bins) times the angle (16 bins); the expected count of
// each bin is N/r times the integral of W q dq dtheta over it (Gauss-Legendre
// 10 x 10 per bin). Bins expecting fewer than 20 jumps, and everything beyond the
// grid, form one merged bin (enlarged by the smallest bins until it expects 20).
// Pearson's chi^2 over the bins has (bins - 1) degrees of freedom (N is fixed);
// the test requires a p-value above 1e-4.
//
// Negative control (its own test case, on the same samples): the expected counts
// from a kernel with k 1% too large must be rejected by the same criterion, so
// the comparison cannot silently lose its power. A 1% scale change in the jump
// length adds about N (0.01)^2 I ~ 400 to chi^2 (I ~ 4, the Fisher information of
// a Rayleigh-like scale) against 190-290 degrees of freedom. Measured with the
// seeds below: nominal chi^2/dof 0.91 to 1.16 (p = 0.064 to 0.81); with k 1% off
// chi^2/dof 2.6 to 4.9 (p <= 2.5e-40) in every case (numbers printed by the
// tests). Local experiments, not committed: a sampler with sigma 1% too large
// gives p <= 1e-22, and sin(theta) = 0.99 (2U - 1) instead of 2U - 1 gives
// chi^2/dof >= 10.
//
// Cases: M = 2 (k = 0.6) and M = 25 (k = 0.069), |c| = 0.5 and 2 gas thermal
// speeds sigma = sqrt(T_g/m) (the kernel's own scale: at 2 sigma it is clearly
// anisotropic), c not along an axis, u = 0, the tight bound B = |c|; plus a
// loose bound B = |c| + sigma (any B >= |c| is exact) and c = 0 (every candidate
// is accepted).
#include <monte_carlo/collision.h>

#include <kernels/collision_kernel.h>
#include <kernels/gas.h>
#include <kernels/kramers_moyal.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <gsl/gsl_integration.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <numeric>
#include <vector>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  constexpr unsigned int n_radial  = 20;
  constexpr unsigned int n_angular = 16;
  constexpr long         n_jumps   = 1000000;
  constexpr double       min_count = 20.0;
  constexpr double       p_min     = 1e-4;

  struct Case
  {
    double        M;
    double        c_over_sigma;
    double        extra_bound; ///< B - |c| in units of sigma
    std::uint64_t seed;
  };

  const std::vector<Case> cases{{2.0, 0.5, 0.0, 11},
                                {2.0, 2.0, 0.0, 12},
                                {25.0, 0.5, 0.0, 13},
                                {25.0, 2.0, 0.0, 14},
                                {2.0, 2.0, 1.0, 15},
                                {25.0, 0.0, 0.0, 16}};

  kernels::PhysicalParameters
  parameters(const double M)
  {
    kernels::PhysicalParameters p; // the paper's setting otherwise (alpha = 0.8)
    p.intruder_mass = M;
    return p;
  }

  /// Gauss-Legendre nodes and weights on [-1, 1] (GSL's tables).
  struct GaussLegendre
  {
    explicit GaussLegendre(const unsigned int n) : x(n), w(n)
    {
      gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(n);
      for (unsigned int i = 0; i < n; ++i)
        gsl_integration_glfixed_point(-1.0, 1.0, i, &x[i], &w[i], t);
      gsl_integration_glfixed_table_free(t);
    }
    std::vector<double> x, w;
  };

  /// The polar grid: a = |D|/(k sigma) in [0, a_max), angle in [0, 2 pi); bin
  /// index radial * n_angular + angular, and n_radial * n_angular for beyond.
  struct Grid
  {
    double k, sigma, a_max;

    unsigned int
    bin(const Vec2 &D) const
    {
      const double a = std::hypot(D[0], D[1]) / (k * sigma);
      if (!(a < a_max))
        return n_radial * n_angular;
      double theta = std::atan2(D[1], D[0]);
      if (theta < 0)
        theta += 2 * M_PI;
      const unsigned int i = std::min(n_radial - 1, unsigned(a / a_max * n_radial));
      const unsigned int j =
          std::min(n_angular - 1, unsigned(theta / (2 * M_PI) * n_angular));
      return i * n_angular + j;
    }
  };

  /// N/r times the integral of W q dq dtheta over each grid bin; the last entry
  /// is N minus their sum (everything beyond the grid).
  std::vector<double>
  expected_counts(const kernels::CollisionKernel<2> &W,
                  const Vec2                        &V,
                  const double                       r,
                  const Grid                        &grid,
                  const unsigned int                 n_gauss = 10)
  {
    const GaussLegendre gl(n_gauss);
    std::vector<double> e(n_radial * n_angular + 1, 0.0);
    const double        hq = grid.a_max / n_radial * grid.k * grid.sigma;
    const double        ht = 2 * M_PI / n_angular;
    for (unsigned int i = 0; i < n_radial; ++i)
      for (unsigned int j = 0; j < n_angular; ++j)
      {
        double sum = 0;
        for (unsigned int g = 0; g < gl.x.size(); ++g)
          for (unsigned int h = 0; h < gl.x.size(); ++h)
          {
            const double q     = hq * (i + 0.5 * (1 + gl.x[g]));
            const double theta = ht * (j + 0.5 * (1 + gl.x[h]));
            sum += 0.25 * hq * ht * gl.w[g] * gl.w[h] * q *
                   W.rate_density(V, {{q * std::cos(theta), q * std::sin(theta)}});
          }
        e[i * n_angular + j] = n_jumps * sum / r;
      }
    e.back() = n_jumps - std::accumulate(e.begin(), e.end() - 1, 0.0);
    return e;
  }

  struct ChiSquared
  {
    double       value;
    unsigned int dof;
    double       p_value;
    double       beyond_expected; ///< expected count beyond the grid
  };

  /// Pearson's chi^2 with bins expecting < min_count merged into the beyond-grid
  /// bin (then grown by the smallest bins until it expects min_count).
  ChiSquared
  chi_squared(const std::vector<long> &observed, const std::vector<double> &expected)
  {
    const unsigned int        n = expected.size();
    std::vector<unsigned int> order(n - 1);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(),
              order.end(),
              [&](unsigned int a, unsigned int b)
              { return expected[a] < expected[b]; });
    double       merged_e = expected.back();
    double       merged_o = observed.back();
    unsigned int next     = 0;
    while (next < order.size() &&
           (expected[order[next]] < min_count || merged_e < min_count))
    {
      merged_e += expected[order[next]];
      merged_o += observed[order[next]];
      ++next;
    }
    double chi2 = (merged_o - merged_e) * (merged_o - merged_e) / merged_e;
    for (unsigned int b = next; b < order.size(); ++b)
    {
      const double d = observed[order[b]] - expected[order[b]];
      chi2 += d * d / expected[order[b]];
    }
    const unsigned int n_bins = order.size() - next + 1;
    const boost::math::chi_squared_distribution<double> dist(n_bins - 1);
    return {chi2,
            n_bins - 1,
            boost::math::cdf(boost::math::complement(dist, chi2)),
            expected.back()};
  }

  struct Sample
  {
    kernels::PhysicalParameters p;
    kernels::GasState           gas;
    Vec2                        V;
    Grid                        grid;
    double                      r;
    std::vector<long>           observed;
  };

  /// n_jumps accepted jumps of the engine's sampler at V, histogrammed.
  Sample
  sample(const Case &c)
  {
    Sample s;
    s.p   = parameters(c.M);
    s.gas = kernels::gas_state(s.p);
    const CollisionSampler<2> sampler(s.p, s.gas);
    const double              sigma = sampler.sigma, angle = 0.7;
    s.V    = {{c.c_over_sigma * sigma * std::cos(angle),
               c.c_over_sigma * sigma * std::sin(angle)}}; // u = 0: V = c
    s.grid = {kernels::jump_factor(s.p), sigma, c.c_over_sigma + 4.5};
    s.r    = kernels::KramersMoyalCoefficients<2>(s.p, s.gas).collision_rate(s.V);
    s.observed.assign(n_radial * n_angular + 1, 0);
    const double B = std::hypot(s.V[0], s.V[1]) + c.extra_bound * sigma;
    PhiloxStream rng(c.seed, 0);
    for (long accepted = 0; accepted < n_jumps;)
    {
      Vec2 dV;
      if (!sampler.try_collision(s.V, B, rng, dV))
        continue;
      ++s.observed[s.grid.bin(dV)];
      ++accepted;
    }
    return s;
  }

  /// The samples of every case, drawn once for both tests.
  const std::vector<Sample> &
  samples()
  {
    static const std::vector<Sample> all = []
    {
      std::vector<Sample> v;
      for (const Case &c : cases)
        v.push_back(sample(c));
      return v;
    }();
    return all;
  }
} // namespace

TEST(JumpDistribution, SamplerMatchesCollisionKernel)
{
  for (unsigned int n = 0; n < cases.size(); ++n)
  {
    const Sample                     &s = samples()[n];
    const kernels::CollisionKernel<2> W(s.p, s.gas);
    const auto                        e = expected_counts(W, s.V, s.r, s.grid);
    // The bin quadrature is converged: 16 x 16 points change no bin by 1e-10.
    const auto e_fine = expected_counts(W, s.V, s.r, s.grid, 16);
    double     change = 0;
    for (unsigned int b = 0; b + 1 < e.size(); ++b)
      change = std::max(change, std::abs(e_fine[b] - e[b]) / e_fine[b]);
    EXPECT_LT(change, 1e-10);
    // The kernel's mass beyond the grid (a > |c|/sigma + 4.5) is a Gaussian tail,
    // at most reach_tail_bound(4.5) ~ 6e-5 of r: the bin integrals must leave
    // exactly that (a check of the bin quadrature and of W's normalisation).
    EXPECT_GT(e.back(), -1e-6);
    EXPECT_LT(e.back(), n_jumps * kernels::CollisionKernel<2>::reach_tail_bound(4.5));
    const auto chi2 = chi_squared(s.observed, e);
    std::cout << std::setprecision(4) << "M = " << cases[n].M
              << ", |c| = " << cases[n].c_over_sigma
              << " sigma, B - |c| = " << cases[n].extra_bound
              << " sigma: chi^2 = " << chi2.value << " for " << chi2.dof
              << " dof (chi^2/dof " << chi2.value / chi2.dof << ", p = " << chi2.p_value
              << "; expected beyond the grid " << chi2.beyond_expected << ")\n";
    EXPECT_GT(chi2.p_value, p_min)
        << "M = " << cases[n].M << ", |c|/sigma = " << cases[n].c_over_sigma;
  }
}

TEST(JumpDistribution, WrongJumpFactorIsRejected)
{
  // Negative control: expected counts from a kernel whose k is 1% too large
  // (through M, which enters nothing else), against the same samples.
  for (unsigned int n = 0; n < cases.size(); ++n)
  {
    const Sample &s       = samples()[n];
    auto          p_wrong = s.p;
    p_wrong.intruder_mass = (s.p.intruder_mass + s.p.gas_mass) / 1.01 - s.p.gas_mass;
    const kernels::CollisionKernel<2> W_wrong(p_wrong, s.gas);
    ASSERT_NEAR(W_wrong.jump_factor() / kernels::jump_factor(s.p), 1.01, 1e-14);
    const auto chi2 =
        chi_squared(s.observed, expected_counts(W_wrong, s.V, s.r, s.grid));
    std::cout << std::setprecision(4) << "k off by 1%, M = " << cases[n].M
              << ", |c| = " << cases[n].c_over_sigma
              << " sigma, B - |c| = " << cases[n].extra_bound
              << " sigma: chi^2 = " << chi2.value << " for " << chi2.dof
              << " dof (chi^2/dof " << chi2.value / chi2.dof << ", p = " << chi2.p_value
              << ")\n";
    EXPECT_LT(chi2.p_value, p_min)
        << "M = " << cases[n].M << ", |c|/sigma = " << cases[n].c_over_sigma;
  }
}
