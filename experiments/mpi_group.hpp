#pragma once
// MPI for smctune (built with SMCTUNE_MPI): the session (MPI_Init_thread .. MPI_Finalize), the
// RankGroup of MPI_COMM_WORLD that ScenarioSet::evaluate shares its tasks with, and the end of
// the whole job when one rank fails (so that no rank waits forever in a collective).
#include <string>

namespace smctune::cli {

/// Lives for main's duration. Started without a launcher it does nothing. Under mpirun with more than one rank it installs the rank group, turns
/// off file writes and output on ranks other than 0 (files.hpp, ranks.hpp); alone it changes nothing.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  /// Ends this rank with `code` after the error `message`. When every rank fails within
  /// kAgreeSeconds (a bad input: each rank reads the same files), rank 0 alone prints the line and
  /// every rank finalises MPI and exits with `code`. Otherwise this rank prints it (naming its rank
  /// when not 0) and MPI_Abort ends the whole job, so that no rank waits forever. Never returns.
  [[noreturn]] void fail(int code, const std::string& message);
  int ranks() const { return size_; }
  static constexpr int kAgreeSeconds = 10;

 private:
  void finalise();
  bool initialised_ = false;  ///< only under a launcher (mpirun, srun): plain runs never start MPI
  bool finalised_ = false;
  int rank_ = 0, size_ = 1;
  int saved_stderr_ = -1;  ///< ranks > 0: the real stderr, kept for error messages
};

}  // namespace smctune::cli
