// Bath alone (no gas collisions): the intruder velocity is an Ornstein-Uhlenbeck
// process, M dV = -gamma_b V dt + sqrt(2 gamma_b T_b) dW, advanced by its exact
// transition. Everything is known: P(V) is the Maxwellian at T_b (a2 = 0),
// C(t) = (T_b/M) exp(-gamma_b t/M) at every lag, D_tr = T_b/gamma_b, the initial
// decay rate is gamma_b/M, and the histogram is the Gaussian density. This checks
// the estimators themselves (FFT autocorrelation and its normalisation, the D_tr
// integral with its end correction and fitted tail, the jackknife error, the
// histogram normalisation) on a case with an exact answer.
#include "monte_carlo/monte_carlo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace granbath;
using namespace granbath::monte_carlo;

TEST(MonteCarloBathOnly, OrnsteinUhlenbeckIsReproducedExactly)
{
  kernels::PhysicalParameters p;
  p.intruder_mass  = 10.0;
  const double tau = p.intruder_mass / p.bath_drag, T_b = p.bath_temperature;

  Settings s;
  s.n_walkers                    = 4000;
  s.seed                         = 31;
  s.n_threads                    = 2;
  s.burn_in_relaxation_times     = 0; // the initial condition is already stationary
  s.measurement_relaxation_times = 200;
  s.sample_interval              = 0.2 * tau;
  s.max_lag                      = 8 * tau;
  s.histogram_half_width         = 4 * std::sqrt(T_b / p.intruder_mass);
  s.n_histogram_bins             = 16;
  s.progress                     = false;
  const Result r                 = run_monte_carlo(p, true, false, s);

  const double D_exact = T_b / p.bath_drag;
  std::cout << "T_tr " << r.T_tr.value << " +- " << r.T_tr.error << ", a2 "
            << r.a2.value << " +- " << r.a2.error << ", D_tr " << r.D_tr.value << " +- "
            << r.D_tr.error << " (exact " << D_exact << ", cutoff "
            << r.D_tr_cutoff_time / tau << " tau, tail " << r.D_tr_tail
            << ", tail rate " << r.D_tr_tail_rate * tau << "/tau), energy balance "
            << r.energy_balance.value << " +- " << r.energy_balance.error << "\n";
  EXPECT_EQ(r.collisions, 0u);
  EXPECT_LT(std::abs(r.T_tr.value - T_b) / r.T_tr.error, 4.0);
  EXPECT_LT(std::abs(r.a2.value) / r.a2.error, 4.0);
  EXPECT_LT(std::abs(r.D_tr.value - D_exact) / r.D_tr.error, 4.0);
  EXPECT_LT(r.D_tr.error / D_exact, 0.01);
  EXPECT_LT(std::abs(r.energy_balance.value) / r.energy_balance.error, 4.0);
  EXPECT_NEAR(r.initial_decay_rate.value, p.bath_drag / p.intruder_mass, 1e-15);

  // C(t) at 0, 1, 2 and 4 relaxation times (neighbouring lags are strongly
  // correlated; these four are a handful of nearly independent checks).
  ASSERT_EQ(r.C.size(), 41u);
  for (const std::size_t l : {0, 5, 10, 20})
  {
    const double exact = T_b / p.intruder_mass * std::exp(-r.lag_time[l] / tau);
    EXPECT_LT(std::abs(r.C[l] - exact) / r.C_error[l], 4.0)
        << "lag " << r.lag_time[l] / tau << " tau: C " << r.C[l] << " +- "
        << r.C_error[l] << ", exact " << exact;
  }

  // Histogram against the bin averages of the Gaussian density. With 20 batches
  // each z is Student-t with 19 degrees of freedom, E z^2 = 19/17, and over the
  // ~120 well-filled bins the mean of z^2 has a standard deviation ~0.12: require
  // it within 4 of those of 19/17. A wrong normalisation or a transposed bin
  // index would put it far outside.
  const unsigned int n = r.n_histogram_bins;
  const double       L = r.histogram_half_width, width = 2 * L / n;
  const double       sd  = std::sqrt(T_b / p.intruder_mass);
  const auto         Phi = [&](double x)
  { return 0.5 * std::erfc(-x / (sd * std::sqrt(2.0))); };
  const double samples_per_batch =
      static_cast<double>(r.n_samples) * s.n_walkers / s.n_batches;
  double sum_z2 = 0;
  int    n_used = 0;
  for (unsigned int i = 0; i < n; ++i)
    for (unsigned int k = 0; k < n; ++k)
    {
      const double px = Phi(-L + (i + 1) * width) - Phi(-L + i * width);
      const double py = Phi(-L + (k + 1) * width) - Phi(-L + k * width);
      if (px * py * samples_per_batch < 50)
        continue; // too few counts for Gaussian batch means
      const double      exact = px * py / (width * width);
      const std::size_t c     = static_cast<std::size_t>(i) * n + k;
      const double      z     = (r.histogram[c] - exact) / r.histogram_error[c];
      sum_z2 += z * z;
      ++n_used;
    }
  const double mean_z2 = sum_z2 / n_used;
  const double var_t2  = 2.0 * 19 * 19 * 18 / (17.0 * 17.0 * 15.0);
  std::cout << "histogram: mean z^2 over " << n_used << " bins = " << mean_z2 << "\n";
  EXPECT_GT(n_used, 100);
  EXPECT_LT(std::abs(mean_z2 - 19.0 / 17.0), 4.0 * std::sqrt(var_t2 / n_used));
}
