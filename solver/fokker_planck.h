#pragma once
// The finite-element Fokker-Planck problem in d-dimensional velocity space
// (template <int dim>; instantiated for d = 2).
//
// Scaled units inside: velocity v = V / v_s with v_s = sqrt(T_ref/M), time
// t' = t / tau with tau = M/Gamma_ref (T_ref, Gamma_ref: Langevin theory of the
// active sources), density P' = P v_s^d. The unknown is h = P'/w
// (solver/unknown.h): the density itself (w = 1), the Gaussian ratio (w a
// Gaussian: the stationary Langevin one or the run's own) or the profile
// ratio (w the zero-flux radial profile of the fluxes).
//
// Flux form dP/dt = -div J - r P + G[P], J = A P - B grad P, loss rate r,
// gain G[P](V) = sum_k target_k(V) int source_k P; with P = w h:
//   M_ij = int w phi_i phi_j,
//   K_ij = int w [grad phi_i . (A - B grad ln w) phi_j - grad phi_i . B grad phi_j
//                 - r phi_i phi_j] + sum_k U_ik V_jk,
//   U_ik = int phi_i target_k / sum_i' int phi_i' target_k,  V_jk = int source_k w
//   phi_j,
// and M h' = K h (solver/discrete_operator.h: K = S + U V^T). The zero-flux
// condition is the natural boundary condition and each U column sums to 1, so
// the column sums of K vanish when the loss rate is the sum of the source
// rates, and the discrete mass c^T h (c_i = int w phi_i) is conserved exactly.
// For an Ornstein-Uhlenbeck operator with the Gaussian weight,
// A - B grad ln w = 0 and h = 1 is the exact discrete stationary state.
//
// The solver's choices come from the properties the effects declare
// (EffectProperties), never from their names: the unknown ('auto': the
// Gaussian ratio where the effects declare Gaussian tails, the profile ratio
// for heavy-tailed fluxes, else the density), the preconditioner of the
// stage solves ('auto': the direct factorisation of a local operator, the
// near field's for a jump kernel), the domain (heavy tails, covered
// distributions) and whether the exact Ornstein-Uhlenbeck transient exists.
//
// One class in several files by responsibility (solver/fokker_planck*.cc):
// the effects and choices, the mesh, the unknown's weight, the assembly, the
// projections, the solves, the diagnostics.

#include <meshes/velocity_mesh.h>
#include <solver/density_slice.h>
#include <solver/discrete_operator.h>
#include <solver/effect.h>
#include <solver/positive_projection.h>
#include <solver/resources.h>
#include <solver/settings.h>

