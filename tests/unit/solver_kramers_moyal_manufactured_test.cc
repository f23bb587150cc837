// Manufactured solution for the Fokker-Planck assembler in the form every
// Kramers-Moyal effect uses (solver/effect.h): J = A P - B grad P with a
// velocity-dependent, anisotropic diffusion tensor with cross terms and a
// non-solenoidal drift, solved as the stationary problem 0 = -div J + s with
// s = div J[P_exact] (FokkerPlanckProblem::stationary_solution(source, mass)).
//
// Physics-free on purpose: scene M = T_b = gamma_b = 1 with only the bath makes
// the scaled units the physical ones (v_s = sqrt(T_ref/M) = 1, tau = M/Gamma = 1),
// and the operator is exactly the manufactured effect below (the constructor
// overload replaces the scene's effects). The source is built by forward-mode
// second-order differentiation (Jet) of the same closed forms, not by hand.
//
// What must hold: the L2 error of P converges at the optimal order p + 1 for
// Q_p, p = 1, 2, 3 (smooth data, diffusion-dominated: |A| h/|B| < 1 on every
// mesh used), observed between the two finest meshes within [p + 0.7, p + 1.4];
// for both unknowns (P itself, and h = P/G with the Gaussian weight, whose
// transform A - B grad ln w involves B's cross terms). A negative control shows
// the test would catch the form error v.grad P for div(v P): the source of the
// non-conservative form, A.grad P - div(B grad P), differs by (div A) P, and
// with it the error stalls (order < 0.5, finest error > 100 x the right one).
#include <app/scene.h>
#include <solver/effect.h>
#include <solver/fokker_planck.h>

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace
{
  using namespace granbath;

  /// Value, gradient and Hessian of a function of (x, y).
  struct Jet
  {
    double                               v = 0;
    std::array<double, 2>                g{{0, 0}};
    std::array<std::array<double, 2>, 2> H{{{{0, 0}}, {{0, 0}}}};
  };

  Jet
  variable(const double x, const unsigned int i)
  {
    Jet j;
    j.v    = x;
    j.g[i] = 1;
    return j;
  }
  Jet
  constant(const double c)
  {
    Jet j;
    j.v = c;
    return j;
  }
  Jet
  operator+(Jet a, const Jet &b)
  {
    a.v += b.v;
    for (unsigned int i = 0; i < 2; ++i)
    {
      a.g[i] += b.g[i];
      for (unsigned int k = 0; k < 2; ++k)
        a.H[i][k] += b.H[i][k];
    }
    return a;
  }
  Jet
  operator*(const double c, Jet a)
  {
    a.v *= c;
    for (unsigned int i = 0; i < 2; ++i)
    {
      a.g[i] *= c;
      for (unsigned int k = 0; k < 2; ++k)
        a.H[i][k] *= c;
    }
    return a;
  }
  Jet
  operator+(const Jet &a, const double c)
  {
    return a + constant(c);
  }
  Jet
  operator*(const Jet &a, const Jet &b)
  {
    Jet r;
    r.v = a.v * b.v;
    for (unsigned int i = 0; i < 2; ++i)
    {
      r.g[i] = a.v * b.g[i] + b.v * a.g[i];
      for (unsigned int k = 0; k < 2; ++k)
        r.H[i][k] =
            a.v * b.H[i][k] + b.v * a.H[i][k] + a.g[i] * b.g[k] + b.g[i] * a.g[k];
    }
    return r;
  }
  /// f(a) with f(a.v) = f0, f' = f1, f'' = f2 (chain rule).
  Jet
  compose(const Jet &a, const double f0, const double f1, const double f2)
  {
    Jet r;
    r.v = f0;
    for (unsigned int i = 0; i < 2; ++i)
    {
      r.g[i] = f1 * a.g[i];
      for (unsigned int k = 0; k < 2; ++k)
        r.H[i][k] = f1 * a.H[i][k] + f2 * a.g[i] * a.g[k];
    }
    return r;
  }
  Jet
  exp(const Jet &a)
  {
    const double e = std::exp(a.v);
    return compose(a, e, e, e);
  }
  Jet
  sin(const Jet &a)
  {
    return compose(a, std::sin(a.v), std::cos(a.v), -std::sin(a.v));
  }
  Jet
  cos(const Jet &a)
  {
    return compose(a, std::cos(a.v), -std::sin(a.v), -std::cos(a.v));
  }

  // The manufactured data.
  Jet
  exact_density(const Jet &x, const Jet &y)
  {
    const Jet Q = (1 / 1.6) * ((x + (-0.3)) * (x + (-0.3))) +
                  (1 / 2.4) * ((y + 0.2) * (y + 0.2)) + 0.1 * (x * y);
    return (0.3 * (sin(x) * cos(0.7 * y)) + 1.0) * exp((-1.0) * Q);
  }
  /// Non-solenoidal: div A = -(1 + 0.2 y^2) - 0.8 + 0.2 x.
  std::array<Jet, 2>
  drift(const Jet &x, const Jet &y)
  {
    return {{(-1.0) * ((0.2 * (y * y) + 1.0) * x) + 0.5 * sin(y),
             (-0.8) * y + 0.3 * x + 0.2 * (x * y)}};
  }
  /// Symmetric positive definite (b11 >= 1, b22 >= 0.8, |b12| <= 0.4), with
  /// velocity-dependent anisotropy and cross terms.
  std::array<std::array<Jet, 2>, 2>
  diffusion(const Jet &x, const Jet &y)
  {
    const Jet b12 = 0.4 * sin(0.5 * (x + y));
    return {{{{0.25 * (x * x) + 0.1 * (y * y) + 1.0, b12}},
             {{b12, 0.1 * (x * x) + 0.2 * (y * y) + 0.8}}}};
  }

  /// s = div J[P] with J = A P - B grad P (conservative), or, for the
  /// negative control, the non-conservative A.grad P - div(B grad P).
  double
  source(const double vx, const double vy, const bool conservative)
  {
    const Jet  x = variable(vx, 0), y = variable(vy, 1);
    const Jet  P = exact_density(x, y);
    const auto A = drift(x, y);
    const auto B = diffusion(x, y);
    double     s = 0;
    for (unsigned int i = 0; i < 2; ++i)
    {
      s += A[i].v * P.g[i] + (conservative ? A[i].g[i] * P.v : 0.0);
      for (unsigned int j = 0; j < 2; ++j)
        s -= B[i][j].g[i] * P.g[j] + B[i][j].v * P.H[i][j];
    }
    return s;
  }

  class ManufacturedEffect : public Effect<2>
  {
  public:
    std::string
    name() const override
    {
      return "manufactured";
    }
    std::string
    summary() const override
    {
      return "manufactured drift and anisotropic diffusion (test)";
    }
    EffectProperties
    properties() const override
    {
      EffectProperties p;
      p.has_fluxes = true;
      return p;
    }
    double
    energy_rate(const Vec2 &) const override
    {
      return 0;
    }
    void
    add_flux_coefficients(const std::vector<Vec2> &velocities,
                          FluxCoefficients<2>     &c) const override
    {
      for (std::size_t q = 0; q < velocities.size(); ++q)
      {
        const Jet  x = constant(velocities[q][0]), y = constant(velocities[q][1]);
        const auto A = drift(x, y);
        const auto B = diffusion(x, y);
        for (unsigned int i = 0; i < 2; ++i)
        {
          c.drift[q][i] += A[i].v;
          for (unsigned int j = 0; j < 2; ++j)
            c.diffusion[q][i][j] += B[i][j].v;
        }
      }
    }
  };

  constexpr double half_width = 9; // P ~ 1e-14 of its peak at the boundary

  /// int P_exact over the square (Gauss-Legendre, 5 points on 90 panels per axis).
  double
  exact_mass()
  {
    static const double x5[5] = {-0.9061798459386640,
                                 -0.5384693101056831,
                                 0.0,
                                 0.5384693101056831,
                                 0.9061798459386640};
    static const double w5[5] = {0.2369268850561891,
                                 0.4786286704993665,
                                 0.5688888888888889,
                                 0.4786286704993665,
                                 0.2369268850561891};
    const unsigned int  n     = 90;
    const double        h     = 2 * half_width / n;
    double              m     = 0;
    for (unsigned int a = 0; a < n; ++a)
      for (unsigned int i = 0; i < 5; ++i)
        for (unsigned int b = 0; b < n; ++b)
          for (unsigned int j = 0; j < 5; ++j)
          {
            const double x = -half_width + (a + 0.5 + 0.5 * x5[i]) * h;
            const double y = -half_width + (b + 0.5 + 0.5 * x5[j]) * h;
            m += w5[i] * w5[j] * h * h / 4 * exact_density(constant(x), constant(y)).v;
          }
    return m;
  }

  /// Relative L2 error of the FE solution on a uniform mesh.
  double
  l2_error(const unsigned int degree,
           const double       cells_per_unit,
           const std::string &unknown,
           const bool         conservative_source)
  {
    dealii::ParameterHandler prm;
    declare_scene_parameters(prm);
    prm.parse_input_from_string(
        "set Task = stationary\n"
        "subsection Physics\n  set Intruder mass = 1\n  set Bath temperature = 1\n"
        "  set Bath drag = 1\nend\n"
        "subsection Effects\n  set Bath = true\n  set Gas model = none\nend\n"
        "subsection Mesh\n  set Domain half width = 9\n  set Core half width = 9\n"
        "  set Cells per thermal speed = " +
        std::to_string(cells_per_unit) +
        "\nend\n"
        "subsection Discretization\n  set Element degree = " +
        std::to_string(degree) + "\n  set Unknown = " + unknown + "\nend\n");
    const Scene                             scene = parse_scene(prm);
    std::vector<std::unique_ptr<Effect<2>>> effects;
    effects.push_back(std::make_unique<ManufacturedEffect>());
    FokkerPlanckProblem<2> problem(scene, std::move(effects));
    EXPECT_DOUBLE_EQ(problem.units().velocity, 1.0);
    EXPECT_DOUBLE_EQ(problem.units().time, 1.0);
    static const double mass = exact_mass();
    const auto          h =
        problem.stationary_solution([conservative_source](const dealii::Point<2> &v)
                                    { return source(v[0], v[1], conservative_source); },
                                    mass);
    const auto exact = [](const dealii::Point<2> &v)
    { return exact_density(constant(v[0]), constant(v[1])).v; };
    const double error = problem.l2_distance(h, exact);
    const double norm  = problem.l2_distance(dealii::Vector<double>(h.size()), exact);
    return error / norm;
  }

  struct Case
  {
    unsigned int        degree;
    std::vector<double> cells;
  };
} // namespace

