// The processes of one run under an MPI launcher (mpirun, mpiexec; docs/scale-out.md): which
// of them this one is, and the few exchanges a shared study needs. Open MPI is optional
// (CAUSTIC_WITH_MPI): a build without it runs as one process, and refuses to run under a
// launcher, where every process would do the whole work and write the same files.
#pragma once

#include <memory>

#include "caustic/tolerance_study.h"

namespace caustic::cli {

class MpiSession {
  public:
    // Joins the launcher's processes when there is one (MPI_Init), else is process 0 of 1.
    // Raises InputError when launched by one in a build without MPI.
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    // This process's index among those on its host: the GPU it takes.
    int localRank() const { return localRank_; }
    bool main() const { return rank_ == 0; }
    // Returns when every process has called it.
    void barrier() const;
    // The exchanges of a study shared by these processes (tolerance_study.h).
    StudyRanks studyRanks() const;

  private:
    int rank_ = 0, size_ = 1, localRank_ = 0;
    [[maybe_unused]] bool initialised_ = false;  // by this session (MPI builds)
};

// Hands out 0, 1, 2, ... each to the one process that asks for it first (dynamic scheduling):
// a counter held by process 0 that every process takes the next value of atomically (MPI's
// one-sided fetch-and-add). Made and destroyed by every process of the session together.
class WorkQueue {
  public:
    explicit WorkQueue(const MpiSession& session);
    ~WorkQueue();
    WorkQueue(const WorkQueue&) = delete;
    WorkQueue& operator=(const WorkQueue&) = delete;
    int next();

  private:
    struct Shared;
    std::unique_ptr<Shared> shared_;  // null: one process, which counts alone
    int local_ = 0;
};

// Whether this build runs under MPI (CAUSTIC_WITH_MPI).
bool mpiBuilt();
// Whether an MPI launcher started this process (its environment says so).
bool launchedByMpi();

}  // namespace caustic::cli
