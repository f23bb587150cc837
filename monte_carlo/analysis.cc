// Estimators of the Monte Carlo and their error bars.
//
// Every estimator is a function of a BatchSums. The value reported is the
// estimator applied to the pooled sums of all batches; its error is the standard
// deviation of the same estimator applied to each batch alone, divided by
// sqrt(n_batches) (batches are disjoint sets of independent walkers, so their
// estimates are independent). D_tr, whose tail fit is too noisy for a single batch,
// takes its error from a jackknife over the batches instead.

#include "batch_sums.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace granbath::monte_carlo::internal
{
  void
  BatchSums::add(const BatchSums &o, const double sign)
  {
    n_walkers += sign * o.n_walkers;
    n_samples += sign * o.n_samples;
    time += sign * o.time;
    for (unsigned int i = 0; i < 3; ++i)
    {
      s1[i] += sign * o.s1[i];
      s3[i] += sign * o.s3[i];
    }
    for (unsigned int i = 0; i < 6; ++i)
      s2[i] += sign * o.s2[i];
    s4 += sign * o.s4;
    v_dot_D1 += sign * o.v_dot_D1;
    trace_D2 += sign * o.trace_D2;
    rate += sign * o.rate;
    measured_collisions += sign * o.measured_collisions;
    jump_squared += sign * o.jump_squared;
    if (sign > 0)
    {
      collisions += o.collisions;
      candidates += o.candidates;
      cap_events += o.cap_events;
      violations += o.violations;
    }
    // A walker's own sums carry no histogram or correlation: sizes follow o.
    for (std::size_t i = 0; i < o.histogram.size(); ++i)
      histogram[i] += sign * o.histogram[i];
    outside += sign * o.outside;
    for (std::size_t i = 0; i < o.correlation.size(); ++i)
      correlation[i] += sign * o.correlation[i];
  }

  namespace
  {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();

    struct PointEstimates
    {
      double              T_tr, a2, mean[3], collision_rate, kernel_rate;
      double              jump_squared, jump_balance, rate_balance, decay_rate, energy;
      std::vector<double> C;
    };

    PointEstimates
    evaluate(const BatchSums &s, const AnalysisContext &ctx)
    {
      PointEstimates     e{};
      const unsigned int d = ctx.dimension;
      const double       n = s.n_samples;
      const double       mean[3]{s.s1[0] / n, s.s1[1] / n, d == 3 ? s.s1[2] / n : 0.0};
      // Centre on the sample mean only when the stationary mean is not zero by
      // symmetry; otherwise use the exact mean 0 (no estimation noise).
      double mu[3]{0.0, 0.0, 0.0};
      if (ctx.centred)
        for (unsigned int i = 0; i < d; ++i)
          mu[i] = mean[i];
      // The x and y terms in the 2D order, then the z terms in 3D.
      const double vxx = s.s2[0] / n, vxy = s.s2[1] / n, vyy = s.s2[2] / n;
      const double vxz = s.s2[3] / n, vyz = s.s2[4] / n, vzz = s.s2[5] / n;
      const double v2vx = s.s3[0] / n, v2vy = s.s3[1] / n, v2vz = s.s3[2] / n;
      double       mu2         = mu[0] * mu[0] + mu[1] * mu[1];
      double       v2          = vxx + vyy; // <|V|^2>
      double       mu_dot_mean = mu[0] * mean[0] + mu[1] * mean[1];
      double       mu_dot_v2v  = mu[0] * v2vx + mu[1] * v2vy; // mu.<|V|^2 V>
      double       muVVmu =
          mu[0] * mu[0] * vxx + 2.0 * mu[0] * mu[1] * vxy + mu[1] * mu[1] * vyy;
      if (d == 3)
      {
        mu2 += mu[2] * mu[2];
        v2 += vzz;
        mu_dot_mean += mu[2] * mean[2];
        mu_dot_v2v += mu[2] * v2vz;
        muVVmu +=
            2.0 * mu[0] * mu[2] * vxz + 2.0 * mu[1] * mu[2] * vyz + mu[2] * mu[2] * vzz;
      }
      const double v4 = s.s4 / n; // <|V|^4>
      // Central moments from raw ones (exact algebra, mu = 0 when not centred).
      const double dv2 = v2 - 2.0 * mu_dot_mean + mu2;
      const double dv4 = v4 - 4.0 * mu_dot_v2v + 4.0 * muVVmu + 2.0 * mu2 * v2 -
                         4.0 * mu2 * mu_dot_mean + mu2 * mu2;

      const double dd = static_cast<double>(d);
      e.T_tr          = ctx.intruder_mass * dv2 / dd;
      e.a2            = dv4 / ((1.0 + 2.0 / dd) * dv2 * dv2) - 1.0;
      for (unsigned int i = 0; i < 3; ++i)
        e.mean[i] = mean[i];
      e.collision_rate = s.measured_collisions / s.time;
      e.jump_squared =
          s.measured_collisions > 0 ? s.jump_squared / s.measured_collisions : nan;
      if (ctx.have_jump_moments)
      {
        const double vd1 = s.v_dot_D1 / n, trd2 = s.trace_D2 / n;
        const double a = ctx.bath_rate;
        e.kernel_rate  = s.rate / n;
        e.rate_balance = e.collision_rate - e.kernel_rate;
        e.jump_balance = s.jump_squared / s.time - 2.0 * trd2;
        e.decay_rate   = (a * v2 - vd1) / dv2;
        e.energy       = 2.0 * vd1 + 2.0 * trd2 - 2.0 * a * v2 +
                   2.0 * dd * a * ctx.bath_temperature / ctx.intruder_mass;
      }
      else
        e.kernel_rate = e.jump_balance = e.rate_balance = e.decay_rate = e.energy = nan;

      e.C.resize(ctx.n_lags + 1);
      const double N = static_cast<double>(ctx.n_samples_per_walker);
      for (unsigned int l = 0; l <= ctx.n_lags; ++l)
        e.C[l] = s.correlation[l] / (dd * s.n_walkers * (N - l)) - mu2 / dd;
      return e;
    }

    double
    batch_error(const std::vector<double> &values)
    {
      const double nb   = static_cast<double>(values.size());
      double       mean = 0.0;
      for (const double v : values)
        mean += v;
      mean /= nb;
      double ss = 0.0;
      for (const double v : values)
        ss += (v - mean) * (v - mean);
      return std::sqrt(ss / (nb - 1.0) / nb);
    }

    double
    jackknife_error(const std::vector<double> &leave_one_out)
    {
      const double nb   = static_cast<double>(leave_one_out.size());
      double       mean = 0.0;
      for (const double v : leave_one_out)
        mean += v;
      mean /= nb;
      double ss = 0.0;
      for (const double v : leave_one_out)
        ss += (v - mean) * (v - mean);
      return std::sqrt((nb - 1.0) / nb * ss);
    }

    /// The data-dependent choices of the D_tr integral, made once on the pooled
    /// data and then kept fixed for the jackknife.
    struct IntegralPlan
    {
      unsigned int        cutoff;        ///< last lag of the trapezoid
      unsigned int        fit_begin;     ///< first lag of the tail fit
      std::vector<double> fit_weight_sd; ///< C's error on the fit lags
    };

    IntegralPlan
    plan_integral(const std::vector<double> &C,
                  const std::vector<double> &C_error,
                  const AnalysisContext     &ctx)
    {
      IntegralPlan       plan{};
      const unsigned int n_lags = ctx.n_lags;
      unsigned int       l_max =
          std::min<unsigned int>(n_lags,
                                 static_cast<unsigned int>(std::floor(
                                     ctx.cutoff_time / ctx.sample_interval + 1e-9)));
      l_max       = std::max(l_max, std::min(2u, n_lags));
      plan.cutoff = l_max;
      for (unsigned int l = 1; l <= l_max; ++l)
        if (C[l] < 3.0 * C_error[l])
        {
          plan.cutoff = l;
          break;
        }
      plan.cutoff = std::max(plan.cutoff, std::min(2u, n_lags));
      // Tail fit on the last decade above the cutoff, at least three points.
      const double reference = std::max(C[plan.cutoff], 3.0 * C_error[plan.cutoff]);
      unsigned int begin     = plan.cutoff;
      while (begin > 0 && C[begin - 1] <= 10.0 * reference)
        --begin;
      plan.fit_begin = std::min(begin, plan.cutoff >= 2 ? plan.cutoff - 2 : 0u);
      plan.fit_weight_sd.assign(C_error.begin() + plan.fit_begin,
                                C_error.begin() + plan.cutoff + 1);
      return plan;
    }

    struct IntegralValue
    {
      double D, tail, tail_rate;
    };

    /// Trapezoid of C on [0, t_c] with the Euler-Maclaurin end correction (C is
    /// smooth on [0, inf); C'(0+) = -rho C(0) with rho the exact initial decay rate)
    /// plus the fitted exponential tail A exp(-lambda t) beyond t_c.
    IntegralValue
    integrate(const std::vector<double> &C,
              const double               rho,
              const IntegralPlan        &plan,
              const double               h)
    {
      IntegralValue v{nan, 0.0, nan};
      if (C.size() < 3)
        return v;
      const unsigned int lc   = plan.cutoff;
      double             trap = 0.5 * (C[0] + C[lc]);
      for (unsigned int l = 1; l < lc; ++l)
        trap += C[l];
      trap *= h;

      // Weighted least squares of ln C against t over the fit window.
      double sw = 0, st = 0, sy = 0, stt = 0, sty = 0;
      int    n_points = 0;
      for (unsigned int l = plan.fit_begin; l <= lc; ++l)
      {
        const double sd = plan.fit_weight_sd[l - plan.fit_begin];
        if (!(C[l] > 0.0) || !(sd > 0.0))
          continue;
        const double w = (C[l] / sd) * (C[l] / sd);
        const double t = l * h, y = std::log(C[l]);
        sw += w;
        st += w * t;
        sy += w * y;
        stt += w * t * t;
        sty += w * t * y;
        ++n_points;
      }
      double C_fit_end = 0.0, slope_end = 0.0;
      if (n_points >= 2)
      {
        const double det    = sw * stt - st * st;
        const double slope  = (sw * sty - st * sy) / det;
        const double lnA    = (sy - slope * st) / sw;
        const double lambda = -slope;
        if (lambda > 0.0 && std::isfinite(lambda))
        {
          C_fit_end   = std::exp(lnA - lambda * lc * h);
          v.tail      = C_fit_end / lambda;
          v.tail_rate = lambda;
          slope_end   = -lambda * C_fit_end;
        }
      }
      const double slope_start = std::isfinite(rho)
                                     ? -rho * C[0]
                                     : (-3.0 * C[0] + 4.0 * C[1] - C[2]) / (2.0 * h);
      const double correction  = -h * h / 12.0 * (slope_end - slope_start);
      v.D                      = trap + correction + v.tail;
      return v;
    }
  } // namespace

  void
  analyse(const std::vector<BatchSums> &batches,
          const AnalysisContext        &ctx,
          Result                       &result)
  {
    const std::size_t nb = batches.size();
    BatchSums         total(0, ctx.n_lags);
    total.histogram.assign(batches.front().histogram.size(), 0.0);
    for (const auto &b : batches)
      total.add(b);

    const PointEstimates        full = evaluate(total, ctx);
    std::vector<PointEstimates> each;
    each.reserve(nb);
    for (const auto &b : batches)
      each.push_back(evaluate(b, ctx));

    const auto scalar = [&](const double full_value, double PointEstimates::*member)
    {
      std::vector<double> v(nb);
      for (std::size_t i = 0; i < nb; ++i)
        v[i] = each[i].*member;
      return Estimate{full_value, batch_error(v)};
    };
    result.T_tr = scalar(full.T_tr, &PointEstimates::T_tr);
    result.a2   = scalar(full.a2, &PointEstimates::a2);
    result.collision_rate =
        scalar(full.collision_rate, &PointEstimates::collision_rate);
    result.kernel_collision_rate =
        scalar(full.kernel_rate, &PointEstimates::kernel_rate);
    result.collision_rate_balance =
        scalar(full.rate_balance, &PointEstimates::rate_balance);
    result.jump_squared = scalar(full.jump_squared, &PointEstimates::jump_squared);
    result.jump_variance_balance =
        scalar(full.jump_balance, &PointEstimates::jump_balance);
    result.initial_decay_rate = scalar(full.decay_rate, &PointEstimates::decay_rate);
    result.energy_balance     = scalar(full.energy, &PointEstimates::energy);
    for (unsigned int d = 0; d < ctx.dimension; ++d)
    {
      std::vector<double> v(nb);
      for (std::size_t i = 0; i < nb; ++i)
        v[i] = each[i].mean[d];
      result.mean_velocity[d] = Estimate{full.mean[d], batch_error(v)};
    }

    // C(t) and its per-lag error.
    result.lag_time.resize(ctx.n_lags + 1);
    result.C = full.C;
    result.C_error.resize(ctx.n_lags + 1);
    for (unsigned int l = 0; l <= ctx.n_lags; ++l)
    {
      std::vector<double> v(nb);
      for (std::size_t i = 0; i < nb; ++i)
        v[i] = each[i].C[l];
      result.lag_time[l] = l * ctx.sample_interval;
      result.C_error[l]  = batch_error(v);
    }

    // D_tr with a jackknife over batches (plan fixed from the pooled data).
    const IntegralPlan  plan = plan_integral(result.C, result.C_error, ctx);
    const IntegralValue D =
        integrate(full.C, full.decay_rate, plan, ctx.sample_interval);
    std::vector<double> leave_one_out(nb);
    for (std::size_t i = 0; i < nb; ++i)
    {
      BatchSums rest = total;
      rest.add(batches[i], -1.0);
      const PointEstimates e = evaluate(rest, ctx);
      leave_one_out[i] = integrate(e.C, e.decay_rate, plan, ctx.sample_interval).D;
    }
    result.D_tr             = Estimate{D.D, jackknife_error(leave_one_out)};
    result.D_tr_cutoff_time = plan.cutoff * ctx.sample_interval;
    result.D_tr_tail        = D.tail;
    result.D_tr_tail_rate   = D.tail_rate;

    // Histogram as a density.
    const std::size_t n_cells = total.histogram.size();
    const double width = 2.0 * result.histogram_half_width / result.n_histogram_bins;
    const double area  = width * width;
    result.histogram.resize(n_cells);
    result.histogram_error.resize(n_cells);
    std::vector<double> v(nb);
    for (std::size_t c = 0; c < n_cells; ++c)
    {
      for (std::size_t i = 0; i < nb; ++i)
        v[i] = batches[i].histogram[c] / (batches[i].n_samples * area);
      result.histogram[c]       = total.histogram[c] / (total.n_samples * area);
      result.histogram_error[c] = batch_error(v);
    }
    result.histogram_outside_fraction = total.outside / total.n_samples;

    result.collisions       = total.collisions;
    result.candidates       = total.candidates;
    result.cap_events       = total.cap_events;
    result.bound_violations = total.violations;
  }
} // namespace granbath::monte_carlo::internal
