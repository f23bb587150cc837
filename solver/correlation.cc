#include "correlation.h"

#include <solver/time_integrator.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/identity_matrix.h>
#include <deal.II/lac/sparse_direct.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// Mass and first moments of w h (scaled units, Gauss rule of degree + 3).
    template <int dim> struct Moments
    {
      double   m0 = 0;
      Vec<dim> m1{};
    };

    template <int dim>
    Moments<dim>
    moments(const FokkerPlanckProblem<dim> &problem, const Vector<double> &h)
    {
      const auto       &fe = problem.get_fe();
      const QGauss<dim> quadrature(fe.degree + 3);
      FEValues<dim>     fe_values(
          fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
      std::vector<double> values(quadrature.size());
      Moments<dim>        m;
      for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
      {
        fe_values.reinit(cell);
        fe_values.get_function_values(h, values);
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const Point<dim> &v = fe_values.quadrature_point(q);
          const double      P = problem.weight_at(v) * values[q] * fe_values.JxW(q);
          m.m0 += P;
          for (unsigned int d = 0; d < dim; ++d)
            m.m1[d] += v[d] * P;
        }
      }
      return m;
    }

    /// K g = rhs with c^T g = 0: the bordered system [K c; c^T 0] [g; lambda] =
    /// [rhs; 0], factorised once (UMFPACK). For a right-hand side with
    /// 1^T rhs = 0 (zero mass: 1^T K = 0 for the zero-flux operator) the
    /// multiplier vanishes and g is the zero-mass solution.
    class ZeroMassSolver
    {
    public:
      ZeroMassSolver(const DiscreteOperator &op, const Vector<double> &c) : n(op.m())
      {
        // The sparse part is bordered and factorised; a gain part enters the
        // bordered system as the same low-rank term padded with zeros.
        const SparseMatrix<double> &K = op.sparse();
        bordered_pattern(K.get_sparsity_pattern(), sparsity);
        bordered.reinit(sparsity);
        for (unsigned int row = 0; row < n; ++row)
          for (auto it = K.begin(row); it != K.end(row); ++it)
            bordered.set(row, it->column(), it->value());
        for (unsigned int i = 0; i < n; ++i)
        {
          bordered.set(i, n, c(i));
          bordered.set(n, i, c(i));
        }
        // A jump kernel: the near field bordered the same way.
        if (op.near_field() != nullptr)
          bordered_pattern(*op.near_field(), near_sparsity);
        solver.initialize(bordered,
                          op.low_rank().padded(1),
                          op.near_field() != nullptr ? &near_sparsity : nullptr);
      }

      Vector<double>
      solve(const Vector<double> &rhs) const
      {
        Vector<double> x(n + 1);
        for (unsigned int i = 0; i < n; ++i)
          x(i) = rhs(i);
        solver.solve(x);
        Vector<double> g(n);
        for (unsigned int i = 0; i < n; ++i)
          g(i) = x(i);
        return g;
      }

    private:
      /// \p pattern with one more row and column, full (the border).
      void
      bordered_pattern(const SparsityPattern &pattern, SparsityPattern &out) const
      {
        DynamicSparsityPattern dsp(n + 1);
        for (unsigned int row = 0; row < n; ++row)
          for (auto it = pattern.begin(row); it != pattern.end(row); ++it)
            dsp.add(row, it->column());
        for (unsigned int i = 0; i <= n; ++i)
        {
          dsp.add(i, n);
          dsp.add(n, i);
        }
        out.copy_from(dsp);
      }

      unsigned int         n;
      SparsityPattern      sparsity, near_sparsity;
      SparseMatrix<double> bordered;
      OperatorSolver       solver;
    };

    /// exp(B) of a small dense matrix: scaling so that |B/2^s|_1 <= 1/2, a
    /// degree-24 Taylor polynomial (truncation < 1e-30 relative), s squarings.
    FullMatrix<double>
    matrix_exponential(const FullMatrix<double> &B)
    {
      const unsigned int m    = B.m();
      const double       norm = B.l1_norm();
      const int s = norm > 0.5 ? static_cast<int>(std::ceil(std::log2(norm / 0.5))) : 0;
      FullMatrix<double> A(B);
      A *= std::ldexp(1.0, -s);
      const IdentityMatrix identity(m);
      FullMatrix<double>   E(identity), term(identity), next(m, m);
      for (unsigned int k = 1; k <= 24; ++k)
      {
        term.mmult(next, A);
        next *= 1.0 / k;
        term = next;
        E.add(1.0, term);
      }
      for (int i = 0; i < s; ++i)
      {
        E.mmult(next, E);
        E = next;
      }
      return E;
    }

    /// C_k(t) = x^T M e^{tA} y0 at \p times (scaled) by shift-invert Arnoldi
    /// (see correlation.h); also with the first 3/4 of the basis, for the
    /// error estimate.
    void
    krylov_correlation(const SparseMatrix<double> &M,
                       const ZeroMassSolver       &inverse,
                       const Vector<double>       &x,
                       const Vector<double>       &y0,
                       const std::vector<double>  &times,
                       const unsigned int          max_dimension,
                       std::vector<double>        &C,
                       std::vector<double>        &C_reduced,
                       unsigned int               &dimension)
    {
      // The basis V and M V: the M inner products of Gram-Schmidt are then
      // dot products (M is symmetric), one product with M per new vector.
      const unsigned int          n = y0.size();
      std::vector<Vector<double>> V, MV;
      FullMatrix<double>          H(max_dimension + 1, max_dimension);
      Vector<double>              Mv(n), w(n);
      M.vmult(Mv, y0);
      const double beta = std::sqrt(y0 * Mv);
      V.push_back(y0);
      V.back() /= beta;
      MV.push_back(Mv);
      MV.back() /= beta;
      dimension = 0;
      for (unsigned int j = 0; j < max_dimension; ++j)
      {
        w = inverse.solve(MV[j]); // A^{-1} v_j = K^{-1} M v_j
        M.vmult(Mv, w);
        const double scale = std::sqrt(w * Mv);
        // Modified Gram-Schmidt in the M inner product, twice.
        for (unsigned int pass = 0; pass < 2; ++pass)
          for (unsigned int i = 0; i <= j; ++i)
          {
            const double h = MV[i] * w;
            H(i, j) += h;
            w.add(-h, V[i]);
          }
        M.vmult(Mv, w);
        const double norm = std::sqrt(w * Mv);
        dimension         = j + 1;
        if (norm < 1e-12 * scale) // invariant subspace: the projection is exact
          break;
        H(j + 1, j) = norm;
        if (j + 1 < max_dimension)
        {
          V.push_back(w);
          V.back() /= norm;
          MV.push_back(Mv);
          MV.back() /= norm;
        }
      }

      // s_i = x^T M v_i.
      const auto evaluate = [&](const unsigned int m, std::vector<double> &out)
      {
        FullMatrix<double> Hm(m, m);
        for (unsigned int i = 0; i < m; ++i)
          for (unsigned int j = 0; j < m; ++j)
            Hm(i, j) = H(i, j);
        FullMatrix<double> B(m, m);
        B.invert(Hm); // projection of A
        Vector<double> proj(m);
        Vector<double> Mx(n);
        M.vmult(Mx, x);
        for (unsigned int i = 0; i < m; ++i)
          proj(i) = V[i] * Mx;
        out.clear();
        for (const double t : times)
        {
          FullMatrix<double> tB(B);
          tB *= t;
          const auto E   = matrix_exponential(tB);
          double     sum = 0;
          for (unsigned int i = 0; i < m; ++i)
            sum += proj(i) * E(i, 0);
          out.push_back(beta * sum);
        }
      };
      evaluate(dimension, C);
      const bool invariant =
          dimension < max_dimension || H(dimension, dimension - 1) == 0;
      if (invariant)
        C_reduced = C;
      else
        evaluate(std::max(1u, (3 * dimension) / 4), C_reduced);
    }

    /// The scaled velocity \p v in the unit coordinates of \p cell (the cells
    /// are axis-aligned boxes, so the map is affine per axis).
    template <int dim, class Cell>
    Point<dim>
    unit_point(const Cell &cell, const Point<dim> &v)
    {
      const Point<dim> lo = cell->vertex(0),
                       hi = cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1);
      Point<dim> unit;
      for (unsigned int d = 0; d < dim; ++d)
        unit[d] = (v[d] - lo[d]) / (hi[d] - lo[d]);
      return unit;
    }
  } // namespace

  namespace
  {
    /// b_k = int phi_i (v_k - <v_k>) P_s, P_s = w h / m0 (unit mass).
    template <int dim>
    std::vector<Vector<double>>
    centred_velocity_moments(const FokkerPlanckProblem<dim> &problem,
                             const Vector<double>           &h,
                             const double                    m0,
                             const Vec<dim>                 &mean)
    {
      const auto                 &fe   = problem.get_fe();
      const auto                 &dofs = problem.get_dof_handler();
      std::vector<Vector<double>> b(dim, Vector<double>(dofs.n_dofs()));
      const QGauss<dim>           quadrature(fe.degree + 3);
      FEValues<dim>               fe_values(
          fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
      std::vector<double>                  values(quadrature.size());
      std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
      for (const auto &cell : dofs.active_cell_iterators())
      {
        fe_values.reinit(cell);
        fe_values.get_function_values(h, values);
        cell->get_dof_indices(local);
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const Point<dim> &v = fe_values.quadrature_point(q);
          const double P = problem.weight_at(v) * values[q] * fe_values.JxW(q) / m0;
          for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
            for (unsigned int k = 0; k < dim; ++k)
              b[k](local[i]) += fe_values.shape_value(i, q) * (v[k] - mean[k]) * P;
        }
      }
      return b;
    }

    /// x_k: nodal coefficients of v_k - <v_k> (FE_Q is nodal at its support
    /// points).
    template <int dim>
    std::vector<Vector<double>>
    centred_velocity_coefficients(const DoFHandler<dim> &dofs, const Point<dim> &mean)
    {
      const unsigned int      n = dofs.n_dofs();
      std::vector<Point<dim>> support(n);
      DoFTools::map_dofs_to_support_points(MappingQ1<dim>(), dofs, support);
      std::vector<Vector<double>> x(dim, Vector<double>(n));
      for (unsigned int i = 0; i < n; ++i)
        for (unsigned int k = 0; k < dim; ++k)
          x[k](i) = support[i][k] - mean[k];
      return x;
    }

    /// C(0), C'(0) and int_0^inf C dt summed over the components, scaled
    /// units (see correlation.h).
    struct ZeroLagSums
    {
      double C0 = 0, dC0 = 0, D = 0;
    };

    ZeroLagSums
    zero_lag_sums(const SparseMatrix<double>        &M,
                  const DiscreteOperator            &K,
                  const ZeroMassSolver              &inverse,
                  const std::vector<Vector<double>> &x,
                  const std::vector<Vector<double>> &b,
                  const std::vector<Vector<double>> &y0)
    {
      ZeroLagSums    sums;
      Vector<double> tmp(M.m());
      for (unsigned int k = 0; k < x.size(); ++k)
      {
        sums.C0 += x[k] * b[k];
        K.vmult(tmp, y0[k]);
        sums.dC0 += x[k] * tmp;
        Vector<double> minus_b = b[k];
        minus_b *= -1.0;
        M.vmult(tmp, inverse.solve(minus_b));
        sums.D += x[k] * tmp;
      }
      return sums;
    }

    /// v_s^2 (C_1 + ... + C_d)/d at the scaled times by the Krylov method, and
    /// by its first three quarters (\p sum_reduced); the largest dimension
    /// reached.
    unsigned int
    krylov_sums(const SparseMatrix<double>        &M,
                const ZeroMassSolver              &inverse,
                const std::vector<Vector<double>> &x,
                const std::vector<Vector<double>> &y0,
                const std::vector<double>         &scaled_times,
                const unsigned int                 krylov_dimension,
                const double                       v2,
                std::vector<double>               &sum,
                std::vector<double>               &sum_reduced)
    {
      unsigned int largest = 0;
      for (unsigned int k = 0; k < x.size(); ++k)
      {
        std::vector<double> C, C_reduced;
        unsigned int        dimension = 0;
        krylov_correlation(M,
                           inverse,
                           x[k],
                           y0[k],
                           scaled_times,
                           krylov_dimension,
                           C,
                           C_reduced,
                           dimension);
        for (std::size_t i = 0; i < scaled_times.size(); ++i)
        {
          sum[i] += 1.0 / x.size() * C[i] * v2;
          sum_reduced[i] += 1.0 / x.size() * C_reduced[i] * v2;
        }
        largest = std::max(largest, dimension);
      }
      return largest;
    }

    /// v_s^2 (C_1 + ... + C_d)/d at the scaled times by ARKODE, M y' = K y
    /// from y0.
    template <int dim>
    void
    integrated_sums(const FokkerPlanckProblem<dim>    &problem,
                    const TimeSteppingSettings        &settings,
                    const std::vector<Vector<double>> &x,
                    const std::vector<Vector<double>> &y0,
                    const std::vector<double>         &scaled_times,
                    const double                       v2,
                    std::vector<double>               &sum)
    {
      const auto &M = problem.mass_matrix();
      for (unsigned int k = 0; k < x.size(); ++k)
      {
        Vector<double> y     = y0[k];
        unsigned int   calls = 0;
        integrate_linear_system(M,
                                problem.discrete_operator(),
                                problem.time_settings(settings),
                                problem.dof_weights(),
                                0.0,
                                scaled_times,
                                y,
                                [&](const double,
                                    const Vector<double> &state,
                                    const TimeIntegrationStatistics &)
                                {
                                  if (calls > 0) // the first call is t0 = 0
                                  {
                                    Vector<double> My(M.m());
                                    M.vmult(My, state);
                                    sum[calls - 1] += 1.0 / dim * (x[k] * My) * v2;
                                  }
                                  ++calls;
                                });
      }
    }
  } // namespace

  template <int dim>
  FeCorrelation
  fe_velocity_autocorrelation(const FokkerPlanckProblem<dim> &problem,
                              const Vector<double>           &h,
                              const std::vector<double>      &times,
                              const TimeSteppingSettings     &settings,
                              const CorrelationMethod         method,
                              const unsigned int              krylov_dimension)
  {
    const auto        &K     = problem.discrete_operator();
    const auto        &units = problem.units();
    const unsigned int n     = problem.get_dof_handler().n_dofs();
    // The mass matrix is local: on a jump kernel's wide pattern its products
    // and its factorisation take the neighbour pattern's entries only.
    SparseMatrix<double> near_mass;
    if (K.near_field() != nullptr)
      restrict_to_pattern(problem.mass_matrix(), *K.near_field(), near_mass);
    const auto &M = K.near_field() != nullptr ? near_mass : problem.mass_matrix();

    const Moments<dim> m = moments(problem, h);
    Vec<dim>           mean;
    Point<dim>         mean_point;
    for (unsigned int d = 0; d < dim; ++d)
      mean_point[d] = mean[d] = m.m1[d] / m.m0;
    const std::vector<Vector<double>> b =
        centred_velocity_moments<dim>(problem, h, m.m0, mean);
    const std::vector<Vector<double>> x =
        centred_velocity_coefficients(problem.get_dof_handler(), mean_point);

    // y0_k = M^{-1} b_k.
    SparseDirectUMFPACK mass_solver;
    mass_solver.initialize(M);
    std::vector<Vector<double>> y0(dim, Vector<double>(n));
    for (unsigned int k = 0; k < dim; ++k)
      mass_solver.vmult(y0[k], b[k]);

    // Poisson solves K g_k = -b_k on the zero-mass subspace; border c = M 1.
    Vector<double> ones(n), c(n);
    ones = 1.0;
    M.vmult(c, ones);
    const ZeroMassSolver inverse(K, c);
    const ZeroLagSums    zero_lag = zero_lag_sums(M, K, inverse, x, b, y0);

    // Scaled -> physical: C = v_s^2 C', t = tau t'.
    const double  v2 = units.velocity * units.velocity, tau = units.time;
    FeCorrelation result;
    result.C0                 = 1.0 / dim * zero_lag.C0 * v2;
    result.initial_decay_rate = -zero_lag.dC0 / zero_lag.C0 / tau;
    result.D_tr               = 1.0 / dim * zero_lag.D * v2 * tau;
    result.t                  = {0.0};
    result.C                  = {result.C0};
    result.C_error            = method == CorrelationMethod::krylov
                                    ? 0.0
                                    : std::numeric_limits<double>::quiet_NaN();
    if (times.empty())
      return result;

    std::vector<double> scaled_times;
    for (const double t : times)
      scaled_times.push_back(t / tau);
    std::vector<double> sum(times.size(), 0.0), sum_reduced(times.size(), 0.0);
    if (method == CorrelationMethod::krylov)
      result.krylov_dimension = krylov_sums(
          M, inverse, x, y0, scaled_times, krylov_dimension, v2, sum, sum_reduced);
    else
      integrated_sums(problem, settings, x, y0, scaled_times, v2, sum);
    for (std::size_t i = 0; i < times.size(); ++i)
    {
      result.t.push_back(times[i]);
      result.C.push_back(sum[i]);
      if (method == CorrelationMethod::krylov)
        result.C_error = std::max(result.C_error, std::abs(sum[i] - sum_reduced[i]));
    }
    return result;
  }

  namespace
  {
    /// int w h over the box [a, b] inside \p cell (scaled units), whose
    /// coefficients are \p coefficients, with the tensor Gauss rule \p gauss
    /// mapped onto the box. A direction with a[d] = b[d] is not integrated
    /// over: the result is the integral over the others at v_d = a[d].
    template <int dim, class Cell>
    double
    box_integral(const FokkerPlanckProblem<dim> &problem,
                 const Cell                     &cell,
                 const std::vector<double>      &coefficients,
                 const Point<dim>               &a,
                 const Point<dim>               &b,
                 const QGauss<dim>              &gauss)
    {
      const auto &fe     = problem.get_fe();
      double      volume = 1, sum = 0;
      for (unsigned int d = 0; d < dim; ++d)
        if (b[d] > a[d])
          volume *= b[d] - a[d];
      for (unsigned int q = 0; q < gauss.size(); ++q)
      {
        Point<dim> v;
        for (unsigned int d = 0; d < dim; ++d)
          v[d] = a[d] + (b[d] - a[d]) * gauss.point(q)[d];
        const Point<dim> unit  = unit_point<dim>(cell, v);
        double           value = 0;
        for (unsigned int i = 0; i < coefficients.size(); ++i)
          value += coefficients[i] * fe.shape_value(i, unit);
        sum += gauss.weight(q) * problem.weight_at(v) * value;
      }
      return sum * volume;
    }
  } // namespace

  template <int dim>
  std::vector<double>
  fe_bin_probabilities(const FokkerPlanckProblem<dim> &problem,
                       const Vector<double>           &h,
                       const double                    half_width,
                       const unsigned int              n_bins)
  {
    const auto         &fe = problem.get_fe();
    const double        vs = problem.units().velocity;
    const double        L = half_width / vs, width = 2 * L / n_bins; // scaled
    const QGauss<dim>   gauss(fe.degree + 3);
    std::vector<double> p(static_cast<std::size_t>(n_bins) * n_bins + 1, 0.0);
    std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
    std::vector<double>                  coefficients(fe.n_dofs_per_cell());

    const auto bin_range = [&](const double lo, const double hi)
    {
      const int first = static_cast<int>(std::floor((lo + L) / width));
      const int last  = static_cast<int>(std::ceil((hi + L) / width));
      return std::pair<int, int>(std::max(first, 0),
                                 std::min(last, static_cast<int>(n_bins)));
    };

    double inside = 0;
    for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
    {
      cell->get_dof_indices(local);
      for (unsigned int i = 0; i < local.size(); ++i)
        coefficients[i] = h(local[i]);
      const Point<dim> lo = cell->vertex(0),
                       hi = cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1);
      const auto range_x  = bin_range(lo[0], hi[0]);
      const auto range_y  = bin_range(lo[1], hi[1]);
      // The bins are in (V_x, V_y): in 3D each takes the cell's whole extent
      // in V_z (the Monte Carlo's histogram is the (V_x, V_y) marginal).
      Point<dim> a = lo, b = hi;
      for (int i = range_x.first; i < range_x.second; ++i)
        for (int j = range_y.first; j < range_y.second; ++j)
        {
          a[0] = std::max(lo[0], -L + i * width);
          b[0] = std::min(hi[0], -L + (i + 1) * width);
          a[1] = std::max(lo[1], -L + j * width);
          b[1] = std::min(hi[1], -L + (j + 1) * width);
          if (!(b[0] > a[0] && b[1] > a[1]))
            continue;
          const double integral =
              box_integral<dim>(problem, cell, coefficients, a, b, gauss);
          p[static_cast<std::size_t>(i) * n_bins + j] += integral;
          inside += integral;
        }
    }
    const double total = moments<dim>(problem, h).m0;
    for (std::size_t b = 0; b + 1 < p.size(); ++b)
      p[b] /= total;
    p.back() = std::max(0.0, 1.0 - inside / total);
    return p;
  }

  template <int dim>
  std::vector<double>
  fe_plane_marginal_values(const FokkerPlanckProblem<dim> &problem,
                           const Vector<double>           &h,
                           const std::vector<Vec2>        &V)
  {
    const auto         &fe = problem.get_fe();
    const double        vs = problem.units().velocity;
    const QGauss<dim>   gauss(fe.degree + 3);
    std::vector<double> out(V.size(), std::numeric_limits<double>::quiet_NaN());
    // The column of cells that first took a point: a point on a face between
    // two columns is integrated in one of them only.
    std::vector<Point<2>>                column(V.size());
    std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
    std::vector<double>                  coefficients(fe.n_dofs_per_cell());
    for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
    {
      const Point<dim> lo = cell->vertex(0),
                       hi = cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1);
      bool read           = false;
      for (std::size_t p = 0; p < V.size(); ++p)
      {
        const double x = V[p][0] / vs, y = V[p][1] / vs;
        if (!(x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1]))
          continue;
        if (std::isnan(out[p]))
        {
          out[p]    = 0;
          column[p] = Point<2>(lo[0], lo[1]);
        }
        else if (column[p] != Point<2>(lo[0], lo[1]))
          continue;
        if (!read)
        {
          cell->get_dof_indices(local);
          for (unsigned int i = 0; i < local.size(); ++i)
            coefficients[i] = h(local[i]);
          read = true;
        }
        // The point is a box degenerate in (V_x, V_y): the integral over
        // the cell's extent in V_z (none in 2D: the density itself).
        Point<dim> a = lo, b = hi;
        a[0] = b[0] = x;
        a[1] = b[1] = y;
        out[p] += box_integral<dim>(problem, cell, coefficients, a, b, gauss);
      }
    }
    for (auto &value : out)
      value /= vs * vs;
    return out;
  }

  template <int dim>
  std::vector<double>
  fe_density_values(const FokkerPlanckProblem<dim> &problem,
                    const Vector<double>           &h,
                    const std::vector<Vec<dim>>    &V)
  {
    const auto         &fe = problem.get_fe();
    const double        vs = problem.units().velocity;
    std::vector<double> out(V.size(), std::numeric_limits<double>::quiet_NaN());
    std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
    for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
    {
      const Point<dim> lo = cell->vertex(0),
                       hi = cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1);
      for (std::size_t p = 0; p < V.size(); ++p)
      {
        if (!std::isnan(out[p]))
          continue;
        Point<dim> v;
        bool       inside = true;
        for (unsigned int d = 0; d < dim; ++d)
        {
          v[d]   = V[p][d] / vs;
          inside = inside && v[d] >= lo[d] && v[d] <= hi[d];
        }
        if (!inside)
          continue;
        cell->get_dof_indices(local);
        const Point<dim> unit  = unit_point<dim>(cell, v);
        double           value = 0;
        for (unsigned int d = 0; d < local.size(); ++d)
          value += h(local[d]) * fe.shape_value(d, unit);
        out[p] = problem.weight_at(v) * value / Utilities::fixed_power<dim>(vs);
      }
    }
    return out;
  }

  template FeCorrelation
  fe_velocity_autocorrelation<2>(const FokkerPlanckProblem<2> &,
                                 const Vector<double> &,
                                 const std::vector<double> &,
                                 const TimeSteppingSettings &,
                                 CorrelationMethod,
                                 unsigned int);
  template std::vector<double>
  fe_density_values<2>(const FokkerPlanckProblem<2> &,
                       const Vector<double> &,
                       const std::vector<Vec2> &);
  template FeCorrelation
  fe_velocity_autocorrelation<3>(const FokkerPlanckProblem<3> &,
                                 const Vector<double> &,
                                 const std::vector<double> &,
                                 const TimeSteppingSettings &,
                                 CorrelationMethod,
                                 unsigned int);
  template std::vector<double>
  fe_bin_probabilities<2>(const FokkerPlanckProblem<2> &,
                          const Vector<double> &,
                          double,
                          unsigned int);
  template std::vector<double>
  fe_plane_marginal_values<2>(const FokkerPlanckProblem<2> &,
                              const Vector<double> &,
                              const std::vector<Vec2> &);
  template std::vector<double>
  fe_bin_probabilities<3>(const FokkerPlanckProblem<3> &,
                          const Vector<double> &,
                          double,
                          unsigned int);
  template std::vector<double>
  fe_plane_marginal_values<3>(const FokkerPlanckProblem<3> &,
                              const Vector<double> &,
                              const std::vector<Vec2> &);
  template std::vector<double>
  fe_density_values<3>(const FokkerPlanckProblem<3> &,
                       const Vector<double> &,
                       const std::vector<Vec<3>> &);
} // namespace granbath
