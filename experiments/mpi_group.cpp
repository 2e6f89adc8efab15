#include "mpi_group.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <mpi.h>
#include <unistd.h>

#include "smctune/files.hpp"
#include "smctune/ranks.hpp"

namespace smctune::cli {
namespace {

class MpiGroup final : public RankGroup {
 public:
  MpiGroup(int rank, int size) : rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void barrier() override { MPI_Barrier(MPI_COMM_WORLD); }
  std::vector<double> all_gather(const std::vector<double>& mine, bool& stop) override {
    // first each rank's block length and stop flag, then the blocks themselves in rank order
    long long head[2] = {static_cast<long long>(mine.size()), stop ? 1 : 0};
    std::vector<long long> heads(2 * static_cast<std::size_t>(size_));
    check(MPI_Allgather(head, 2, MPI_LONG_LONG, heads.data(), 2, MPI_LONG_LONG, MPI_COMM_WORLD), "MPI_Allgather");
    std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(static_cast<std::size_t>(size_));
    long long total = 0;
    stop = false;
    for (int r = 0; r < size_; ++r) {
      const long long n = heads[2 * static_cast<std::size_t>(r)];
      if (total + n > 2147483647LL) throw std::length_error("rank exchange: more than 2^31 doubles in one batch");
      counts[static_cast<std::size_t>(r)] = static_cast<int>(n);
      offsets[static_cast<std::size_t>(r)] = static_cast<int>(total);
      total += n;
      stop = stop || heads[2 * static_cast<std::size_t>(r) + 1] != 0;
    }
    std::vector<double> all(static_cast<std::size_t>(total));
    check(MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, all.data(), counts.data(),
                         offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return all;
  }

 private:
  static void check(int rc, const char* what) {
    if (rc != MPI_SUCCESS) throw std::runtime_error(std::string(what) + " failed (MPI error " + std::to_string(rc) + ")");
  }
  int rank_, size_;
};

}  // namespace

namespace {
/// A copy of MPI_COMM_WORLD for the error path alone (MpiSession::fail): its barrier can never be
/// matched against a collective of the search in MPI_COMM_WORLD.
MPI_Comm error_comm = MPI_COMM_NULL;

/// Started by a launcher (mpirun, mpiexec, srun)? Without one, MPI is never initialised: a plain run
/// pays nothing for it (MPI_Init of a singleton takes tenths of a second and leaves Open MPI's
/// allocations, which LeakSanitizer would report).
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (const char* e = std::getenv(v); e && *e) return true;
  return false;
}
}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  initialised_ = true;
  int provided = 0;
  // only the main thread calls MPI; OpenMP threads inside a rank never do
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (size_ <= 1) return;
  MPI_Comm_dup(MPI_COMM_WORLD, &error_comm);
  set_rank_group(std::make_shared<MpiGroup>(rank_, size_));
  if (rank_ > 0) {  // rank 0 alone writes files and prints; the others keep stderr for their errors
    set_writes_enabled(false);
    saved_stderr_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (null >= 0) {
      std::fflush(stdout);
      std::fflush(stderr);
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
      ::close(null);
    }
  }
}

MpiSession::~MpiSession() {
  if (!initialised_ || finalised_) return;
  // mpirun ends the whole job as soon as one rank exits non-zero (an interrupted job exits 130):
  // no rank may leave before rank 0 has written its files
  MPI_Barrier(MPI_COMM_WORLD);
  finalise();
}

void MpiSession::fail(int code, const std::string& message) {
  // Did every rank fail? A bad input does so on every rank at once (each reads the same files):
  // then rank 0 alone prints, every rank finalises and exits with `code`, and mpirun adds only its
  // notice that a rank exited non-zero. MPI_Abort would make Open MPI print its own lines too.
  MPI_Request all_failed;
  MPI_Ibarrier(error_comm, &all_failed);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kAgreeSeconds);
  int done = 0;
  while (!done && std::chrono::steady_clock::now() < deadline) {
    MPI_Test(&all_failed, &done, MPI_STATUS_IGNORE);
    if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::fflush(stdout);
  if (done) {
    if (rank_ == 0) std::fprintf(stderr, "smctune: %s\n", message.c_str());
    std::fflush(stderr);
    finalise();
    std::exit(code);
  }
  // This rank alone failed; the others may wait in a collective for it: end the whole job.
  const std::string line = (rank_ > 0 ? "smctune: rank " + std::to_string(rank_) + ": " : std::string("smctune: ")) + message + "\n";
  const int fd = rank_ > 0 && saved_stderr_ >= 0 ? saved_stderr_ : STDERR_FILENO;
  [[maybe_unused]] const ssize_t written = ::write(fd, line.data(), line.size());  // nothing to do if it fails
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

void MpiSession::finalise() {
  if (!initialised_ || finalised_) return;
  finalised_ = true;
  if (error_comm != MPI_COMM_NULL) MPI_Comm_free(&error_comm);
  MPI_Finalize();
}

}  // namespace smctune::cli