#include <deal.II/base/function.h>
#include <deal.II/base/tensor.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace granbath
{
  /// Conversion between physical and scaled units.
  struct ScaledUnits
  {
    double velocity; ///< v_s = sqrt(T_ref/M)
    double time;     ///< tau = M/Gamma_ref
    double T_ref;
    double M;
  };

  /// Observables of one FE state (physical units unless noted).
  struct Diagnostics
  {
    double              t;             ///< physical time
    double              mass;          ///< int P
    std::vector<double> mean_velocity; ///< <V>, d components
    double              T_tr;          ///< M <|V - <V>|^2>/d
    double              a2;            ///< <|c|^4>/(2 <|c|^2>^2) - 1, c = V - <V>
    double              min_P;         ///< min over quadrature points (scaled density)
    double              max_P;         ///< max over quadrature points (scaled density)
    double              negative_mass; ///< int min(P, 0)
    double              L1_stationary; ///< || P - G_theory ||_1 (scaled)
    double              L2_stationary; ///< || P - G_theory ||_2 (scaled)
    double              L1_exact; ///< to the exact OU transient; NaN if none exists
    double              L2_exact; ///< scaled, absolute; NaN if none exists
    double              L2_exact_relative; ///< L2_exact / ||P_exact||_2
    double energy_balance; ///< sum over effects of <energy_rate(V)> (0 when stationary)
    double
        energy_scale; ///< sum of |<energy_rate>| terms' magnitudes, for relative checks
    /// Probability in the outer shell of the domain (beyond 80% of the half
    /// width along some axis): the truncation of the tails is felt there first.
    double boundary_probability;
    /// Share of <|V - <V>|^4> (the moment behind a2) carried by that shell.
    double boundary_fourth_moment_share;
  };

  /// The initial condition's muparser function of (vx, vy) (and vz for
  /// d = 3) in physical units. Throws a one-line dealii::ExcMessage naming Initial
  /// condition/Function expression (or Function constants), the expression
  /// and muparser's short reason; deal.II's own report on stderr is swallowed.
  template <int dim>
  std::shared_ptr<dealii::Function<dim>>
  parse_initial_function(const InitialConditionSettings &ic);

  /// The union of the properties of the scene's active effects, without
  /// assembling anything (the effects are created and dropped).
  EffectProperties
  scene_effect_properties(const FeSettings &settings);

  /// An explicit design of the automatic mesh, for a mesh that follows the
  /// distribution in time (solver/adaptive_evolution.h): the distributions to
  /// cover and resolve replace the scene's (stationary reference, initial
  /// Gaussian), and the Gaussian-ratio check of 'Unknown = auto' looks at
  /// \p start instead of the initial condition. All in scaled units.
  template <int dim> struct MeshDesign
  {
    /// (mean_1, ..., mean_d, thermal speed) of each distribution to cover.
    std::vector<std::array<double, dim + 1>> covered;
    /// (mean_1, ..., mean_d, variance) of the Gaussian the stage starts from.
    std::array<double, dim + 1> start;
    /// The scaled density the stage starts from, where it is known (the
    /// previous stage's P, which the transfer projects): the Gaussian-ratio
    /// checks then look at it instead of the Gaussian \p start. A relaxing
    /// hot start keeps tails hotter than its own width (at M = 2, boltzmann,
    /// t = 2.9: P/G = 3.5e10 at the corner of the near-stationary stage,
    /// whose Gaussian start gave below 1e6; docs/stability.md, "The stage's
    /// weight"). Used while the problem is built, then dropped.
    std::function<double(const dealii::Point<dim> &)> start_density;
    /// The weight chosen when the stage was first built (weight_choice()):
    /// a resumed or replayed stage takes it instead of choosing again, so
    /// that its unknown means what the checkpoint's state means. none:
    /// choose.
    WeightChoice weight = WeightChoice::none;
    /// What the mesh is, for the memory guard's message (e.g. "mesh stage 2
    /// (t = 0.5 to 1.2 relaxation times)").
    std::string label = "the FE problem";
  };

  template <int dim> class FokkerPlanckProblem
  {
  public:
    explicit FokkerPlanckProblem(const FeSettings &settings);
    /// The operator of exactly \p effects (e.g. manufactured coefficients in
    /// tests) on the mesh, units and unknown of \p settings, instead of the
    /// scene's active effects.
    FokkerPlanckProblem(const FeSettings                         &settings,
                        std::vector<std::unique_ptr<Effect<dim>>> effects);
    /// The scene's operator on the automatic mesh of \p design instead of the
    /// scene's (Mesh/Domain half width and Core half width must be 0).
    FokkerPlanckProblem(const FeSettings &settings, const MeshDesign<dim> &design);
    ~FokkerPlanckProblem();

    /// The unknown the problem on \p design takes (its mesh vertices and its
    /// start decide it, in setup_mesh), without the problem's assembly: a
    /// narrowing stage asks before it chooses its degree
    /// (solver/adaptive_evolution.h), where building the problem to ask cost a
    /// second assembly (30-100 s for boltzmann).
    static Unknown
    unknown_on(const FeSettings &settings, const MeshDesign<dim> &design);

    const ScaledUnits &
    units() const
    {
      return scaled;
    }
    unsigned int
    n_dofs() const;
    unsigned int
    n_cells() const;
    double
    domain_half_width() const; ///< largest |v| on an axis, scaled
    /// Entries of the operator's sparse part (the jump kernel's far couplings
    /// pruned, prune_far_field) and how many were pruned.
    std::size_t
    n_matrix_entries() const
    {
      return sparsity.n_nonzero_elements();
    }
    std::size_t
    n_pruned_matrix_entries() const
    {
      return n_pruned_entries;
    }
    /// The memory estimate the problem was checked against before it
    /// allocated anything (solver/resources.h).
    const MemoryEstimate &
    memory_estimate() const
    {
      return memory;
    }
    /// Whether the stationary solves iterate (GMRES with BoomerAMG) rather
    /// than factorise: Discretization/Stationary solver, its 'auto'
    /// resolved by the memory guard (check_memory).
    bool
    stationary_solve_is_iterative() const
    {
      return iterative_stationary;
    }
    /// GMRES iterations of the last stationary solve's systems (the
    /// homogeneous one, plus the particular one with a source); 0 direct.
    unsigned int
    stationary_iterations() const
    {
      return last_stationary_iterations;
    }
    const std::vector<std::string> &
    effect_names() const
    {
      return names;
    }
    std::vector<std::string>
    effect_summaries() const;
    double
    assembly_time_s() const
    {
      return assembly_seconds;
    }
    double
    coefficient_time_s() const
    {
      return coefficient_seconds;
    }
    bool
    has_exact_transient() const
    {
      return exact_transient;
    }

    const dealii::SparseMatrix<double> &
    mass_matrix() const
    {
      return mass;
    }
    /// K of M h' = K h: sparse local part plus the low-rank gain part.
    const DiscreteOperator &
    discrete_operator() const
    {
      return op;
    }

    /// \p time with 'auto' resolved from the effects' properties: the
    /// direct factorisation of M - gamma K for a local operator, the near
    /// field's for a jump kernel (docs/benchmarks.md, "Stage solves").
    TimeSteppingSettings
    time_settings(const TimeSteppingSettings &time) const;

    /// The union of the active effects' properties: all Ornstein-Uhlenbeck,
    /// any fluxes, loss or gain, the smallest positive tail tolerance, every
    /// covered distribution.
    const EffectProperties &
    properties() const
    {
      return combined;
    }

    /// Read access for post-processing outside this class (solver/correlation.cc):
    /// the DoF handler and element of the unknown h, and the weight w with
    /// P' = w h at a scaled velocity \p v (1 for the density unknown).
    const dealii::DoFHandler<dim> &
    get_dof_handler() const
    {
      return dof_handler;
    }
    const dealii::FE_Q<dim> &
    get_fe() const
    {
      return fe;
    }
    double
    weight_at(const dealii::Point<dim> &v) const
    {
      return weight(v);
    }

    /// Weight w at each degree of freedom's support point (1 for the density
    /// unknown): ARKODE's error control uses atol / w_i so that it acts on P.
    dealii::Vector<double>
    dof_weights() const;

    /// Weighted L2 projection of the scene's initial condition, limited to
    /// P >= 0 where it overshoots (solver/positive_projection.h; what the limiter
    /// did is in initial_projection_report()).
    dealii::Vector<double>
    initial_condition() const;
    const PositiveProjectionReport &
    initial_projection_report() const
    {
      return initial_projection;
    }

    /// Weighted L2 projection of the scaled density \p density (a function of
    /// scaled v) onto this mesh, with a Gauss rule of \p n_points per direction:
    /// M h = int phi_i P'.
    dealii::Vector<double>
    project_density(const std::function<double(const dealii::Point<dim> &)> &density,
                    unsigned int n_points) const;

    /// The conserved discrete mass c^T h (c_i = int w phi_i).
    double
    discrete_mass(const dealii::Vector<double> &h) const
    {
      return mass_functional * h;
    }

    /// Solve of K h = 0 with c^T h = 1 (one row replaced by a pinned value,
    /// UMFPACK plus Woodbury for a gain part, or GMRES with BoomerAMG where
    /// stationary_solve_is_iterative(); then normalised; see
    /// constrained_solve).
    dealii::Vector<double>
    stationary_solution() const;

    /// Stationary state with a source, 0 = -div J + s, of discrete mass
    /// c^T h = \p mass (s must integrate to ~0: the dropped row absorbs the rest). \p
    /// source is s' in scaled units (dP'/dt' = -div' J' + s'), a function of scaled v.
    /// Manufactured-solution tests use it.
    dealii::Vector<double>
    stationary_solution(const std::function<double(const dealii::Point<dim> &)> &source,
                        double mass) const;

    /// || w h - P ||_{L2} in scaled units, \p density = P' a function of scaled v
    /// (Gauss rule of degree + 3 points per direction).
    double
    l2_distance(const dealii::Vector<double>                            &h,
                const std::function<double(const dealii::Point<dim> &)> &density) const;

    /// P at the physical velocity \p V (physical units), from the FE state \p h;
    /// NaN outside the domain.
    double
    density(const dealii::Vector<double> &h, const Vec<dim> &V) const;

    /// P of the FE state \p h on the V_x axis (solver/density_slice.cc):
    /// 2 degree + 1 equally spaced points in every cell the line crosses
    /// (cell ends shared), increasing V_x over the whole domain.
    DensitySlice
    density_slice(const dealii::Vector<double> &h) const;

    /// Automatic sizing for heavy-tailed effects: the smallest radius (scaled)
    /// around the stationary mean that leaves at most \p tolerance of the fourth
    /// moment of the zero-flux radial profile of the active effects' fluxes
    /// outside, the largest over the 2d axis directions; capped at
    /// max_tail_radius. Throws when the fluxes have no diffusion along a ray
    /// (the profile is then undefined).
    double
    tail_radius(double tolerance) const;

    /// Cap of tail_radius() (scaled): beyond it P is far below round-off of
    /// its peak for any tail the FE can resolve.
    static constexpr double max_tail_radius = 1e4;

    /// Diagnostics of the state \p h at scaled time \p t_scaled.
    Diagnostics
    diagnostics(const dealii::Vector<double> &h, double t_scaled) const;

    /// An upper bound of the L1 distance between the exact transient at
    /// scaled time \p t and the stationary Gaussian it tends to (Pinsker's
    /// inequality on their Kullback-Leibler divergence), where an exact
    /// transient exists (has_exact_transient()); infinity otherwise.
    double
    exact_transient_l1_bound(double t) const;

    /// Write P (physical units) to a VTU file.
    void
    write_vtu(const dealii::Vector<double> &h, const std::string &filename) const;

    /// The unknown actually solved for ('auto' resolved).
    Unknown
    unknown_kind() const
    {
      return unknown;
    }

    /// The unknown in words: "density", "gaussian-ratio" (the stationary
    /// Langevin weight) or "gaussian-ratio (own weight: width 6.5 at 0, 0)"
    /// (the run's or a mesh stage's own Gaussian weight, scaled units).
    std::string
    unknown_description() const;
    /// What the choice of the ratio unknown's weight gave (none where there
    /// was no choice; MeshDesign::weight takes it back).
    WeightChoice
    weight_choice() const
    {
      return chosen_weight;
    }

  private:
    /// \p unknown_only: stop once the mesh and the unknown are set (no
    /// sparsity, no assembly); only for unknown_on().
    FokkerPlanckProblem(const FeSettings                         &settings,
                        std::vector<std::unique_ptr<Effect<dim>>> effects,
                        std::optional<MeshDesign<dim>>            design,
                        bool                                      unknown_only = false);
    /// M h = rhs (the mass matrix factorised on the neighbour pattern).
    dealii::Vector<double>
    solve_mass(const dealii::Vector<double> &rhs) const;
    dealii::Vector<double>
    constrained_solve(const dealii::Vector<double> &rhs, double mass) const;
    /// The velocity mesh (meshes/velocity_mesh.h), the unknown's weight on
    /// it, and (unless unknown_only) the sparsity patterns.
    void
    setup_mesh();
    void
    setup_sparsity();
    /// The scaled density the run or stage starts from: a stage's known P
    /// or its Gaussian start, or the scene's initial condition.
    std::function<double(const dealii::Point<dim> &)>
    start_density() const;
    /// The weight of a ratio unknown, judged on the start's density where
    /// 'auto' may give way (or taken back from the design, \p given).
    void
    choose_weight();
    void
    choose_profile_weight(WeightChoice given);
    void
    choose_gaussian_weight(WeightChoice given);
    void
    choose_own_gaussian_weight(WeightChoice given);
    /// Estimate the memory of the mesh \p axes would give; throw if it
    /// exceeds the scene's budget.
    void
    check_memory(const std::array<meshes::AxisLayout, dim> &axes);
    /// Scaled (mean_1, ..., mean_d, thermal speed) of the states of P the mesh
    /// covers: the stationary reference and the initial Gaussian of a run
    /// that starts from it, or a mesh design's.
    std::vector<std::array<double, dim + 1>>
    covered_states() const;
    /// Every distribution the automatic mesh must cover: covered_states()
    /// and the effects' own (those of a mesh design are the design's).
    std::vector<std::array<double, dim + 1>>
    covered_distributions() const;
    std::function<double(const dealii::Point<dim> &)>
    initial_density() const;
    void
    assemble();
    /// Mean and variance (scaled) of the exact Ornstein-Uhlenbeck transient
    /// at scaled time \p t (the reference Gaussian when none exists).
    std::pair<Vec<dim>, double>
    exact_gaussian(double t) const;
    /// Mass and mean (scaled) of w h.
    std::pair<double, Vec<dim>>
    mass_and_mean(const dealii::Vector<double> &h) const;
    /// Normalise each gain column of U to a discrete probability (column sum
    /// 1), so that gain and loss conserve the discrete mass exactly.
    void
    normalise_gain();
    /// Drop the jump couplings below 1e-15 of their column's diagonal onto
    /// the diagonal (column sums kept) and shrink the pattern to the rest.
    void
    prune_far_field();

    double
    weight(const dealii::Point<dim> &v) const;

    /// d ln P/ds of the zero-flux radial profile of the fluxes along the ray
    /// reference_mean + s e at the scaled distances \p s (tail_radius()).
    std::vector<double>
    zero_flux_slopes(const Vec<dim> &e, const std::vector<double> &s) const;
    /// The profile-ratio weight, tabulated up to \p s_max (scaled) from
    /// reference_mean.
    void
    make_profile_weight(double s_max);
    /// ln w of the profile weight at distance \p s, and its slope.
    double
    profile_log_weight(double s, double *slope = nullptr) const;
    /// a += -B grad ln w at the scaled velocity \p v: the drift of the
    /// equation for h = P/w (nothing for the density unknown; assemble()).
    void
    add_weight_drift(const dealii::Point<dim>     &v,
                     const dealii::Tensor<2, dim> &B,
                     dealii::Tensor<1, dim>       &a) const;

    /// A copy: the problem may outlive the settings it was built from (a
    /// level's or a stage's scene).
    const FeSettings        scene;
    kernels::GasState       gas;
    kernels::LangevinTheory theory;
    ScaledUnits             scaled;
    Unknown                 unknown;
    Vec<dim>                reference_mean; ///< scaled
    /// The Gaussian weight of the Gaussian-ratio unknown (scaled mean and
    /// variance): the stationary Langevin Gaussian, or a mesh stage's own.
    Vec<dim>     weight_mean{{0, 0}};
    double       weight_variance = 1;
    WeightChoice chosen_weight   = WeightChoice::none; ///< weight_choice()
    /// The profile-ratio weight: ln w and its slope d ln w/ds at the nodes
    /// profile_s = profile_scale sinh(i profile_step), i = 0..profile_nodes
    /// (scaled distances from weight_mean; make_profile_weight()).
    static constexpr unsigned int             profile_nodes = 16000;
    static constexpr double                   profile_scale = 0.05;
    std::vector<double>                       profile_s, profile_log, profile_slope;
    double                                    profile_step = 0;
    std::vector<std::unique_ptr<Effect<dim>>> effects;
    /// sum over effects of energy_rate(V) at diagnostics()'s quadrature
    /// points, cell by cell (time independent; filled at the first call,
    /// under energy_rate_once: the Kramers-Moyal and Boltzmann rates cost
    /// special functions or kernel moments at every point).
    mutable std::vector<double>    energy_rate_cache;
    mutable std::vector<double>    energy_rate_abs_cache;
    mutable std::once_flag         energy_rate_once;
    std::vector<std::string>       names;
    EffectProperties               combined;
    bool                           exact_transient = false;
    std::optional<MeshDesign<dim>> design; ///< replaces the scene's mesh design
    mutable PositiveProjectionReport
         initial_projection;   ///< of the last initial_condition()
    bool unknown_only = false; ///< built by unknown_on(): mesh and unknown only

    dealii::Triangulation<dim> triangulation;
    dealii::FE_Q<dim>          fe;
    dealii::DoFHandler<dim>    dof_handler;
    dealii::SparsityPattern    sparsity;
    dealii::SparsityPattern    near_sparsity; ///< neighbour pattern (jump kernels)
    std::size_t    n_pruned_entries = 0; ///< far jump couplings moved onto the diagonal
    MemoryEstimate memory; ///< checked before the mesh is built (check_memory)
    bool           iterative_stationary = false; ///< stationary_solve_is_iterative()
    mutable unsigned int                   last_stationary_iterations = 0;
    dealii::SparseMatrix<double>           mass;
    DiscreteOperator                       op;
    dealii::Vector<double>                 mass_functional; ///< c_i = int w phi_i
    std::array<std::array<double, 2>, dim> box; ///< domain, scaled, per axis {lo, hi}
    double                                 assembly_seconds    = 0;
    double                                 coefficient_seconds = 0;
  };
} // namespace granbath