TEST(KramersMoyalManufactured,
     OptimalL2OrderWithAnisotropicDiffusionAndCompressibleDrift)
{
  for (const std::string unknown : {"density", "gaussian-ratio"})
    for (const Case &c : {Case{1, {2, 4, 8}}, Case{2, {1, 2, 4}}, Case{3, {1, 2, 4}}})
    {
      if (unknown == "gaussian-ratio" && c.degree == 3)
        continue; // the transform is degree independent; Q1 and Q2 cover it
      std::vector<double> e;
      for (const double n : c.cells)
        e.push_back(l2_error(c.degree, n, unknown, true));
      for (unsigned int i = 0; i < e.size(); ++i)
        std::printf(
            "%s Q%u, %g cells per unit: relative L2 error %.3e%s\n",
            unknown.c_str(),
            c.degree,
            c.cells[i],
            e[i],
            i == 0 ? ""
                   : (" (order " + std::to_string(std::log2(e[i - 1] / e[i])) + ")")
                         .c_str());
      const double order = std::log2(e[e.size() - 2] / e.back());
      EXPECT_GT(order, c.degree + 0.7) << unknown << " Q" << c.degree;
      EXPECT_LT(order, c.degree + 1.4) << unknown << " Q" << c.degree;
    }
}

TEST(KramersMoyalManufactured, CatchesTheNonConservativeFormError)
{
  // Source of the wrong (non-conservative) operator: if the assembler used
  // A.grad P instead of div(A P), this is what would reproduce P; with the
  // correct assembler it must not.
  const double right        = l2_error(2, 4, "density", true);
  const double wrong_coarse = l2_error(2, 2, "density", false);
  const double wrong_fine   = l2_error(2, 4, "density", false);
  const double order        = std::log2(wrong_coarse / wrong_fine);
  std::printf(
      "Q2, non-conservative source: relative L2 error %.3e -> %.3e (order %.2f); "
      "conservative: %.3e\n",
      wrong_coarse,
      wrong_fine,
      order,
      right);
  EXPECT_GT(wrong_fine, 100 * right);
  EXPECT_LT(order, 0.5);
}
