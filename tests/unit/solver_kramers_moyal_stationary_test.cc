// Stationary states of the exact-coefficient Kramers-Moyal (KM-2) gas operator
// on the FE solver (solver/effects/kramers_moyal_gas.h), against references that
// do not go through the FE code:
//  - the radial zero-flux solution: for u = 0 the operator (gas + bath) is
//    isotropic and the stationary flux vanishes identically, so
//    d ln P/dc = (D1_r (1 + 3k/2) - (gamma_b/M) c)/(D_par + gamma_b T_b/M^2)
//    ((div D2)_r = -(3k/2) D1_r, kernels/kramers_moyal.h), integrated here by
//    Gauss-Legendre quadrature over the same square domain as the FE mesh;
//  - the large-mass expansion of docs/physics.md ("Large mass"), worked out to
//    O(eps^2) for T_tr and a2 (docs/effect_kramers_moyal.md);
//  - the force balance of the exact drag for u != 0 at M -> infinity;
//  - the energy balance of docs/physics.md, and its flux-form twin int 2 V.J.
// Every FE number printed here is quoted in docs/effect_kramers_moyal.md.
#include <app/run.h>
#include <app/scene.h>
#include <kernels/kramers_moyal.h>
#include <kernels/langevin.h>
#include <solver/fokker_planck.h>

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <tuple>

namespace
{
  using namespace granbath;

  /// The paper's Fig. 1 physics (docs/physics.md example) with a kramers-moyal gas.
  std::string
  scene_text(const double       M,
             const std::string &extra_physics  = "",
             const std::string &mesh           = "",
             const std::string &model          = "kramers-moyal",
             const std::string &discretization = "")
  {
    return "set Task = stationary\n"
           "subsection Physics\n"
           "  set Gas particle mass = 1\n  set Gas particle radius = 0.01\n"
           "  set Intruder radius = 0.01\n  set Restitution coefficient = 0.8\n"
           "  set Packing fraction = 0.00785\n  set Bath temperature = 1\n"
           "  set Bath drag = 0.1\n  set Intruder mass = " +
           std::to_string(M) + "\n" + extra_physics +
           "end\n"
           "subsection Effects\n  set Bath = true\n  set Gas model = " +
           model +
           "\nend\n"
           "subsection Mesh\n" +
           mesh +
           "end\n"
           "subsection Discretization\n" +
           discretization +
           "end\n"
           "subsection Output\n  set Progress = false\nend\n";
  }

  /// A parsed scene with the handler it points into.
  struct OwnedScene
  {
    std::unique_ptr<dealii::ParameterHandler> prm;
    Scene                                     scene;
  };

  OwnedScene
  make_scene(const std::string &text)
  {
    OwnedScene s;
    s.prm = std::make_unique<dealii::ParameterHandler>();
    declare_scene_parameters(*s.prm);
    s.prm->parse_input_from_string(text);
    s.scene = parse_scene(*s.prm);
    return s;
  }

  struct Moments
  {
    double T_tr;
    double a2;
  };

