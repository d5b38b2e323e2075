// natmo sweep across processes: under `mpirun -n P`, rank r runs the
// samples whose index is r modulo P, and rank 0 gathers them. Built with
// MPI only when CMake found it (NATMO_HAVE_MPI); without it every process
// is a world of one and says so when started by mpirun.
#pragma once

#include <string>
#include <vector>

#include "natmo/runtime/sweep.hpp"

namespace natmo::cli {

// Whether this natmo was built with MPI.
bool mpi_built();
// Whether the process was started by an MPI launcher (its environment).
bool launched_by_mpi();

// MPI for the lifetime of one sweep: initialised when launched_by_mpi()
// and built with MPI, else rank 0 of 1.
class MpiWorld {
 public:
  MpiWorld();
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Every rank's records, at rank 0 (in rank order); empty elsewhere.
  std::vector<SweepRecord> gather(const std::vector<SweepRecord>& local) const;
  // Rank 0's `values` on every rank.
  void broadcast(std::vector<int>& values) const;

 private:
  bool initialised_ = false;
  int rank_ = 0, size_ = 1;
};

// Records as bytes and back (every double bit for bit).
std::string serialize_records(const std::vector<SweepRecord>& records);
std::vector<SweepRecord> deserialize_records(const std::string& bytes);

}  // namespace natmo::cli
