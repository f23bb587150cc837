#include "provenance.h"

#include <app/parallel.h>

#include <deal.II/base/config.h>

// The libraries' version macros, read here alone (docs/architecture.md,
// "What a file may include"): the versions granbath was compiled against.
#include <sundials/sundials_config.h>
#ifdef DEAL_II_WITH_PETSC
#include <petscversion.h>
#endif

#include <thread>

// From CMake (app/CMakeLists.txt): project(VERSION), CMAKE_BUILD_TYPE, and
// Random123's version with where it was found.
#ifndef GRANBATH_VERSION
#error "GRANBATH_VERSION is set by app/CMakeLists.txt"
#endif

namespace granbath
{
  namespace
  {
    /// The executable's commit (set_build_commit); one per process, set
    /// before anything is run.
    BuildCommit &
    current_commit()
    {
      static BuildCommit commit;
      return commit;
    }

    bool
    commit_known()
    {
      return current_commit().hash != "unknown";
    }

    std::string
    petsc_version()
    {
#ifdef DEAL_II_WITH_PETSC
      return std::to_string(PETSC_VERSION_MAJOR) + "." +
             std::to_string(PETSC_VERSION_MINOR) + "." +
             std::to_string(PETSC_VERSION_SUBMINOR);
#else
      return "";
#endif
    }

    struct Library
    {
      std::string key;     ///< in the provenance block
      std::string name;    ///< in --version
      std::string version; ///< empty: not part of this build
      std::string source;  ///< how the version was found, when not from its headers
    };

    std::vector<Library>
    libraries()
    {
      return {{"dealii", "deal.II", DEAL_II_PACKAGE_VERSION, ""},
              {"sundials", "SUNDIALS", SUNDIALS_VERSION, ""},
              {"petsc", "PETSc", petsc_version(), ""},
              // Random123's headers carry no version: CMake asked the
              // package manager for the package that installed them.
              {"random123",
               "Random123",
               GRANBATH_RANDOM123_VERSION,
               GRANBATH_RANDOM123_SOURCE}};
    }
  } // namespace

  void
  set_build_commit(const BuildCommit &commit)
  {
    current_commit() = commit;
  }

  std::string
  build_description()
  {
    const BuildCommit &c = current_commit();
    // Twelve hex digits name a commit of this repository unambiguously; the
    // full hash is in summary.json.
    return std::string("granbath ") + GRANBATH_VERSION + " (commit " +
           (commit_known() ? c.hash.substr(0, 12) : "unknown") +
           (c.dirty ? ", dirty" : "") + ")";
  }

  void
  print_version(std::ostream &out)
  {
    out << build_description() << " " << GRANBATH_BUILD_TYPE << "\n";
    for (const auto &l : libraries())
    {
      out << l.name << " " << (l.version.empty() ? "none" : l.version);
      if (l.version.empty())
        out << " (deal.II is built without it)";
      else if (!l.source.empty())
        out << " (" << l.source << ")";
      out << "\n";
    }
  }

  nlohmann::json
  provenance_summary()
  {
    const BuildCommit &c = current_commit();
    nlohmann::json     j = {
            {"version", GRANBATH_VERSION},
            {"commit", c.hash},
            {"dirty", commit_known() ? nlohmann::json(c.dirty) : nlohmann::json()},
            {"build_type", GRANBATH_BUILD_TYPE}};
    for (const auto &l : libraries())
      j[l.key] = l.version.empty() ? nlohmann::json() : nlohmann::json(l.version);
    j["cores"]    = std::thread::hardware_concurrency();
    j["mpi_size"] = n_ranks();
    return j;
  }

  std::vector<std::string>
  provenance_quantities()
  {
    return {"provenance/cores", "provenance/mpi_size"};
  }
} // namespace granbath
