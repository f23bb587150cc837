#pragma once
// What made a result: granbath's version, the git commit it was built from
// (with a dirty flag), the build type, the versions of the libraries it was
// compiled against (deal.II, SUNDIALS, PETSc, Random123), the host's core
// count and the MPI size. `granbath --version` prints it; every summary.json
// carries it as its "provenance" block (RunRecord); `--record` writes the
// version and commit into the scene's baseline, and `--check` notes a
// baseline another build recorded (app/check.h; docs/accuracy.md).

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>
#include <vector>

namespace granbath
{
  /// The git commit an executable was built from.
  struct BuildCommit
  {
    std::string hash  = "unknown"; ///< the full hash, or "unknown" (no git checkout)
    bool        dirty = false;     ///< tracked files differed from the commit
  };

  /// The commit of the granbath executable: defined by build_commit.cc,
  /// which cmake/build_commit.cmake writes at every build and only the
  /// executable links (app/CMakeLists.txt: in granbath_app it would relink
  /// every test at every commit). main() hands it to set_build_commit().
  BuildCommit
  executable_commit();

  /// The commit the provenance names from now on; until it is called (a
  /// test executable), "unknown".
  void
  set_build_commit(const BuildCommit &commit);

  /// "granbath 0.1.0 (commit 0123456789ab, dirty)": the version and commit,
  /// what --record writes as Expectations/Recorded by.
  std::string
  build_description();

  /// granbath --version: the build description and the build type, then one
  /// line per library.
  void
  print_version(std::ostream &out);

  /// summary.json's "provenance" block: version, commit, dirty (null when
  /// the commit is unknown), build_type, dealii, sundials, petsc (null
  /// without PETSc in deal.II), random123, cores, mpi_size.
  nlohmann::json
  provenance_summary();

  /// Its numeric keys (cores, mpi_size), as TaskEntry::quantities patterns:
  /// every task's summary has them.
  std::vector<std::string>
  provenance_quantities();
} // namespace granbath
