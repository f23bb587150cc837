#include "parallel.h"

#include <deal.II/base/mpi.h>
#include <deal.II/base/multithread_info.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <thread>

namespace granbath
{
  namespace
  {
    /// Whether an MPI launcher started this process: Open MPI's mpirun,
    /// MPICH/Hydra and PMIx launchers set these.
    bool
    launched_by_mpi()
    {
      for (const char *name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
        if (std::getenv(name) != nullptr)
          return true;
      return false;
    }

    bool         initialised = false;
    unsigned int local_ranks = 1;
    /// A copy of MPI_COMM_WORLD for all_arrive_within() alone: a rank may
    /// call it while another is still in a collective call of the run, and
    /// collectives of different communicators never match each other.
    MPI_Comm exit_communicator = MPI_COMM_NULL;
  } // namespace

  struct Parallel::Implementation
  {
    // deal.II's initialisation (MPI, and PETSc/SLEPc as it was built with
    // them) gets no command line: the libraries must not read granbath's
    // options as theirs.
    int                                                     argc    = 1;
    char                                                    name[9] = "granbath";
    char                                                   *argv[2] = {name, nullptr};
    char                                                  **args    = argv;
    std::optional<dealii::Utilities::MPI::MPI_InitFinalize> mpi;
  };

  Parallel::Parallel()
  {
    if (!launched_by_mpi())
      return;
    implementation = std::make_unique<Implementation>();
    // One thread per process by deal.II's count; the Monte Carlo sets its own.
    implementation->mpi.emplace(implementation->argc, implementation->args);
    initialised = true;
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local);
    int size = 1;
    MPI_Comm_size(local, &size);
    MPI_Comm_free(&local);
    local_ranks = static_cast<unsigned int>(size);
    MPI_Comm_dup(MPI_COMM_WORLD, &exit_communicator);
  }

  Parallel::~Parallel()
  {
    if (exit_communicator != MPI_COMM_NULL)
      MPI_Comm_free(&exit_communicator);
    initialised = false;
  }

  unsigned int
  n_ranks()
  {
    return initialised ? dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) : 1;
  }

  unsigned int
  rank()
  {
    return initialised ? dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) : 0;
  }

  unsigned int
  n_local_ranks()
  {
    return initialised ? local_ranks : 1;
  }

  std::vector<std::string>
  all_gather(const std::string &text)
  {
    if (!initialised)
      return {text};
    return dealii::Utilities::MPI::all_gather(MPI_COMM_WORLD, text);
  }

  void
  barrier()
  {
    if (!initialised)
      return;
    MPI_Request request;
    MPI_Ibarrier(MPI_COMM_WORLD, &request);
    for (int done = 0;;)
    {
      MPI_Test(&request, &done, MPI_STATUS_IGNORE);
      if (done)
        return;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  bool
  all_arrive_within(const double seconds)
  {
    if (!initialised || n_ranks() == 1)
      return true;
    MPI_Request request;
    MPI_Ibarrier(exit_communicator, &request);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (int done = 0;;)
    {
      MPI_Test(&request, &done, MPI_STATUS_IGNORE);
      if (done)
        return true;
      if (std::chrono::steady_clock::now() > until)
        return false; // the request is left pending: the caller aborts
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  void
  use_all_cores()
  {
    dealii::MultithreadInfo::set_thread_limit();
  }

  void
  abort_all(const int status)
  {
    if (initialised && n_ranks() > 1)
      MPI_Abort(MPI_COMM_WORLD, status);
    std::exit(status);
  }
} // namespace granbath
