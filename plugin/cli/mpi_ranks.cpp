#include "mpi_ranks.h"

#include <cstdlib>
#include <string>

#include "caustic/base/error.h"

#if CAUSTIC_HAVE_MPI
#include <mpi.h>
#endif

namespace caustic::cli {

// The environment an MPI launcher gives its processes (Open MPI, MPICH and PMIx ones).
bool launchedByMpi() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
        if (std::getenv(v)) return true;
    return false;
}

#if CAUSTIC_HAVE_MPI
namespace {

int localRankFromEnvironment(int rank) {
    for (const char* v : {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "PMI_LOCAL_RANK"})
        if (const char* s = std::getenv(v)) return std::atoi(s);
    return rank;
}

}  // namespace
#endif

bool mpiBuilt() {
    return CAUSTIC_HAVE_MPI != 0;
}

MpiSession::MpiSession() {
    if (!launchedByMpi()) return;
#if CAUSTIC_HAVE_MPI
    int ready = 0;
    MPI_Initialized(&ready);
    if (!ready) {
        MPI_Init(nullptr, nullptr);
        initialised_ = true;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    localRank_ = localRankFromEnvironment(rank_);
#else
    throw InputError("", "",
                     "launched by mpirun, but this caustic was built without MPI "
                     "(CAUSTIC_WITH_MPI, Debian: libopenmpi-dev): every process would do all the "
                     "work and write the same files; run it without mpirun");
#endif
}

MpiSession::~MpiSession() {
#if CAUSTIC_HAVE_MPI
    if (initialised_) MPI_Finalize();
#endif
}

void MpiSession::barrier() const {
#if CAUSTIC_HAVE_MPI
    if (size_ > 1) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

StudyRanks MpiSession::studyRanks() const {
    StudyRanks r;
    r.rank = rank_;
    r.size = size_;
#if CAUSTIC_HAVE_MPI
    if (size_ > 1) {
        const int n = size_;
        r.gather = [n](const std::vector<double>& mine, std::vector<double>* all) {
            const int count = static_cast<int>(mine.size());
            std::vector<int> counts(n), offsets(n);
            MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
            int total = 0;
            for (int i = 0; i < n; ++i) {
                offsets[i] = total;
                total += counts[i];
            }
            all->resize(total);
            MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all->data(), counts.data(),
                           offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
        };
        r.broadcast = [](int v) {
            MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
            return v;
        };
        r.all = [](bool b) {
            int in = b ? 1 : 0, out = 0;
            MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
            return out != 0;
        };
    }
#endif
    return r;
}

#if CAUSTIC_HAVE_MPI
struct WorkQueue::Shared {
    MPI_Win window;
    int* counter = nullptr;  // on process 0; every process's window holds one int
};
#else
struct WorkQueue::Shared {};
#endif

WorkQueue::WorkQueue(const MpiSession& session) {
#if CAUSTIC_HAVE_MPI
    if (session.size() > 1) {
        shared_ = std::make_unique<Shared>();
        MPI_Win_allocate(sizeof(int), sizeof(int), MPI_INFO_NULL, MPI_COMM_WORLD, &shared_->counter,
                         &shared_->window);
        *shared_->counter = 0;
        MPI_Barrier(MPI_COMM_WORLD);  // every counter is 0 before anyone adds to process 0's
        MPI_Win_lock_all(0, shared_->window);
    }
#else
    (void)session;
#endif
}

WorkQueue::~WorkQueue() {
#if CAUSTIC_HAVE_MPI
    if (shared_) {
        MPI_Win_unlock_all(shared_->window);
        MPI_Win_free(&shared_->window);
    }
#endif
}

int WorkQueue::next() {
#if CAUSTIC_HAVE_MPI
    if (shared_) {
        const int one = 1;
        int got = 0;
        MPI_Fetch_and_op(&one, &got, MPI_INT, 0, 0, MPI_SUM, shared_->window);
        MPI_Win_flush(0, shared_->window);
        return got;
    }
#endif
    return local_++;
}

}  // namespace caustic::cli
