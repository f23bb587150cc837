#pragma once
// A pure jump process with a closed-form solution, to test the nonlocal
// operator path of the FE solver (docs/architecture.md): a BGK-like
// relaxation at the constant rate nu to a fixed Gaussian G_0 of temperature
// T_0 and mean u_0 (mass M),
//   \f$ \partial_t P = \nu\, G_0(V) \int P\, dV' - \nu P(V) \f$,
// i.e. W(V' -> V) = nu G_0(V): a gain integral (one separable term: target
// G_0, source nu) and a loss rate nu, no flux at all. For unit mass
//   \f$ P(t) = G_0 + (P(0) - G_0)\, e^{-\nu t} \f$,
// so the stationary state is G_0 (T_tr = T_0, a2 = 0, <V> = u_0), and about
// it the connected velocity autocorrelation is exactly
// \f$ C(t) = (T_0/M)\, e^{-\nu t} \f$ (the gain of a zero-mass function
// vanishes): decay rate nu, \f$ D_{tr} = T_0/(M\nu) \f$.
// It is a solver test, not a model of the paper's physics (registry role
// 'test'): Task = compare skips it. Everything lives in this one file.
#include <solver/effect.h>

#include <deal.II/base/parameter_handler.h>

#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace granbath::effects
{
  template <int dim> class RelaxationTest : public Effect<dim>, private GainTerm<dim>
  {
  public:
    static constexpr const char *description =
        "BGK-like relaxation at a fixed rate to a fixed Gaussian (a pure jump "
        "process with a closed-form solution; Effects/Relaxation test)";

    RelaxationTest(const EffectContext &context,
                   const double         rate,
                   const double         temperature,
                   const Vec<dim>      &mean)
        : nu(rate), T0(temperature), u0(mean), M(context.physics.intruder_mass)
    {
    }

    static void
    declare_parameters(dealii::ParameterHandler &prm)
    {
      // Positive: the smallest normal double as the pattern's lower bound, so
      // that 0 fails at parse time, before anything is written.
      const double positive = std::numeric_limits<double>::min();
      prm.declare_entry("Rate",
                        "1",
                        dealii::Patterns::Double(positive),
                        "nu, the rate of the jumps (1/time), > 0.");
      prm.declare_entry("Temperature",
                        "1",
                        dealii::Patterns::Double(positive),
                        "T_0 of the target Gaussian (energy units), > 0.");
      prm.declare_entry(
          "Mean velocity",
          "0, 0",
          dealii::Patterns::List(dealii::Patterns::Double(), dim, dim, ","),
          "u_0, the mean of the target Gaussian (velocity units).");
    }

    static std::unique_ptr<Effect<dim>>
    create(const EffectContext &context, dealii::ParameterHandler &prm)
    {
      // Positive by the patterns (declare_parameters).
      const double rate        = prm.get_double("Rate");
      const double temperature = prm.get_double("Temperature");
      const auto parts = dealii::Utilities::split_string_list(prm.get("Mean velocity"));
      Vec<dim>   mean;
      for (unsigned int i = 0; i < dim; ++i)
        mean[i] = dealii::Utilities::string_to_double(parts[i]);
      return std::make_unique<RelaxationTest>(context, rate, temperature, mean);
    }

    std::string
    name() const override
    {
      return "relaxation-test";
    }

    std::string
    summary() const override
    {
      std::ostringstream s;
      s << "relaxation-test (jump kernel nu G_0): nu = " << nu << ", T_0 = " << T0
        << ", u_0 = (";
      for (unsigned int i = 0; i < dim; ++i)
        s << (i > 0 ? ", " : "") << u0[i];
      s << ")";
      return s.str();
    }

    EffectProperties
    properties() const override
    {
      EffectProperties p;
      p.has_loss = true;
      p.has_gain = true;
      p.covered  = {CoveredGaussian{{u0.begin(), u0.end()}, T0}};
      return p;
    }

    double
    energy_rate(const Vec<dim> &V) const override
    {
      // int |V'|^2 L[delta_V] dV' = nu (<|V'|^2>_{G_0} - |V|^2).
      double u2 = 0, v2 = 0;
      for (unsigned int i = 0; i < dim; ++i)
      {
        u2 += u0[i] * u0[i];
        v2 += V[i] * V[i];
      }
      return nu * (dim * T0 / M + u2 - v2);
    }

    void
    add_loss_rate(const std::vector<Vec<dim>> &velocities,
                  std::vector<double>         &rates) const override
    {
      for (std::size_t q = 0; q < velocities.size(); ++q)
        rates[q] += nu;
    }

    std::vector<const GainTerm<dim> *>
    gain_terms() const override
    {
      return {this};
    }

  private:
    double
    target(const Vec<dim> &V) const override
    {
      double c2 = 0;
      for (unsigned int i = 0; i < dim; ++i)
        c2 += (V[i] - u0[i]) * (V[i] - u0[i]);
      return std::pow(M / (2 * M_PI * T0), dim / 2.0) * std::exp(-M * c2 / (2 * T0));
    }

    double
    source(const Vec<dim> &) const override
    {
      return nu;
    }

    double   nu, T0;
    Vec<dim> u0;
    double   M;
  };
} // namespace granbath::effects
