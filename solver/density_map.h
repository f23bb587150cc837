#pragma once
// P(V) on a regular grid over the core and its radial profile about the
// mean velocity, for stationary.png, P_map.csv and P_radial.csv
// (docs/plots.md). Free functions on a FokkerPlanckProblem's public state,
// so that solver/fokker_planck.h stays as it is.

#include <meshes/point_locator.h>
#include <solver/fokker_planck.h>

#include <deal.II/lac/vector.h>

#include <string>
#include <vector>

namespace granbath
{
  /// P (physical units) at the nodes of an n x n grid: V_x[i], V_y[j],
  /// P[j n + i] (V_x fastest).
  struct DensityMap
  {
    std::vector<double> V_x, V_y, P;
  };

  /// The angular statistics of P on the spheres |V - centre| = radius[k]
  /// (circles in 2D; physical units): the mean over the directions (2D:
  /// n_angles equally spaced angles, the trapezoid rule, spectrally accurate
  /// for a smooth periodic integrand; 3D: n_angles azimuths times n_angles/2
  /// polar angles at the midpoints, weighted by sin(theta), spectrally
  /// accurate for the same reason), the smallest and the largest value, and
  /// the d-dimensional Gaussians (M/(2 pi T))^(d/2) exp(-M r^2/(2 T)) at the
  /// run's T_tr and at the theory's.
  struct RadialProfile
  {
    std::vector<double> centre;
    unsigned int        n_angles = 0;
    std::vector<double> radius, P_mean, P_min, P_max, gaussian_run, gaussian_theory;
  };

  /// Evaluates the FE state h of a FokkerPlanckProblem at any velocity: the
  /// mesh's point locator (meshes/point_locator.h) finds the cell, whose
  /// dof indices are gathered once here. Instantiated for d = 2 and 3.
  template <int dim> class DensityEvaluator
  {
  public:
    DensityEvaluator(const FokkerPlanckProblem<dim> &problem,
                     const dealii::Vector<double>   &h);
    /// P at the physical velocity \p V (physical units); NaN outside the domain.
    double
    operator()(const Vec<dim> &V) const;
    /// P at the scaled velocity \p v, in scaled units (the FE field times
    /// the unknown's weight); 0 outside the domain.
    double
    scaled(const dealii::Point<dim> &v) const;
    /// The domain in physical units, per axis {lo, hi}.
    std::array<std::array<double, 2>, dim>
    box() const;

  private:
    const FokkerPlanckProblem<dim>   &problem;
    const dealii::Vector<double>     &h;
    meshes::TensorProductLocator<dim> locator;
    std::vector<dealii::types::global_dof_index>
        dofs; ///< [cell index * dofs per cell + k]
  };

  /// P on an n x n grid over the square of half width \p half_width
  /// (physical) around \p centre in the (V_x, V_y) plane, clipped to the
  /// domain; in 3D the plane V_z = centre_z.
  template <int dim>
  DensityMap
  density_map(const DensityEvaluator<dim> &P,
              const Vec<dim>              &centre,
              double                       half_width,
              unsigned int                 n);

  /// The radial profile about \p centre at n_radii radii from 0 to
  /// \p max_radius (clipped to the largest sphere inside the domain).
  template <int dim>
  RadialProfile
  radial_profile(const DensityEvaluator<dim> &P,
                 const Vec<dim>              &centre,
                 double                       max_radius,
                 unsigned int                 n_radii,
                 unsigned int                 n_angles,
                 double                       M,
                 double                       T_run,
                 double                       T_theory);

  /// P_map.csv: V_x,V_y,P, 10 significant digits (the plot's resolution,
  /// and it keeps the file near 200 KB).
  std::string
  density_map_csv(const DensityMap &map);

  /// P_radial.csv: radius,P_mean,P_min,P_max,P_gaussian_run,P_gaussian_theory;
  /// 17 digits.
  std::string
  radial_profile_csv(const RadialProfile &profile);

  /// P at the mesh's points (the finite element's support points, one row per
  /// unknown; physical units, 17 digits): V_x,V_y[,V_z],P. The VTU
  /// snapshots' field as a table, for the Python module (docs/python.md).
  template <int dim>
  std::string
  support_point_density_csv(const FokkerPlanckProblem<dim> &problem,
                            const dealii::Vector<double>   &h);
} // namespace granbath
