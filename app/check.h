#pragma once
// Regression checks a scene carries (docs/accuracy.md, "Regression checks"):
//
//   subsection Expectations
//     set Checks = T_tr = 0.4606690378 +- 1e-6 relative, a2 = 0 +- 1e-9
//   end
//
// (a long list continues over lines ending in a backslash, as any entry).
//
// Each item is QUANTITY = EXPECTED +- TOLERANCE. QUANTITY is a summary.json
// key, nested keys joined by '/' (theory/T_tr, comparison/T_tr/langevin/value,
// an array element by its index: mean_velocity/0). TOLERANCE is
//   X            absolute: |value - expected| <= X
//   X relative   relative: |value - expected| <= X |expected|
//   auto, K auto K times the run's own error estimate of the quantity (the
//                key QUANTITY_error, else QUANTITY_stderr; for a `value` key
//                its sibling `error`, else `stderr`); auto alone is
//                auto_multiple times it.
// `granbath --check` runs the scene and prints the table; `--record` runs it
// and writes the values into the scene file as its new baseline, changing
// only the EXPECTED numbers (atomically), and says which build recorded them:
//
//     set Recorded by = granbath 0.1.0 (commit 0123456789ab)
//
// (app/provenance.h). `--check` notes a baseline another version or commit
// recorded; a baseline without the entry (recorded before it existed) is
// checked without a note.

#include <deal.II/base/parameter_handler.h>

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>
#include <vector>

namespace granbath
{
  /// The multiple of the run's own error estimate that `auto` stands for: 4
  /// standard errors (a false alarm in 1.6e4 per quantity for a Gaussian
  /// Monte Carlo error; the project's Monte Carlo tests use the same 4).
  constexpr double auto_multiple = 4;

  struct Expectation
  {
    enum class Tolerance
    {
      absolute,
      relative,
      automatic
    };
    std::string quantity; ///< path in summary.json, e.g. "theory/T_tr"
    double      expected = 0;
    Tolerance   kind     = Tolerance::absolute;
    double      amount   = 0; ///< the tolerance, or the multiple of the estimate
    std::string text;         ///< the item as the scene writes it
  };

  /// Declare subsection Expectations (entries Checks, Recorded by) in \p prm.
  void
  declare_expectation_parameters(dealii::ParameterHandler &prm);

  /// Parse and validate Expectations/Checks of \p prm for \p task: every
  /// item's syntax, its tolerance, and its quantity against the summary keys
  /// the task writes. Throws a one-line dealii::ExcMessage naming the item.
  std::vector<Expectation>
  parse_expectations(dealii::ParameterHandler &prm, const std::string &task);

  /// Expectations/Recorded by of \p prm: the build that recorded the
  /// baseline, empty if the scene does not say.
  std::string
  parse_recorded_by(dealii::ParameterHandler &prm);

  /// The line --check prints before its table when the baseline was
  /// recorded by another build: \p recorded (Expectations/Recorded by) and
  /// \p current (build_description()) differ. Empty when they are the same
  /// or \p recorded is empty (a baseline older than the entry: nothing
  /// known to report).
  std::string
  recorded_by_note(const std::string &recorded, const std::string &current);

  /// The same for the text of the entry (tests and --record use it).
  std::vector<Expectation>
  parse_expectations(const std::string &checks, const std::string &task);

  /// Whether \p quantity is a summary.json key that \p task writes (a
  /// pattern table in check.cc; `*` matches one path component).
  bool
  known_quantity(const std::string &task, const std::string &quantity);

  /// One line of the check table.
  struct CheckResult
  {
    const Expectation *expectation;
    double             value, tolerance; ///< the tolerance in absolute terms
    double             deviation;        ///< |value - expected| / tolerance
    bool               pass;
  };

  /// Compare \p summary with \p expectations. Throws a one-line
  /// dealii::ExcMessage naming the item if a quantity is missing, not a
  /// number, or `auto` finds no error estimate.
  std::vector<CheckResult>
  evaluate_expectations(const std::vector<Expectation> &expectations,
                        const nlohmann::json           &summary);

  /// The table (quantity, value, expected, tolerance, deviation, result) and
  /// a last line naming the failed quantities or "all N passed".
  void
  print_check_table(const std::vector<CheckResult> &results, std::ostream &out);

  /// Where --record will write: checks that \p scene_file itself sets
  /// Expectations/Checks (not an included file) and is writable. Throws a
  /// one-line dealii::ExcMessage otherwise; call before the run.
  void
  check_recordable(const std::string &scene_file);

  /// Rewrite the EXPECTED number of every item of Expectations/Checks in
  /// \p scene_file with its value in \p results, each printed with enough
  /// digits to lie within a thousandth of its tolerance, and set
  /// Expectations/Recorded by to \p recorded_by: the line that sets it in
  /// the scene file rewritten, else one added after Checks. Every other byte
  /// of the file is kept. Atomic (a temporary file renamed over the scene).
  void
  record_expectations(const std::string              &scene_file,
                      const std::vector<CheckResult> &results,
                      const std::string              &recorded_by);
} // namespace granbath