  /// Radial zero-flux stationary state of KM-2 gas + bath (u = 0), integrated
  /// over the square |V_x|, |V_y| <= half_width (physical; infinity = whole plane).
  Moments
  radial_reference(const kernels::PhysicalParameters &p, const double half_width)
  {
    const auto                                 gas = kernels::gas_state(p);
    const kernels::KramersMoyalCoefficients<2> km(p, gas);
    const double M = p.intruder_mass, gb = p.bath_drag, Tb = p.bath_temperature;
    const double k = km.jump_factor();
    const auto   g = [&](const double c)
    {
      return (km.drift_radial(c) * (1 + 1.5 * k) - gb / M * c) /
             (km.diffusion_parallel(c) + gb * Tb / (M * M));
    };
    // Angular share of the circle of radius c inside the square.
    const double R        = half_width;
    const auto   fraction = [R](const double c)
    {
      if (c <= R)
        return 1.0;
      if (c >= R * std::sqrt(2.0))
        return 0.0;
      return 1.0 - 4.0 / M_PI * std::acos(R / c);
    };
    // Intervals uniform in t = ln(1 + c/c0), plus breakpoints at R and R sqrt 2
    // where the angular share has kinks.
    const double        c0    = std::sqrt(gas.T_g / p.gas_mass) / 10;
    const double        c_max = std::isfinite(R) ? R * std::sqrt(2.0) : 1e6 * c0;
    std::vector<double> edges;
    const unsigned int  n = 6000;
    for (unsigned int i = 0; i <= n; ++i)
      edges.push_back(c0 * std::expm1(std::log1p(c_max / c0) * i / n));
    if (std::isfinite(R))
      edges.push_back(R);
    std::sort(edges.begin(), edges.end());

    static const double x4[4] = {-0.8611363115940526,
                                 -0.3399810435848563,
                                 0.3399810435848563,
                                 0.8611363115940526};
    static const double w4[4] = {
        0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
    const auto integrate_g = [&](const double a, const double b)
    {
      double s = 0;
      for (unsigned int j = 0; j < 4; ++j)
        s += w4[j] * g(0.5 * (a + b) + 0.5 * (b - a) * x4[j]);
      return 0.5 * (b - a) * s;
    };
    double log_P = 0, m0 = 0, m2 = 0, m4 = 0;
    for (std::size_t i = 0; i + 1 < edges.size(); ++i)
    {
      const double a = edges[i], b = edges[i + 1];
      if (b <= a)
        continue;
      for (unsigned int j = 0; j < 4; ++j)
      {
        const double c = 0.5 * (a + b) + 0.5 * (b - a) * x4[j];
        const double P = std::exp(log_P + integrate_g(a, c));
        const double w = 0.5 * (b - a) * w4[j] * c * P * fraction(c);
        m0 += w;
        m2 += w * c * c;
        m4 += w * c * c * c * c;
      }
      log_P += integrate_g(a, b);
    }
    if (!std::isfinite(R))
    {
      // Beyond c_max: the power law c^-p (p from the local slope) carries on.
      const double p_loc = -c_max * g(c_max);
      const double P     = std::exp(log_P);
      m0 += std::pow(c_max, 2) * P / (p_loc - 2);
      m2 += std::pow(c_max, 4) * P / (p_loc - 4);
      m4 += std::pow(c_max, 6) * P / (p_loc - 6);
    }
    return {M * m2 / (2 * m0), m4 * m0 / (2 * m2 * m2) - 1};
  }

  struct Solved
  {
    Diagnostics d;
    double      half_width; ///< physical
    double      assembly_s;
  };

  Solved
  solve(const std::string &text)
  {
    auto                   s = make_scene(text);
    FokkerPlanckProblem<2> problem(s.scene);
    const auto             h = problem.stationary_solution();
    return {problem.diagnostics(h, 0.0),
            problem.domain_half_width() * problem.units().velocity,
            problem.assembly_time_s()};
  }

  kernels::PhysicalParameters
  paper_physics(const double M, const double alpha = 0.8)
  {
    kernels::PhysicalParameters p;
    p.intruder_mass = M;
    p.restitution   = alpha;
    return p;
  }
} // namespace

// u = 0: the FE stationary state is the radial zero-flux solution, whose
// moments over the FE's own square domain are computed here by quadrature. The
// FE error at the default resolution (Q4, 1 cell per thermal speed in the core,
// grading 1.3) is set by the core and was measured by refinement (2 cells per
// thermal speed, or Q6; docs/effect_kramers_moyal.md): largest at M = 2,
// alpha = 1 (T_tr 1.0e-6, a2 5.6e-6 relative; 1.5e-8 and 4e-7 at M = 5), so
// the tolerances are 3e-6 and 3e-5.
// At alpha = 1 the master equation's stationary state is the Maxwellian at T_b
// for every M; the truncated operator's is not, and at M = 2 and 5 the gap is
// far above the FE error: that is the first measured sign of truncation.
//
// The same for each unknown: the density, and the profile ratio (the
// default: h = P/w, w the zero-flux profile tabulated from the effect's flux
// coefficients, solver/fokker_planck.cc), whose h is nearly constant, so that
// the FE error is the tabulation's: measured 1e-9 to 4e-9 relative in T_tr
// and a2 (the density's 1e-6 and 5e-5 above), tolerance 3e-8. The profile
// is built from the FE effect's coefficients and the reference from the
// kernels', so a wrong flux coefficient fails either way.
TEST(KramersMoyalStationary, MatchesRadialZeroFluxSolution)
{
  for (const auto &[unknown, tol_T, tol_a2] :
       std::vector<std::tuple<std::string, double, double>>{
           {"profile-ratio", 3e-8, 3e-8}, {"density", 3e-6, 3e-5}})
    for (const auto &[M, alpha] : std::vector<std::pair<double, double>>{
             {2, 0.8}, {5, 0.8}, {100, 0.8}, {2, 1.0}, {5, 1.0}})
    {
      const Solved fe = solve(
          scene_text(M,
                     "  set Restitution coefficient = " + std::to_string(alpha) + "\n",
                     "",
                     "kramers-moyal",
                     "  set Unknown = " + unknown + "\n"));
      const Moments ref = radial_reference(paper_physics(M, alpha), fe.half_width);
      std::printf(
          "%s, M = %g, alpha = %g, half width %.4g: FE T_tr = %.10f (ref %.10f, "
          "rel %.2e), a2 = %.8f (ref %.8f, rel %.2e), L1 to Langevin "
          "Gaussian %.4f\n",
          unknown.c_str(),
          M,
          alpha,
          fe.half_width,
          fe.d.T_tr,
          ref.T_tr,
          fe.d.T_tr / ref.T_tr - 1,
          fe.d.a2,
          ref.a2,
          fe.d.a2 / ref.a2 - 1,
          fe.d.L1_stationary);
      EXPECT_NEAR(fe.d.T_tr / ref.T_tr, 1.0, tol_T) << unknown;
      EXPECT_NEAR(fe.d.a2 / ref.a2, 1.0, tol_a2) << unknown;
      EXPECT_NEAR(fe.d.mean_velocity[0], 0.0, 1e-10);
      if (alpha == 1.0 && M <= 5)
      {
        // Maxwellian at T_b: T_tr = 1, a2 = 0. Measured: -13.1% (M = 2), -3.3% (M = 5).
        std::printf("  alpha = 1, M = %g: T_tr/T_b - 1 = %.4e, a2 = %.4f, "
                    "||P - Maxwellian(T_b)||_1 = %.4f\n",
                    M,
                    fe.d.T_tr - 1,
                    fe.d.a2,
                    fe.d.L1_stationary);
        EXPECT_LT(fe.d.T_tr, 0.99);
        EXPECT_GT(fe.d.a2, 0.1);
      }
    }
}

// The automatic domain (Effects/Kramers-Moyal/Domain tail tolerance = 1e-5 of
// the fourth moment) must give T_tr and a2 of the whole plane: the truncation
// changes <|c|^4> by <= 1e-5 relative, i.e. a2 by <= (1 + a2) 1e-5, plus the
// FE error (the tolerances above). At M = 2 the tail c^-7.92 needs |V| ~ 1300
// thermal speeds; a Gaussian-sized domain (8 thermal speeds) misses 25% of a2
// and the run must say so.
TEST(KramersMoyalStationary, AutomaticDomainIsConvergedAndSmallDomainWarns)
{
  for (const double M : {2.0, 5.0})
  {
    const Solved  fe  = solve(scene_text(M));
    const Moments ref = radial_reference(paper_physics(M), INFINITY);
    std::printf("M = %g: automatic half width %.4g (physical), T_tr = %.10f "
                "(whole plane %.10f), a2 = %.8f (whole plane %.8f), boundary shell: "
                "P %.2e, <c^4> share %.2e\n",
                M,
                fe.half_width,
                fe.d.T_tr,
                ref.T_tr,
                fe.d.a2,
                ref.a2,
                fe.d.boundary_probability,
                fe.d.boundary_fourth_moment_share);
    EXPECT_NEAR(fe.d.T_tr / ref.T_tr, 1.0, 3e-6);
    EXPECT_NEAR(fe.d.a2, ref.a2, (1 + ref.a2) * 1e-5 + 3e-5 * ref.a2);
    EXPECT_LT(fe.d.boundary_fourth_moment_share, 3e-4);
  }

  // Same physics, the Langevin-sized domain set by the user: an error that
  // names the domain and leaves no output (docs/stability.md), and with
  // Accept truncated domain a warning.
  auto s = make_scene(
      scene_text(2, "", "  set Domain half width = 8\n  set Core half width = 5\n"));
  const auto dir = std::filesystem::temp_directory_path() / "granbath_km_small_domain";
  std::filesystem::remove_all(dir);
  RunOptions options;
  options.output_directory = dir.string();
  options.quiet            = true;
  bool refused             = false;
  try
  {
    run_scene(s.scene, options);
  }
  catch (const std::exception &e)
  {
    refused = user_message(e).find("Mesh/Domain half width = 8 is too small") !=
              std::string::npos;
  }
  EXPECT_TRUE(refused);
  EXPECT_FALSE(std::filesystem::exists(dir));
  s.scene.mesh.accept_truncated_domain = true;
  const auto summary                   = run_scene(s.scene, options);
  std::printf("M = 2 on |v| <= 8: a2 = %.4f, boundary shell <c^4> share %.3e, "
              "warnings: %zu\n",
              summary["a2"].get<double>(),
              summary["boundary_fourth_moment_share"].get<double>(),
              summary["warnings"].size());
  bool warned = false;
  for (const auto &w : summary["warnings"])
    warned = warned || w.get<std::string>().find("outer 20%") != std::string::npos;
  EXPECT_TRUE(warned);
  std::filesystem::remove_all(dir);
}

// Large M: the operator tends to the Langevin one, and from docs/physics.md's
// O(eps^2) coefficients the zero-flux slope is -(M c/T_L)[1 + eps^2 (a0 + a1 q^2)],
// q^2 = M c^2/T_g, with
//   a0 = (gamma_g/Gamma)(3(1+alpha)/2 - 1) + 2 gamma_g T_g'/N,
//   a1 = (gamma_g/Gamma)/8 - (9/8) gamma_g T_g'/N,   N = gamma_b T_b + gamma_g T_g',
// hence T_tr/T_L - 1 = -eps^2 (a0 + 4b) and a2 = -2 b eps^2, b = a1 T_L/T_g
// (docs/effect_kramers_moyal.md). For the paper's parameters a0 + 4b nearly
// cancels (c1 = -(a0 + 4b) = +0.0120) while the O(eps^4) term does not
// (~ -0.74 eps^4), so the raw relative error only reaches its eps^2 regime
// (local slope -1) at M ~ 1e3 and changes sign between M = 25 and 100. What is
// checked over M = 25, 100, 400, 1600: (i) the error minus the predicted eps^2
// term falls with slope -2 (within 0.1) between every pair of successive
// masses, i.e. the error is c1 eps^2 + O(eps^4) with the predicted c1;
// (ii) M (T_tr/T_L - 1) converges like a + b/M (successive differences shrink
// by 4 per factor 4 in M, within 15%) and its Richardson limit from M = 400,
// 1600 is c1 to 1% (the neglected term, c/M^2 with |c| < 100 by (i), moves it
// by < 0.2%); (iii) the same Richardson limit of M a2 is -2b to 1%. The FE
// error (~1e-9 relative at these masses) is far below the smallest remainder
// (3e-7 at M = 1600).
TEST(KramersMoyalStationary, LargeMassApproachesLangevinLikeEpsSquared)
{
  const auto   p0  = paper_physics(100);
  const auto   gas = kernels::gas_state(p0);
  const auto   th  = kernels::langevin_theory(p0, gas, true, true);
  const double N   = th.gamma_b * p0.bath_temperature + th.gamma_g * th.T_g_prime;
  const double a0  = th.gamma_g / th.Gamma * (1.5 * (1 + p0.restitution) - 1) +
                    2 * th.gamma_g * th.T_g_prime / N;
  const double a1 = th.gamma_g / th.Gamma / 8 - 9.0 / 8 * th.gamma_g * th.T_g_prime / N;
  const double b  = a1 * th.T_tr / gas.T_g;
  const double predicted_T  = -(a0 + 4 * b); // coefficient of eps^2 = m/M
  const double predicted_a2 = -2 * b;

  const std::vector<double> masses = {25, 100, 400, 1600};
  std::vector<double>       scaled_T, scaled_a2, error;
  for (const double M : masses)
  {
    const Solved fe = solve(scene_text(M));
    error.push_back(fe.d.T_tr / th.T_tr - 1);
    scaled_T.push_back(M * error.back());
    scaled_a2.push_back(M * fe.d.a2);
    std::printf("M = %5g: T_tr = %.10f, T_tr/T_L - 1 = %+.4e, M (T_tr/T_L - 1) = "
                "%+.5f, M a2 = %.5f\n",
                M,
                fe.d.T_tr,
                error.back(),
                scaled_T.back(),
                scaled_a2.back());
  }
  for (unsigned int i = 0; i + 2 < masses.size(); ++i)
  {
    const double ratio =
        (scaled_T[i + 1] - scaled_T[i]) / (scaled_T[i + 2] - scaled_T[i + 1]);
    std::printf(
        "difference ratio of M (T_tr/T_L - 1) at M = %g..%g: %.3f (4 for a + b/M)\n",
        masses[i],
        masses[i + 2],
        ratio);
    EXPECT_NEAR(ratio, 4.0, 0.6);
  }
  for (unsigned int i = 0; i + 1 < masses.size(); ++i)
  {
    const double raw_slope = std::log(std::abs(error[i + 1] / error[i])) /
                             std::log(masses[i + 1] / masses[i]);
    const double r0 = error[i] - predicted_T / masses[i];
    const double r1 = error[i + 1] - predicted_T / masses[i + 1];
    const double remainder_slope =
        std::log(std::abs(r1 / r0)) / std::log(masses[i + 1] / masses[i]);
    std::printf("M = %g..%g: slope of |T_tr/T_L - 1| %+.3f; of the remainder after the "
                "predicted eps^2 term (%+.3e -> %+.3e) %+.3f (theory -2)\n",
                masses[i],
                masses[i + 1],
                raw_slope,
                r0,
                r1,
                remainder_slope);
    EXPECT_NEAR(remainder_slope, -2.0, 0.1);
  }
  const double limit_T  = (4 * scaled_T[3] - scaled_T[2]) / 3;
  const double limit_a2 = (4 * scaled_a2[3] - scaled_a2[2]) / 3;
  std::printf(
      "eps^2 coefficient of T_tr/T_L - 1: Richardson %.5f, predicted %.5f; of a2: "
      "%.5f, predicted %.5f\n",
      limit_T,
      predicted_T,
      limit_a2,
      predicted_a2);
  EXPECT_NEAR(limit_T / predicted_T, 1.0, 0.01);
  EXPECT_NEAR(limit_a2 / predicted_a2, 1.0, 0.01);
}

// Gas drift u != 0. Langevin: the stationary mean is gamma_g u/Gamma exactly;
// with the density unknown the FE finds it itself, and since v is a test
// function of Q_p the first-moment equation holds to round-off (tolerance 1e-9
// relative). Kramers-Moyal: the bath makes the intruder slip by
// c* = (gamma_b/Gamma) u against the gas, and the exact drag is
// -gamma_g c (1 + y/2 + O(y^2)), y = m |c|^2/(4 T_g), so at M -> infinity the
// mean is gamma_g u/Gamma (1 + delta_inf), delta_inf = (gamma_b/Gamma) y*/2
// (7.3e-6 here); at finite M the fluctuations add O(1/M). Checked: the
// deviation minus delta_inf shrinks by 4 per factor 4 in M (within 10%), and at
// M = 1600 the kramers-moyal mean agrees with gamma_g u/Gamma to 2e-5.
TEST(KramersMoyalStationary, GasDriftMeanVelocity)
{
  const std::string u = "  set Gas mean velocity = 0.3, -0.2\n";
  {
    const Solved fe =
        solve(scene_text(100, u, "", "langevin", "  set Unknown = density\n"));
    const auto p         = paper_physics(100);
    auto       pu        = p;
    pu.gas_mean_velocity = {{0.3, -0.2}};
    const auto th = kernels::langevin_theory(pu, kernels::gas_state(pu), true, true);
    std::printf("langevin (density unknown), M = 100: mean = (%.12f, %.12f), "
                "gamma_g u/Gamma = (%.12f, %.12f)\n",
                fe.d.mean_velocity[0],
                fe.d.mean_velocity[1],
                th.mean_velocity[0],
                th.mean_velocity[1]);
    for (unsigned int i = 0; i < 2; ++i)
      EXPECT_NEAR(fe.d.mean_velocity[i] / th.mean_velocity[i], 1.0, 1e-9);
  }

  auto pu                = paper_physics(100);
  pu.gas_mean_velocity   = {{0.3, -0.2}};
  const auto   gas       = kernels::gas_state(pu);
  const auto   th        = kernels::langevin_theory(pu, gas, true, true);
  const double slip2     = std::pow(th.gamma_b / th.Gamma, 2) * (0.3 * 0.3 + 0.2 * 0.2);
  const double y_star    = pu.gas_mass * slip2 / (4 * gas.T_g);
  const double delta_inf = th.gamma_b / th.Gamma * y_star / 2;

  std::vector<double> excess;
  for (const double M : {100.0, 400.0, 1600.0})
  {
    const Solved fe = solve(scene_text(M, u));
    const double dx = fe.d.mean_velocity[0] / th.mean_velocity[0] - 1;
    const double dy = fe.d.mean_velocity[1] / th.mean_velocity[1] - 1;
    std::printf("kramers-moyal, M = %5g: mean/(gamma_g u/Gamma) - 1 = (%+.4e, %+.4e), "
                "minus delta_inf = %.3e: %+.4e; T_tr/T_L - 1 = %+.3e\n",
                M,
                dx,
                dy,
                delta_inf,
                dx - delta_inf,
                fe.d.T_tr / th.T_tr - 1);
    EXPECT_NEAR(dx, dy, 1e-8); // the mean is parallel to u
    excess.push_back(dx - delta_inf);
    if (M == 1600)
    {
      EXPECT_LT(std::abs(dx), 2e-5);
    }
  }
  EXPECT_NEAR(excess[0] / excess[1], 4.0, 0.4);
  EXPECT_NEAR(excess[1] / excess[2], 4.0, 0.4);
}

// Energy balance 2<V.D1> + 2<tr D2> - 2(gamma_b/M)<|V|^2> + 2 d gamma_b T_b/M^2 = 0
// on the FE stationary state (M = 5, |v| <= 64, where the energy flux through
// the boundary is below 1e-9 of the terms). For Q_p, p >= 2, |v|^2 is a test
// function, so Galerkin makes int grad|v|^2 . J_h = 0 exactly and the balance
// holds up to that boundary flux and the quadrature (measured ~1e-9 relative,
// flat under refinement): tolerance 1e-7. For Q1 it is a genuine
// discretisation error and must converge at order 2 (h^2 of the linear
// interpolant of |v|^2): observed order within 0.3 of 2. The quantity is not
// trivially zero: for the Gaussian initial condition (T = 2, hotter than the
// stationary 0.45) it must equal int 2 V.J dV, computed here by radial
// quadrature of the flux form (the other side of the integration by parts),
// to the L2-projection error (1e-6 relative).
TEST(KramersMoyalStationary, EnergyBalance)
{
  const std::string domain =
      "  set Domain half width = 64\n  set Core half width = 5\n";
  // The density unknown: with the profile ratio (the default) the FE state
  // is the zero-flux profile times a nearly constant h, and its Q1 balance
  // sits at the floor of the profile's tabulation from 2 cells on.
  const auto run = [&](const unsigned int degree,
                       const unsigned int cells,
                       const std::string &unknown = "density")
  {
    const Solved fe = solve(scene_text(
        5,
        "",
        domain + "  set Cells per thermal speed = " + std::to_string(cells) + "\n",
        "kramers-moyal",
        "  set Element degree = " + std::to_string(degree) +
            "\n  set Unknown = " + unknown + "\n"));
    return fe.d.energy_balance / fe.d.energy_scale;
  };
  std::vector<double> q1;
  for (const unsigned int cells : {1u, 2u, 4u, 8u})
  {
    q1.push_back(run(1, cells));
    std::printf("Q1, %u cells per thermal speed: energy balance / scale = %+.3e\n",
                cells,
                q1.back());
  }
  const double order = std::log(std::abs(q1[2] / q1[3])) / std::log(2.0);
  std::printf("Q1 observed order of the energy balance: %.3f\n", order);
  EXPECT_NEAR(order, 2.0, 0.3);
  for (const std::string unknown : {"density", "profile-ratio"})
    for (const unsigned int degree : {2u, 4u})
      for (const unsigned int cells : {1u, 2u})
      {
        const double r = run(degree, cells, unknown);
        std::printf("%s, Q%u, %u cells per thermal speed: energy balance / scale = "
                    "%+.3e\n",
                    unknown.c_str(),
                    degree,
                    cells,
                    r);
        EXPECT_LT(std::abs(r), 1e-7);
      }

  // Non-stationary: the projected initial Gaussian (T = 2, Initial condition
  // default) against the flux-form integral 2 pi int_0^inf 2 c J_r(c) c dc.
  auto s = make_scene(scene_text(5, "", domain).replace(0, 22, "set Task = evolve\n"));
  FokkerPlanckProblem<2> problem(s.scene);
  const Diagnostics      d  = problem.diagnostics(problem.initial_condition(), 0.0);
  const auto             p  = paper_physics(5);
  const auto             gs = kernels::gas_state(p);
  const kernels::KramersMoyalCoefficients<2> km(p, gs);
  const double M = 5, T0 = 2, gb = p.bath_drag, Tb = p.bath_temperature,
               k = km.jump_factor(), theta = T0 / M;
  double             rate  = 0;
  const unsigned int n     = 200000;
  const double       c_max = 20 * std::sqrt(theta), dc = c_max / n;
  for (unsigned int i = 0; i < n; ++i)
  {
    const double c  = (i + 0.5) * dc;
    const double P  = std::exp(-c * c / (2 * theta)) / (2 * M_PI * theta);
    const double Jr = (km.drift_radial(c) * (1 + 1.5 * k) - gb / M * c) * P +
                      (km.diffusion_parallel(c) + gb * Tb / (M * M)) * (c / theta) * P;
    rate += 2 * M_PI * c * 2 * c * Jr * dc;
  }
  std::printf(
      "Gaussian T = 2 at M = 5: FE energy rate %.10e, flux-form quadrature %.10e "
      "(relative to the scale of the terms: %.3e)\n",
      d.energy_balance,
      rate,
      d.energy_balance / d.energy_scale);
  EXPECT_NEAR(d.energy_balance / rate, 1.0, 1e-6);
  EXPECT_GT(std::abs(d.energy_balance / d.energy_scale), 0.1);
}

// Tails (docs/theory.md 'Kramers-Moyal tails'): the zero-flux radial slope
// tends to c d ln P/dc = -p + A/c + B/c^2 + O(c^-3), p = 5/(2k) + 15/4,
// A = -15 gamma_b/(8 M k^2 chi), B = (9p/4) sigma^2, not the Gaussian's
// -M c^2/T (which would be ~ -1e3 here). On the FE solution (M = 2, p = 7.92,
// automatic domain ~930 sigma) the log-log slope between c1 and c2 = 2 c1 must
// equal the average of that form over [ln c1, ln c2], for c1 = 20, 40, 80 sigma
// (P down to 1e-14 of its peak). Tolerance: B sigma/c1^3 for the O(c^-3) term
// (the exact radial slope's remainder measures 0.15 B sigma/c1^3 at 20 sigma),
// plus the FE's pointwise error in the slope, measured against the exact
// radial slope (integral of d ln P/dc, also checked here): 5e-5 along the
// diagonals, but up to 1e-2 along the axes, where the cells of the strip
// continuing the uniform core are elongated (aspect ratio up to ~100);
// allowances 2e-4 and 2e-2.
TEST(KramersMoyalTails, PowerLawSlopeOnTheFESolution)
{
  auto                                       s = make_scene(scene_text(2));
  FokkerPlanckProblem<2>                     problem(s.scene);
  const auto                                 h   = problem.stationary_solution();
  const auto                                 p   = paper_physics(2);
  const auto                                 gas = kernels::gas_state(p);
  const kernels::KramersMoyalCoefficients<2> km(p, gas);
  const double                               sigma = std::sqrt(gas.T_g / p.gas_mass);
  const double                               k     = km.jump_factor();
  const double pexp       = kernels::kramers_moyal_tail_exponent(p);
  const double M          = p.intruder_mass;
  const double A          = -15 * p.bath_drag / (8 * M * k * k * gas.chi);
  const double B          = 9 * pexp / 4 * sigma * sigma;
  const double half_width = problem.domain_half_width() * problem.units().velocity;
  std::printf(
      "M = 2: p = %.5f, A = %.4f sigma, B = %.4f sigma^2, half width %.1f sigma\n",
      pexp,
      A / sigma,
      B / (sigma * sigma),
      half_width / sigma);
  ASSERT_GT(half_width, 160 * sigma);
  const auto g = [&](const double c)
  {
    return (km.drift_radial(c) * (1 + 1.5 * k) - p.bath_drag / M * c) /
           (km.diffusion_parallel(c) + p.bath_drag * p.bath_temperature / (M * M));
  };
  const double r = 1 / std::sqrt(2.0);
  for (const double c1 : {20 * sigma, 40 * sigma, 80 * sigma})
  {
    const double c2 = 2 * c1;
    const double L  = std::log(c2 / c1);
    const double expected =
        -pexp + A * (1 / c1 - 1 / c2) / L + B / 2 * (1 / (c1 * c1) - 1 / (c2 * c2)) / L;
    double             exact = 0;
    const unsigned int n     = 20000;
    for (unsigned int i = 0; i < n; ++i)
      exact += g(c1 + (i + 0.5) * (c2 - c1) / n) * (c2 - c1) / n;
    exact /= L;
    const double asymptotic_tolerance = B * sigma / (c1 * c1 * c1);
    std::printf("  c = %g..%g sigma: asymptotic form %.5f, exact radial slope %.5f "
                "(remainder %.1e, allowed %.1e)\n",
                c1 / sigma,
                c2 / sigma,
                expected,
                exact,
                exact - expected,
                asymptotic_tolerance);
    EXPECT_NEAR(exact, expected, asymptotic_tolerance);
    for (const Vec2 e : {Vec2{{r, r}},
                         Vec2{{-r, r}},
                         Vec2{{-r, -r}},
                         Vec2{{r, -r}},
                         Vec2{{1, 0}},
                         Vec2{{-1, 0}},
                         Vec2{{0, 1}},
                         Vec2{{0, -1}}})
    {
      const bool   diagonal     = e[0] != 0 && e[1] != 0;
      const double P1           = problem.density(h, {{c1 * e[0], c1 * e[1]}});
      const double P2           = problem.density(h, {{c2 * e[0], c2 * e[1]}});
      const double slope        = std::log(P2 / P1) / L;
      const double fe_allowance = diagonal ? 2e-4 : 2e-2;
      std::printf("    along (%+.2f, %+.2f): P = %.4e .. %.4e, FE log-log slope %.5f "
                  "(exact - FE %+.1e)\n",
                  e[0],
                  e[1],
                  P1,
                  P2,
                  slope,
                  exact - slope);
      EXPECT_NEAR(slope, exact, fe_allowance);
      EXPECT_NEAR(slope, expected, asymptotic_tolerance + fe_allowance);
    }
  }
}
